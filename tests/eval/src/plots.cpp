// canopy-eval plots with OpenCV drawing functions (plots.h).
#include "canopy/eval/plots.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace canopy::eval {

namespace fs = std::filesystem;

namespace {

constexpr double kPercent = 100.0;
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTickFontScale = 0.42;
constexpr double kLabelFontScale = 0.5;
constexpr double kTitleFontScale = 0.6;
constexpr int kLineType = cv::LINE_AA;
constexpr int kPanelWidthPx = 520;
constexpr int kPanelHeightPx = 340;
constexpr int kMarginLeftPx = 64;
constexpr int kMarginRightPx = 16;
constexpr int kMarginTopPx = 36;
constexpr int kMarginBottomPx = 48;
constexpr int kYTickStepPct = 20;
constexpr int kMarkerRadiusPx = 3;

const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrid(220, 220, 220);
const cv::Scalar kFprColour(40, 40, 220);    // red (BGR)
const cv::Scalar kFnrColour(200, 90, 20);    // blue
const cv::Scalar kTprColour(60, 160, 60);    // green
const cv::Scalar kTnrColour(150, 150, 150);  // grey

// Data coordinates -> pixels inside a plot frame.
struct Axes {
    cv::Rect frame;
    double xMin = 0.0;
    double xMax = 1.0;
    double yMin = 0.0;
    double yMax = kPercent;

    cv::Point toPixel(double x, double y) const {
        const double u = frame.x + (x - xMin) / (xMax - xMin) * frame.width;
        const double v = frame.y + frame.height - (y - yMin) / (yMax - yMin) * frame.height;
        return {static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v))};
    }
};

void putCentred(cv::Mat& canvas, const std::string& text, cv::Point centre, double scale,
                int thickness = 1) {
    int baseline = 0;
    const cv::Size size = cv::getTextSize(text, kFont, scale, thickness, &baseline);
    cv::putText(canvas, text, {centre.x - size.width / 2, centre.y + size.height / 2}, kFont, scale,
                kBlack, thickness, kLineType);
}

