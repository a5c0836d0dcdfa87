// Per-pixel label scoring (see label_metrics.h and tests/eval/README.md).
#include "canopy/eval/label_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace canopy::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double ratio(int64_t numerator, int64_t denominator) {
    if (denominator == 0) return kNaN;
    return static_cast<double>(numerator) / static_cast<double>(denominator);
}

std::string sizeText(const cv::Mat& image) {
    return std::to_string(image.cols) + "x" + std::to_string(image.rows);
}

}  // namespace

const char* className(ClassId id) {
    switch (id) {
        case ClassId::kUnknown:
            return "unknown";
        case ClassId::kGround:
            return "ground";
        case ClassId::kTrunk:
            return "trunk";
        case ClassId::kWater:
            return "water";
        case ClassId::kObstacle:
            return "obstacle";
        case ClassId::kIgnore:
            return "ignore";
    }
    return "?";
}

double StereoGeometry::rangeM(double disparityPx) const {
    if (!(disparityPx > 0.0)) return std::numeric_limits<double>::infinity();
    return focalPx * baselineM / disparityPx;
}

double StereoGeometry::disparityPx(double range) const {
    if (!(range > 0.0)) return std::numeric_limits<double>::infinity();
    return focalPx * baselineM / range;
}

ConfusionCounts& ConfusionCounts::operator+=(const ConfusionCounts& other) {
    tp += other.tp;
    fp += other.fp;
    fn += other.fn;
    tn += other.tn;
    return *this;
}

ClassRates ratesOf(const ConfusionCounts& c) {
    ClassRates rates;
    rates.tpr = ratio(c.tp, c.tp + c.fn);
    rates.fnr = ratio(c.fn, c.tp + c.fn);
    rates.fpr = ratio(c.fp, c.fp + c.tn);
    rates.tnr = ratio(c.tn, c.fp + c.tn);
    rates.accuracy = ratio(c.tp + c.tn, c.total());
    rates.iou = ratio(c.tp, c.tp + c.fp + c.fn);
    return rates;
}

int64_t ConfusionMatrix::truthTotal(ClassId truth) const {
    int64_t sum = 0;
    for (int64_t count : counts_[indexOf(toByte(truth))]) sum += count;
    return sum;
}

int64_t ConfusionMatrix::total() const {
    int64_t sum = 0;
    for (const auto& row : counts_) {
        for (int64_t count : row) sum += count;
    }
    return sum;
}

ConfusionMatrix& ConfusionMatrix::operator+=(const ConfusionMatrix& other) {
    for (size_t t = 0; t < counts_.size(); ++t) {
        for (size_t p = 0; p < counts_[t].size(); ++p) counts_[t][p] += other.counts_[t][p];
    }
    return *this;
}

HazardFigures hazardFiguresOf(const ConfusionMatrix& m) {
    using enum ClassId;
    const auto asHazard = [&m](ClassId truth) {
        return m.at(truth, kTrunk) + m.at(truth, kObstacle);
    };
    HazardFigures figures;
    figures.hazardRecall = ratio(asHazard(kTrunk) + asHazard(kObstacle),
                                 m.truthTotal(kTrunk) + m.truthTotal(kObstacle));
    figures.obstacleAsTrunk = ratio(m.at(kObstacle, kTrunk), m.truthTotal(kObstacle));
    figures.obstacleAsObstacle = ratio(m.at(kObstacle, kObstacle), m.truthTotal(kObstacle));
    figures.groundAsHazard = ratio(asHazard(kGround), m.truthTotal(kGround));
    return figures;
}

LabelScorer::LabelScorer(const std::vector<double>& extraSummaryRangesM)
    : summaryRangesM_(kStandardSummaryRangesM.begin(), kStandardSummaryRangesM.end()) {
    for (double limit : extraSummaryRangesM) {
        if (std::find(summaryRangesM_.begin(), summaryRangesM_.end(), limit) ==
            summaryRangesM_.end()) {
            summaryRangesM_.push_back(limit);
        }
    }
    summaries_.resize(summaryRangesM_.size(), ClassCounts{});
    summaryMatrices_.resize(summaryRangesM_.size());
}

int LabelScorer::binOf(double disparityPx, const StereoGeometry& geometry) {
    if (!(disparityPx > 0.0)) return kNoRangeBin;
    const double z = geometry.rangeM(disparityPx);
    if (!(z < kRangeBinCount * kRangeBinWidthM)) return kBeyondBin;
    return static_cast<int>(std::floor(z / kRangeBinWidthM));
}

Status LabelScorer::addFrame(const cv::Mat& truthLabels, const cv::Mat& truthDisparityPx,
                             const cv::Mat& resultLabels, const StereoGeometry& geometry) {
    if (truthLabels.type() != CV_8UC1 || resultLabels.type() != CV_8UC1 ||
        truthDisparityPx.type() != CV_32FC1) {
        return Error{"label scorer: expected 8-bit labels and float disparity"};
    }
    if (truthLabels.size() != resultLabels.size() ||
        truthLabels.size() != truthDisparityPx.size()) {
        return Error{"label scorer: size mismatch (truth labels " + sizeText(truthLabels) +
                     ", truth disparity " + sizeText(truthDisparityPx) + ", result labels " +
                     sizeText(resultLabels) + ")"};
    }
    for (int r = 0; r < truthLabels.rows; ++r) {
        const auto* truth = truthLabels.ptr<uint8_t>(r);
        const auto* result = resultLabels.ptr<uint8_t>(r);
        const auto* disparity = truthDisparityPx.ptr<float>(r);
        for (int c = 0; c < truthLabels.cols; ++c) {
            if (truth[c] == toByte(ClassId::kIgnore)) {
                ++ignoredPixels_;
                continue;
            }
            const double d = disparity[c];
            addPixel(truth[c], result[c], binOf(d, geometry), geometry.rangeM(d));
        }
    }
    ++frameCount_;
    return Status::success();
}

void LabelScorer::addPixel(uint8_t truth, uint8_t result, int bin, double rangeM) {
    binMatrices_[static_cast<size_t>(bin)].add(truth, result);
    overallMatrix_.add(truth, result);
    if (bin != kNoRangeBin) {
        for (size_t s = 0; s < summaryRangesM_.size(); ++s) {
            if (rangeM < summaryRangesM_[s]) summaryMatrices_[s].add(truth, result);
        }
    }
    for (size_t k = 0; k < kScoredClasses.size(); ++k) {
        const uint8_t id = toByte(kScoredClasses[k]);
        ConfusionCounts delta;
        if (truth == id) {
            (result == id ? delta.tp : delta.fn) = 1;
        } else {
            (result == id ? delta.fp : delta.tn) = 1;
        }
        bins_[k][static_cast<size_t>(bin)] += delta;
        overall_[k] += delta;
        if (bin == kNoRangeBin) continue;
        for (size_t s = 0; s < summaryRangesM_.size(); ++s) {
            if (rangeM < summaryRangesM_[s]) summaries_[s][k] += delta;
        }
    }
}

}  // namespace canopy::eval
