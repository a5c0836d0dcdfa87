// Disparity scoring for canopy-eval: bad-pixel rates at 1 and 2 px and
// density against a ground-truth disparity, over an optional region mask.
// Used for sequences (KITTI 16-bit PNGs) and Middlebury v2 scenes.
//
// Offline code: never throws.
#pragma once

#include <array>
#include <cstdint>

#include <opencv2/core.hpp>

#include "canopy/common/result.h"

namespace canopy::eval {

// Bad-pixel thresholds: |d_est - d_gt| > threshold is "bad".
inline constexpr std::array<double, 2> kBadThresholdsPx = {1.0, 2.0};

struct DisparityCounts {
    int64_t truthValid = 0;  // pixels in the region with GT disparity > 0
    int64_t estimated = 0;   // of those, with an estimate > 0
    std::array<int64_t, kBadThresholdsPx.size()> badEstimated{};  // estimated and bad

    DisparityCounts& operator+=(const DisparityCounts& other);
};

// Fractions in [0, 1]; NaN when the denominator is zero.
struct DisparityRates {
    // (bad estimates + missing estimates) / truthValid: invalid counts as bad.
    std::array<double, kBadThresholdsPx.size()> badAll{};
    // bad estimates / estimated: valid estimates only.
    std::array<double, kBadThresholdsPx.size()> badValid{};
    double density = 0.0;  // estimated / truthValid
};

DisparityRates ratesOf(const DisparityCounts& counts);

// Adds one image pair. truth, estimate: CV_32FC1 px (<= 0 or non-finite = none),
// same size. regionMask: empty (everything) or CV_8UC1 where 255 = in the region.
// `minTruthPx`: only pixels with GT disparity >= this count (a range limit).
Status accumulateDisparity(const cv::Mat& truthPx, const cv::Mat& estimatePx,
                           const cv::Mat& regionMask, DisparityCounts& counts,
                           double minTruthPx = 0.0);

}  // namespace canopy::eval
