// Per-pixel label scoring for canopy-eval: one-vs-rest confusion counts per
// class and the full confusion matrix (with the hazard figures drawn from it)
// per 1 m range bin, range taken from the GROUND-TRUTH disparity.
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

// Rows and columns of the full confusion matrix, in id order: unknown (0),
// ground (1), trunk (2), water (3), obstacle (4). A value outside 0..4 (other
// than the skipped 255) counts as unknown, as it is "not c" for every class in
// the one-vs-rest counts.
inline constexpr int kMatrixClassCount = 5;
inline constexpr std::array<ClassId, kMatrixClassCount> kMatrixClasses = {
    ClassId::kUnknown, ClassId::kGround, ClassId::kTrunk, ClassId::kWater, ClassId::kObstacle};

// Pixel counts, ground-truth class rows, predicted class columns.
class ConfusionMatrix {
  public:
    void add(uint8_t truth, uint8_t predicted) { ++counts_[indexOf(truth)][indexOf(predicted)]; }
    int64_t at(ClassId truth, ClassId predicted) const {
        return counts_[indexOf(toByte(truth))][indexOf(toByte(predicted))];
    }
    // Pixels whose ground truth is `truth`, whatever was predicted.
    int64_t truthTotal(ClassId truth) const;
    int64_t total() const;
    ConfusionMatrix& operator+=(const ConfusionMatrix& other);

  private:
    static size_t indexOf(uint8_t id) { return id < kMatrixClassCount ? id : 0; }

    std::array<std::array<int64_t, kMatrixClassCount>, kMatrixClassCount> counts_{};
};

// What the planner needs from the labels, as fractions (NaN when the truth
// class is absent). A hazard is a trunk or an obstacle; obstacle truth holds
// the negative obstacles too (a ditch is class 4 in the label image).
struct HazardFigures {
    double hazardRecall = 0.0;        // truth trunk|obstacle labelled trunk|obstacle
    double obstacleAsTrunk = 0.0;     // truth obstacle labelled trunk
    double obstacleAsObstacle = 0.0;  // truth obstacle labelled obstacle
    double groundAsHazard = 0.0;      // truth ground labelled trunk|obstacle
};

HazardFigures hazardFiguresOf(const ConfusionMatrix& matrix);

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
    const ConfusionMatrix& binMatrix(int bin) const {
        return binMatrices_[static_cast<size_t>(bin)];
    }
    // The matrix within summaryRangesM()[i], and over all scored pixels.
    const ConfusionMatrix& summaryMatrix(size_t summaryIndex) const {
        return summaryMatrices_[summaryIndex];
    }
    const ConfusionMatrix& overallMatrix() const { return overallMatrix_; }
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
    std::array<ConfusionMatrix, kAllBinCount> binMatrices_{};
    std::vector<ConfusionMatrix> summaryMatrices_;
    ConfusionMatrix overallMatrix_;
    int64_t ignoredPixels_ = 0;
    int frameCount_ = 0;
};

}  // namespace canopy::eval
