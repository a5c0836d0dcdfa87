// canopy-report's plotting helper (report_canvas.h).
#include "report_canvas.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "report_format.h"

namespace canopy::report {
namespace {

// A 1-2-5 step giving about `ticks` ticks over `span`.
double niceStep(double span, int ticks) {
    const double raw = span / ticks;
    const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
    for (double m : {1.0, 2.0, 5.0}) {
        if (raw <= m * magnitude) return m * magnitude;
    }
    return 10.0 * magnitude;
}

// y tick values: 1-2-5 steps, or each power of ten on a log axis.
std::vector<double> yTicks(const Axes& ax, int ticks) {
    std::vector<double> out;
    if (ax.logY) {
        for (double y = std::pow(10.0, std::ceil(std::log10(ax.y0))); y <= ax.y1; y *= 10) {
            out.push_back(y);
        }
        return out;
    }
    const double ys = niceStep(ax.y1 - ax.y0, ticks);
    for (double y = std::ceil(ax.y0 / ys) * ys; y <= ax.y1; y += ys) out.push_back(y);
    return out;
}

// A label box beside the line at `linePx`, clear of every marker line in
// `linesPx`: to the right of the line and of any line it would cover, or,
// when that runs past the plot's right edge, to the left likewise.
cv::Rect besideLines(cv::Size size, int linePx, std::vector<int> linesPx, const cv::Rect& area) {
    std::sort(linesPx.begin(), linesPx.end());
    cv::Rect box{linePx + kLabelPadPx, area.y + kLabelPadPx, size.width, size.height};
    for (int x : linesPx) {
        if (x >= box.x - kLabelPadPx && x < box.br().x + kLabelPadPx) box.x = x + kLabelPadPx;
    }
    if (box.br().x <= area.br().x) return box;
    box.x = linePx - kLabelPadPx - box.width;
    for (auto x = linesPx.rbegin(); x != linesPx.rend(); ++x) {
        if (*x > box.x - kLabelPadPx && *x <= box.br().x + kLabelPadPx)
            box.x = *x - kLabelPadPx - box.width;
    }
    return box;
}

}  // namespace

int Axes::py(double y) const {
    const double t = logY ? std::log10(y / y0) / std::log10(y1 / y0) : (y - y0) / (y1 - y0);
    return area.y + area.height - static_cast<int>(t * area.height);
}

void text(cv::Mat& img, const std::string& s, cv::Point at, const cv::Scalar& colour) {
    cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, kFontScale, colour, 1, cv::LINE_AA);
}

cv::Mat drawAxes(const Axes& ax, const std::string& title, const std::string& xLabel,
                 const std::string& yLabel) {
    constexpr int kTicks = 8, kTickPx = 4, kLabelGapPx = 18;
    cv::Mat img(kPlotHeightPx, kPlotWidthPx, CV_8UC3, kWhite);
    const double xs = niceStep(ax.x1 - ax.x0, kTicks);
    for (double x = std::ceil(ax.x0 / xs) * xs; x <= ax.x1; x += xs) {
        cv::line(img, {ax.px(x), ax.area.y}, {ax.px(x), ax.area.br().y}, kGrey);
        text(img, format("%g", x), {ax.px(x) - kTickPx * 2, ax.area.br().y + kLabelGapPx});
    }
    for (double y : yTicks(ax, kTicks)) {
        cv::line(img, {ax.area.x, ax.py(y)}, {ax.area.br().x, ax.py(y)}, kGrey);
        text(img, format("%g", y), {kTickPx, ax.py(y) + kTickPx});
    }
    cv::rectangle(img, ax.area, kBlack);
    text(img, title, {ax.area.x, kMarginTopPx - kLabelGapPx / 2});
    text(img, xLabel, {ax.area.x + ax.area.width / 2, kPlotHeightPx - kTickPx * 2});
    text(img, yLabel, {kTickPx, kMarginTopPx - kLabelGapPx / 2 - kLabelGapPx});
    return img;
}

std::vector<cv::Rect> placeLabels(const std::vector<std::string>& labels,
                                  const std::vector<int>& xPx, const cv::Rect& area) {
    std::vector<cv::Rect> boxes;
    for (size_t i = 0; i < labels.size(); ++i) {
        int baseline = 0;
        const cv::Size textPx =
            cv::getTextSize(labels[i], cv::FONT_HERSHEY_SIMPLEX, kFontScale, 1, &baseline);
        cv::Rect box = besideLines(
            {textPx.width + 2 * kLabelPadPx, textPx.height + baseline + 2 * kLabelPadPx}, xPx[i],
            xPx, area);
        const auto overlaps = [&] {
            return std::any_of(boxes.begin(), boxes.end(),
                               [&](const cv::Rect& b) { return !(b & box).empty(); });
        };
        while (overlaps()) box.y += box.height;
        boxes.push_back(box);
    }
    return boxes;
}

void drawMarkers(cv::Mat& img, const Axes& ax, const std::vector<Marker>& markers) {
    std::vector<std::string> labels;
    std::vector<int> xPx;
    std::vector<cv::Scalar> colours;
    for (const auto& m : markers) {
        if (m.x < ax.x0 || m.x > ax.x1) continue;
        cv::line(img, {ax.px(m.x), ax.area.y}, {ax.px(m.x), ax.area.br().y}, m.colour, 2);
        labels.push_back(m.label);
        xPx.push_back(ax.px(m.x));
        colours.push_back(m.colour);
    }
    const std::vector<cv::Rect> boxes = placeLabels(labels, xPx, ax.area);
    for (size_t i = 0; i < boxes.size(); ++i) {
        cv::rectangle(img, boxes[i], kWhite, cv::FILLED);
        cv::rectangle(img, boxes[i], colours[i]);
        text(img, labels[i], {boxes[i].x + kLabelPadPx, boxes[i].br().y - 2 * kLabelPadPx},
             colours[i]);
    }
}

}  // namespace canopy::report
