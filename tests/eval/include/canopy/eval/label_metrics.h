// Per-pixel label scoring for canopy-eval: one-vs-rest confusion counts per
// class and per 1 m range bin, range taken from the GROUND-TRUTH disparity.
//
// Offline code (not on the frame path): allocates freely, never throws.
// Definitions are in tests/eval/README.md.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/common/class_ids.h"
#include "canopy/common/result.h"

namespace canopy::eval {

// Scored classes in table order: ground, trunk, water, obstacle.
inline constexpr std::array<ClassId, kScoredClassCount> kScoredClasses = {
    ClassId::kGround, ClassId::kTrunk, ClassId::kWater, ClassId::kObstacle};

const char* className(ClassId id);

// Range bins: [k, k+1) m for k = 0 .. kRangeBinCount-1, then one bin for
// ranges >= kRangeBinCount m and one for pixels without GT disparity.
inline constexpr double kRangeBinWidthM = 1.0;
inline constexpr int kRangeBinCount = 15;
inline constexpr int kBeyondBin = kRangeBinCount;       // Z >= 15 m
inline constexpr int kNoRangeBin = kRangeBinCount + 1;  // GT disparity 0
inline constexpr int kAllBinCount = kRangeBinCount + 2;

// Summaries always reported (metres, "within" = Z < limit).
inline constexpr std::array<double, 3> kStandardSummaryRangesM = {7.0, 8.0, 10.0};

// Rectified stereo geometry of one sequence: Z = focalPx * baselineM / d.
struct StereoGeometry {
    double focalPx = 0.0;
    double baselineM = 0.0;

    // Range in metres for disparity d (px); +inf for d <= 0.
    double rangeM(double disparityPx) const;
    // Disparity (px) of range Z (m).
    double disparityPx(double rangeM) const;
};

// One-vs-rest counts of one class.
struct ConfusionCounts {
    int64_t tp = 0;
    int64_t fp = 0;
    int64_t fn = 0;
    int64_t tn = 0;

    int64_t total() const { return tp + fp + fn + tn; }
    ConfusionCounts& operator+=(const ConfusionCounts& other);
};

// Rates derived from counts, as fractions in [0, 1]; NaN when the
// denominator is zero (e.g. TPR of a class absent from the ground truth).
struct ClassRates {
    double tpr = 0.0;       // TP / (TP + FN)
    double fpr = 0.0;       // FP / (FP + TN)
    double fnr = 0.0;       // FN / (TP + FN)
    double tnr = 0.0;       // TN / (FP + TN)
    double accuracy = 0.0;  // (TP + TN) / all
    double iou = 0.0;       // TP / (TP + FP + FN)
};

ClassRates ratesOf(const ConfusionCounts& counts);

// Counts per class, one summary range.
using ClassCounts = std::array<ConfusionCounts, kScoredClassCount>;

// Accumulates label scores over frames (and sequences: each frame brings its
// own geometry). Pixels whose GT label is 255 (ignore) are skipped.
class LabelScorer {
  public:
    // `summaryRangesM`: extra "within M" summaries beside kStandardSummaryRangesM
    // (duplicates are dropped).
    explicit LabelScorer(const std::vector<double>& extraSummaryRangesM = {});

    // truthLabels, resultLabels: CV_8UC1 class ids; truthDisparity: CV_32FC1
    // px (0 = none). All the same size; a mismatch is an error.
    Status addFrame(const cv::Mat& truthLabels, const cv::Mat& truthDisparityPx,
                    const cv::Mat& resultLabels, const StereoGeometry& geometry);

    // Bin index of a pixel with GT disparity d (px).
    static int binOf(double disparityPx, const StereoGeometry& geometry);

    const ConfusionCounts& binCounts(int classIndex, int bin) const {
        return bins_[static_cast<size_t>(classIndex)][static_cast<size_t>(bin)];
    }
    const std::vector<double>& summaryRangesM() const { return summaryRangesM_; }
    // Counts within summaryRangesM()[i] (Z < limit; pixels without range excluded).
    const ClassCounts& summaryCounts(size_t summaryIndex) const { return summaries_[summaryIndex]; }
    // Counts over all scored pixels, with or without range.
    const ClassCounts& overallCounts() const { return overall_; }
    int64_t ignoredPixels() const { return ignoredPixels_; }
    int frameCount() const { return frameCount_; }

  private:
    void addPixel(uint8_t truth, uint8_t result, int bin, double rangeM);

    std::array<std::array<ConfusionCounts, kAllBinCount>, kScoredClassCount> bins_{};
    std::vector<double> summaryRangesM_;
    std::vector<ClassCounts> summaries_;
    ClassCounts overall_{};
    int64_t ignoredPixels_ = 0;
    int frameCount_ = 0;
};

}  // namespace canopy::eval
