// canopy-report's one plotting helper, on OpenCV drawing: a plot area with
// data-to-pixel axes (linear, or logarithmic in y), 1-2-5 grid and tick
// labels, title and axis labels, text, and labelled vertical markers whose
// labels never overprint each other or a marker line. report_plots draws
// its four plots on it.
//
// opencv_plot (libopencv-contrib-dev) was looked at: its Plot2d draws one
// polyline per image, with no log axis, bars, point marks, shaded windows,
// labels or legends, so it cannot draw these plots.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace canopy::report {

inline constexpr int kPlotWidthPx = 900;
inline constexpr int kPlotHeightPx = 420;
inline constexpr int kMarginLeftPx = 70, kMarginRightPx = 20, kMarginTopPx = 40,
                     kMarginBottomPx = 50;
inline constexpr double kFontScale = 0.45;
inline constexpr double kHeadroom = 1.1;  // axis maxima this far above the data
inline constexpr int kLabelPadPx = 3;

// Colours (BGR).
inline const cv::Scalar kWhite{255, 255, 255}, kBlack{0, 0, 0}, kGrey{200, 200, 200};
inline const cv::Scalar kBlue{200, 110, 30}, kRed{40, 40, 220}, kGreen{60, 160, 60};

// A plot area: data coordinates to pixels; y linear, or logarithmic when
// logY (then y0 must be > 0).
struct Axes {
    cv::Rect area{kMarginLeftPx, kMarginTopPx, kPlotWidthPx - kMarginLeftPx - kMarginRightPx,
                  kPlotHeightPx - kMarginTopPx - kMarginBottomPx};
    double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
    bool logY = false;
    int px(double x) const { return area.x + static_cast<int>((x - x0) / (x1 - x0) * area.width); }
    int py(double y) const;
};

// A white kPlotWidthPx x kPlotHeightPx image with the grid, tick labels,
// frame, title and axis labels of `ax`.
cv::Mat drawAxes(const Axes& ax, const std::string& title, const std::string& xLabel,
                 const std::string& yLabel);

void text(cv::Mat& img, const std::string& s, cv::Point at, const cv::Scalar& colour = kBlack);

// A vertical marker line at data x with its label.
struct Marker {
    double x = 0;
    std::string label;
    cv::Scalar colour;
};

// Marker lines (those inside the x range), then their labels on white
// boxes placed by placeLabels().
void drawMarkers(cv::Mat& img, const Axes& ax, const std::vector<Marker>& markers);

// Label boxes for markers drawn at pixel columns `xPx`: each beside its
// line and clear of the other marker lines, in the top row where it
// overlaps no earlier label, so labels never overprint each other or a line
// (p99 and the deadline are often a pixel apart).
std::vector<cv::Rect> placeLabels(const std::vector<std::string>& labels,
                                  const std::vector<int>& xPx, const cv::Rect& area);

}  // namespace canopy::report