// Vertical text (reads bottom to top) centred at `centre`.
void putVertical(cv::Mat& canvas, const std::string& text, cv::Point centre, double scale) {
    int baseline = 0;
    const cv::Size size = cv::getTextSize(text, kFont, scale, 1, &baseline);
    cv::Mat strip(size.height + baseline + 2, size.width + 2, CV_8UC3, kWhite);
    cv::putText(strip, text, {1, size.height + 1}, kFont, scale, kBlack, 1, kLineType);
    cv::Mat rotated;
    cv::rotate(strip, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    const cv::Rect target(centre.x - rotated.cols / 2, centre.y - rotated.rows / 2, rotated.cols,
                          rotated.rows);
    if ((target & cv::Rect(0, 0, canvas.cols, canvas.rows)) == target)
        rotated.copyTo(canvas(target));
}

// Frame, grid, y ticks in percent, title and axis labels.
void drawPercentAxes(cv::Mat& canvas, const Axes& axes, const std::string& title,
                     const std::string& xLabel) {
    for (int pct = 0; pct <= static_cast<int>(kPercent); pct += kYTickStepPct) {
        const cv::Point left = axes.toPixel(axes.xMin, pct);
        const cv::Point right = axes.toPixel(axes.xMax, pct);
        cv::line(canvas, left, right, kGrid, 1, kLineType);
        cv::line(canvas, left, {left.x - 5, left.y}, kBlack, 1, kLineType);
        int baseline = 0;
        const std::string label = std::to_string(pct);
        const cv::Size size = cv::getTextSize(label, kFont, kTickFontScale, 1, &baseline);
        cv::putText(canvas, label, {left.x - 8 - size.width, left.y + size.height / 2}, kFont,
                    kTickFontScale, kBlack, 1, kLineType);
    }
    cv::rectangle(canvas, axes.frame, kBlack, 1, kLineType);
    putCentred(canvas, title,
               {axes.frame.x + axes.frame.width / 2, axes.frame.y - kMarginTopPx / 2},
               kTitleFontScale);
    putCentred(canvas, xLabel,
               {axes.frame.x + axes.frame.width / 2, axes.frame.br().y + kMarginBottomPx - 12},
               kLabelFontScale);
    putVertical(canvas, "rate (%)",
                {axes.frame.x - kMarginLeftPx + 12, axes.frame.y + axes.frame.height / 2},
                kLabelFontScale);
}

struct LegendEntry {
    std::string name;
    cv::Scalar colour;
};

constexpr int kLegendWidthPx = 150;

// Legend box with its top-left corner at `topLeft`.
void drawLegendAt(cv::Mat& canvas, cv::Point topLeft, const std::vector<LegendEntry>& entries) {
    constexpr int kRowPx = 18;
    constexpr int kSwatchPx = 18;
    const cv::Rect box(topLeft.x, topLeft.y, kLegendWidthPx,
                       kRowPx * static_cast<int>(entries.size()) + 8);
    cv::rectangle(canvas, box, kWhite, cv::FILLED);
    cv::rectangle(canvas, box, kBlack, 1);
    for (size_t i = 0; i < entries.size(); ++i) {
        const int y = box.y + 4 + kRowPx * static_cast<int>(i) + kRowPx / 2;
        cv::line(canvas, {box.x + 6, y}, {box.x + 6 + kSwatchPx, y}, entries[i].colour, 3,
                 kLineType);
        cv::putText(canvas, entries[i].name, {box.x + 12 + kSwatchPx, y + 5}, kFont, kTickFontScale,
                    kBlack, 1, kLineType);
    }
}

// Legend box at the top-right corner inside the frame.
void drawLegend(cv::Mat& canvas, const cv::Rect& frame, const std::vector<LegendEntry>& entries) {
    drawLegendAt(canvas, {frame.br().x - kLegendWidthPx - 8, frame.y + 8}, entries);
}

// One series against bin centres; NaN values break the line.
void drawSeries(cv::Mat& canvas, const Axes& axes, const std::vector<double>& valuesPct,
                const cv::Scalar& colour) {
    bool havePrevious = false;
    cv::Point previous;
    for (size_t bin = 0; bin < valuesPct.size(); ++bin) {
        if (std::isnan(valuesPct[bin])) {
            havePrevious = false;
            continue;
        }
        const cv::Point point =
            axes.toPixel((static_cast<double>(bin) + 0.5) * kRangeBinWidthM, valuesPct[bin]);
        if (havePrevious) cv::line(canvas, previous, point, colour, 2, kLineType);
        cv::circle(canvas, point, kMarkerRadiusPx, colour, cv::FILLED, kLineType);
        previous = point;
        havePrevious = true;
    }
}

void drawErrorPanel(cv::Mat& canvas, cv::Point origin, const LabelScorer& labels,
                    size_t classIndex) {
    Axes axes;
    axes.frame = cv::Rect(origin.x + kMarginLeftPx, origin.y + kMarginTopPx,
                          kPanelWidthPx - kMarginLeftPx - kMarginRightPx,
                          kPanelHeightPx - kMarginTopPx - kMarginBottomPx);
    axes.xMax = kRangeBinCount * kRangeBinWidthM;
    drawPercentAxes(canvas, axes,
                    std::string(className(kScoredClasses[classIndex])) + ": error against distance",
                    "GT range (m), 1 m bins");
    for (int m = 0; m <= kRangeBinCount; ++m) {
        const cv::Point bottom = axes.toPixel(m * kRangeBinWidthM, axes.yMin);
        cv::line(canvas, bottom, {bottom.x, bottom.y + 5}, kBlack, 1, kLineType);
        putCentred(canvas, std::to_string(m), {bottom.x, bottom.y + 14}, kTickFontScale);
    }
    std::vector<double> fpr;
    std::vector<double> fnr;
    for (int bin = 0; bin < kRangeBinCount; ++bin) {
        const ClassRates rates = ratesOf(labels.binCounts(static_cast<int>(classIndex), bin));
        fpr.push_back(rates.fpr * kPercent);
        fnr.push_back(rates.fnr * kPercent);
    }
    drawSeries(canvas, axes, fpr, kFprColour);
    drawSeries(canvas, axes, fnr, kFnrColour);
    drawLegend(canvas, axes.frame,
               {{"FPR (false pos.)", kFprColour}, {"FNR (false neg.)", kFnrColour}});
}

Status save(const fs::path& path, const cv::Mat& canvas) {
    bool written = false;
    try {
        written = cv::imwrite(path.string(), canvas);
    } catch (const cv::Exception& e) {
        return Error{path.string() + ": cannot write: " + e.what()};
    }
    if (!written) return Error{path.string() + ": cannot write"};
    return Status::success();
}

Status writeErrorPlot(const fs::path& path, const LabelScorer& labels) {
    constexpr int kColumns = 2;
    const int rows = (kScoredClassCount + kColumns - 1) / kColumns;
    cv::Mat canvas(rows * kPanelHeightPx, kColumns * kPanelWidthPx, CV_8UC3, kWhite);
    for (size_t k = 0; k < kScoredClasses.size(); ++k) {
        const cv::Point origin(static_cast<int>(k % kColumns) * kPanelWidthPx,
                               static_cast<int>(k / kColumns) * kPanelHeightPx);
        drawErrorPanel(canvas, origin, labels, k);
    }
    return save(path, canvas);
}

// Index of the 10 m summary (always present: kStandardSummaryRangesM).
size_t summaryIndexOf(const LabelScorer& labels, double rangeM) {
    for (size_t s = 0; s < labels.summaryRangesM().size(); ++s) {
        if (labels.summaryRangesM()[s] == rangeM) return s;
    }
    return 0;
}

void drawBar(cv::Mat& canvas, const Axes& axes, double xLeft, double xRight, double valuePct,
             const cv::Scalar& colour) {
    const cv::Point base = axes.toPixel(xLeft, 0.0);
    if (std::isnan(valuePct)) {
        putCentred(canvas, "n/a", {(base.x + axes.toPixel(xRight, 0.0).x) / 2, base.y - 10},
                   kTickFontScale);
        return;
    }
    const cv::Point top = axes.toPixel(xRight, valuePct);
    cv::rectangle(canvas, cv::Rect(base, top), colour, cv::FILLED);
    cv::rectangle(canvas, cv::Rect(base, top), kBlack, 1);
    char text[16];
    constexpr double kOneDecimalBelowPct = 10.0;
    std::snprintf(text, sizeof(text), valuePct < kOneDecimalBelowPct ? "%.1f" : "%.0f", valuePct);
    putCentred(canvas, text, {(base.x + top.x) / 2, top.y - 9}, kTickFontScale);
}

Status writePerformancePlot(const fs::path& path, const LabelScorer& labels) {
    constexpr int kWidthPx = 1000;
    constexpr int kLegendGapPx = 12;
    constexpr int kHeightPx = 420;
    constexpr double kBarWidth = 0.18;  // in class-group units
    const ClassCounts& counts =
        labels.summaryCounts(summaryIndexOf(labels, kPerformancePlotRangeM));
    cv::Mat canvas(kHeightPx, kWidthPx, CV_8UC3, kWhite);
    Axes axes;
    axes.frame = cv::Rect(kMarginLeftPx, kMarginTopPx + 8,
                          kWidthPx - kMarginLeftPx - kMarginRightPx - kLegendWidthPx - kLegendGapPx,
                          kHeightPx - kMarginTopPx - 8 - kMarginBottomPx);
    axes.xMax = kScoredClassCount;
    axes.yMax = kPercent + kYTickStepPct / 2.0;  // headroom for the value labels
    char title[96];
    std::snprintf(title, sizeof(title), "Performance matrix within %.0f m (one vs rest, per class)",
                  kPerformancePlotRangeM);
    drawPercentAxes(canvas, axes, title, "class");
    const std::vector<LegendEntry> legend = {{"TP rate (TPR)", kTprColour},
                                             {"FP rate (FPR)", kFprColour},
                                             {"FN rate (FNR)", kFnrColour},
                                             {"TN rate (TNR)", kTnrColour}};
    for (size_t k = 0; k < kScoredClasses.size(); ++k) {
        const ClassRates r = ratesOf(counts[k]);
        const double values[] = {r.tpr, r.fpr, r.fnr, r.tnr};
        const double groupLeft = static_cast<double>(k) + (1.0 - kBarWidth * legend.size()) / 2.0;
        for (size_t b = 0; b < legend.size(); ++b) {
            const double left = groupLeft + kBarWidth * static_cast<double>(b);
            drawBar(canvas, axes, left, left + kBarWidth, values[b] * kPercent, legend[b].colour);
        }
        const cv::Point labelAt = axes.toPixel(static_cast<double>(k) + 0.5, 0.0);
        putCentred(canvas, className(kScoredClasses[k]), {labelAt.x, labelAt.y + 14},
                   kLabelFontScale);
    }
    drawLegendAt(canvas, {axes.frame.br().x + kLegendGapPx, axes.frame.y}, legend);
    return save(path, canvas);
}

}  // namespace

Status writePlots(const fs::path& dir, const LabelScorer& labels) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (!fs::is_directory(dir, ec)) return Error{dir.string() + ": cannot create plot folder"};
    if (auto status = writeErrorPlot(dir / kErrorPlotName, labels); !status) return status;
    return writePerformancePlot(dir / kPerformancePlotName, labels);
}

}  // namespace canopy::eval
