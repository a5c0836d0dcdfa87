// Disparity bad-pixel and density scoring (disparity_metrics.h).
#include "canopy/eval/disparity_metrics.h"

#include <cmath>
#include <limits>
#include <string>

namespace canopy::eval {

namespace {

constexpr uint8_t kInRegion = 255;

double ratio(int64_t numerator, int64_t denominator) {
    if (denominator == 0) return std::numeric_limits<double>::quiet_NaN();
    return static_cast<double>(numerator) / static_cast<double>(denominator);
}

bool hasValue(float d) {
    return std::isfinite(d) && d > 0.0F;
}

}  // namespace

DisparityCounts& DisparityCounts::operator+=(const DisparityCounts& other) {
    truthValid += other.truthValid;
    estimated += other.estimated;
    for (size_t t = 0; t < badEstimated.size(); ++t) badEstimated[t] += other.badEstimated[t];
    return *this;
}

DisparityRates ratesOf(const DisparityCounts& counts) {
    DisparityRates rates;
    const int64_t missing = counts.truthValid - counts.estimated;
    for (size_t t = 0; t < kBadThresholdsPx.size(); ++t) {
        rates.badAll[t] = ratio(counts.badEstimated[t] + missing, counts.truthValid);
        rates.badValid[t] = ratio(counts.badEstimated[t], counts.estimated);
    }
    rates.density = ratio(counts.estimated, counts.truthValid);
    return rates;
}

Status accumulateDisparity(const cv::Mat& truthPx, const cv::Mat& estimatePx,
                           const cv::Mat& regionMask, DisparityCounts& counts, double minTruthPx) {
    if (truthPx.type() != CV_32FC1 || estimatePx.type() != CV_32FC1) {
        return Error{"disparity scorer: expected float disparity images"};
    }
    if (truthPx.size() != estimatePx.size() ||
        (!regionMask.empty() &&
         (regionMask.size() != truthPx.size() || regionMask.type() != CV_8UC1))) {
        return Error{"disparity scorer: size mismatch (truth " + std::to_string(truthPx.cols) +
                     "x" + std::to_string(truthPx.rows) + ", estimate " +
                     std::to_string(estimatePx.cols) + "x" + std::to_string(estimatePx.rows) + ")"};
    }
    for (int r = 0; r < truthPx.rows; ++r) {
        const auto* truth = truthPx.ptr<float>(r);
        const auto* estimate = estimatePx.ptr<float>(r);
        const uint8_t* mask = regionMask.empty() ? nullptr : regionMask.ptr<uint8_t>(r);
        for (int c = 0; c < truthPx.cols; ++c) {
            if (mask != nullptr && mask[c] != kInRegion) continue;
            if (!hasValue(truth[c]) || static_cast<double>(truth[c]) < minTruthPx) continue;
            ++counts.truthValid;
            if (!hasValue(estimate[c])) continue;
            ++counts.estimated;
            const double error =
                std::abs(static_cast<double>(estimate[c]) - static_cast<double>(truth[c]));
            for (size_t t = 0; t < kBadThresholdsPx.size(); ++t) {
                if (error > kBadThresholdsPx[t]) ++counts.badEstimated[t];
            }
        }
    }
    return Status::success();
}

}  // namespace canopy::eval
