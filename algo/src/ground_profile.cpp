// GroundProfile (see ground_profile.h).
#include "canopy/algo/ground_profile.h"

#include <algorithm>
#include <cmath>

namespace canopy::algo {

namespace {

constexpr double kMinStepFraction = 0.5;  // of the line's per-row step 1/m
constexpr double kMaxStepFraction = 1.5;

double lineDisparityPx(const VDisparityLine& line, int v) {
    return (v - line.intercept) / line.slope;
}

// Subpixel peak of one V-disparity row within bins [lo, hi]: the fullest
// bin and its fuller neighbour, count-weighted (robust against an obstacle
// column a bin or two away, unlike the mean over the band). Returns the
// two bins' count.
int peakDisparity(const int* row, int lo, int hi, int maxBin, double& peakPx) {
    int peak = lo;
    for (int d = lo + 1; d <= hi; ++d)
        if (row[d] > row[peak]) peak = d;
    const int left = peak > 1 ? row[peak - 1] : 0;
    const int right = peak < maxBin ? row[peak + 1] : 0;
    const int neighbour = right >= left ? peak + 1 : peak - 1;
    const int neighbourCount = std::max(left, right);
    const int total = row[peak] + neighbourCount;
    if (total <= 0) return 0;
    peakPx =
        (static_cast<double>(row[peak]) * peak + static_cast<double>(neighbourCount) * neighbour) /
        total;
    return total;
}

}  // namespace

Result<GroundProfile> GroundProfile::create(const GroundParams& params, int imageRows) {
    if (!(params.profileSearchPx > 0.0)) return Error{"ground.profile_search_px: must be > 0"};
    if (params.profileWindowRows < 1 || params.profileWindowRows % 2 == 0)
        return Error{"ground.profile_window_rows: must be odd and >= 1"};
    if (params.profileMinRowSupport < 1)
        return Error{"ground.profile_min_row_support: must be >= 1"};
    GroundProfile profile;
    profile.params_ = params;
    profile.rawPx_.assign(static_cast<size_t>(imageRows), 0.0f);
    profile.groundPx_.assign(static_cast<size_t>(imageRows), 0.0f);
    return profile;
}

// Follows the ground ridge of the V-disparity from the bottom row upwards.
void GroundProfile::track(const cv::Mat& vdisp, const VDisparityLine& line) {
    const double step = 1.0 / line.slope;
    const int maxBin = vdisp.cols - 1;
    double previous = 0.0;
    for (int v = vdisp.rows - 1; v >= 0; --v) {
        const bool bottom = v == vdisp.rows - 1;
        const double expected = bottom ? lineDisparityPx(line, v) : previous - step;
        if (expected <= 0.0) {
            std::fill(rawPx_.begin(), rawPx_.begin() + v + 1, 0.0f);
            return;
        }
        const int lo = std::max(1, static_cast<int>(std::ceil(expected - params_.profileSearchPx)));
        const int hi =
            std::min(maxBin, static_cast<int>(std::floor(expected + params_.profileSearchPx)));
        double estimate = expected;
        double peakPx = 0.0;
        if (lo <= hi && peakDisparity(vdisp.ptr<int>(v), lo, hi, maxBin, peakPx) >=
                            params_.profileMinRowSupport) {
            estimate = peakPx;
            if (!bottom)
                estimate = std::clamp(estimate, previous - kMaxStepFraction * step,
                                      previous - kMinStepFraction * step);
        }
        rawPx_[static_cast<size_t>(v)] = static_cast<float>(std::max(estimate, 0.0));
        previous = estimate;
    }
}

// Centred moving mean over rows with a profile value.
void GroundProfile::smooth() {
    const int rows = static_cast<int>(rawPx_.size());
    const int half = params_.profileWindowRows / 2;
    horizonRow_ = rows;
    for (int v = 0; v < rows; ++v) {
        const auto i = static_cast<size_t>(v);
        groundPx_[i] = 0.0f;
        if (!(rawPx_[i] > 0.0f)) continue;
        horizonRow_ = std::min(horizonRow_, v);
        float sum = 0.0f;
        int n = 0;
        for (int k = std::max(0, v - half); k <= std::min(rows - 1, v + half); ++k) {
            const float value = rawPx_[static_cast<size_t>(k)];
            if (!(value > 0.0f)) continue;
            sum += value;
            ++n;
        }
        groundPx_[i] = sum / static_cast<float>(n);
    }
    horizonRow_ = std::max(horizonRow_ - 1, 0);
}

void GroundProfile::build(const cv::Mat& vdisp, const VDisparityLine& line, bool enabled) {
    if (!enabled || !(line.slope > 0.0)) {
        const int rows = static_cast<int>(groundPx_.size());
        horizonRow_ = 0;
        for (int v = 0; v < rows; ++v) {
            const double d = line.slope > 0.0 ? lineDisparityPx(line, v) : 0.0;
            groundPx_[static_cast<size_t>(v)] = static_cast<float>(std::max(d, 0.0));
            if (d <= 0.0) horizonRow_ = v;
        }
        return;
    }
    track(vdisp, line);
    smooth();
}

}  // namespace canopy::algo
