// Unit tests of the canopy_eval arithmetic on small hand-made images whose
// expected counts are worked out by hand in the comments.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "canopy/eval/disparity_metrics.h"
#include "canopy/eval/label_metrics.h"
#include "canopy/eval/stats.h"
#include "canopy/eval/trunk_objects.h"

namespace canopy::eval {
namespace {

constexpr double kTol = 1e-9;
constexpr uint8_t kG = toByte(ClassId::kGround);
constexpr uint8_t kT = toByte(ClassId::kTrunk);
constexpr uint8_t kW = toByte(ClassId::kWater);
constexpr uint8_t kO = toByte(ClassId::kObstacle);
constexpr uint8_t kU = toByte(ClassId::kUnknown);
constexpr uint8_t kX = toByte(ClassId::kIgnore);
constexpr int kGroundIndex = 0;
constexpr int kTrunkIndex = 1;
constexpr int kWaterIndex = 2;
constexpr int kObstacleIndex = 3;

// f*B = 10 px*m: Z = 10 / d.
const StereoGeometry kGeometry{100.0, 0.1};

cv::Mat labelImage(int rows, int cols, std::initializer_list<uint8_t> values) {
    CV_Assert(static_cast<int>(values.size()) == rows * cols);
    return cv::Mat(std::vector<uint8_t>(values), true).reshape(1, rows).clone();
}

cv::Mat disparityImage(int rows, int cols, std::initializer_list<float> values) {
    CV_Assert(static_cast<int>(values.size()) == rows * cols);
    return cv::Mat(std::vector<float>(values), true).reshape(1, rows).clone();
}

void expectCounts(const ConfusionCounts& c, int64_t tp, int64_t fp, int64_t fn, int64_t tn) {
    EXPECT_EQ(c.tp, tp);
    EXPECT_EQ(c.fp, fp);
    EXPECT_EQ(c.fn, fn);
    EXPECT_EQ(c.tn, tn);
}

TEST(LabelScorer, binsByGroundTruthRange) {
    // Z = 10/d: d 20 -> 0.5 m, 6.25 -> 1.6 m, 4 -> 2.5 m, 1.25 -> 8 m, 0.625 -> 16 m.
    EXPECT_EQ(LabelScorer::binOf(20.0, kGeometry), 0);
    EXPECT_EQ(LabelScorer::binOf(6.25, kGeometry), 1);
    EXPECT_EQ(LabelScorer::binOf(4.0, kGeometry), 2);
    EXPECT_EQ(LabelScorer::binOf(1.25, kGeometry), 8);
    EXPECT_EQ(LabelScorer::binOf(0.625, kGeometry), kBeyondBin);
    EXPECT_EQ(LabelScorer::binOf(0.0, kGeometry), kNoRangeBin);
}

TEST(LabelScorer, countsOneVsRestAndSkipsIgnore) {
    // GT       1 1 2 3      result  1 2 2 0
    //          4 0 X 1              4 1 3 1     (X = 255: skipped, 7 pixels scored)
    const cv::Mat truth = labelImage(2, 4, {kG, kG, kT, kW, kO, kU, kX, kG});
    const cv::Mat result = labelImage(2, 4, {kG, kT, kT, kU, kO, kG, kW, kG});
    const cv::Mat disparity(2, 4, CV_32FC1, cv::Scalar(4.0));  // all at 2.5 m (bin 2)
    LabelScorer sut;

    ASSERT_TRUE(sut.addFrame(truth, disparity, result, kGeometry).ok());

    // ground: TP (0,0),(1,3); FN (0,1); FP (1,1); TN the other 3.
    expectCounts(sut.binCounts(kGroundIndex, 2), 2, 1, 1, 3);
    // trunk: TP (0,2); FP (0,1).   water: FN (0,3).   obstacle: TP (1,0).
    expectCounts(sut.binCounts(kTrunkIndex, 2), 1, 1, 0, 5);
    expectCounts(sut.binCounts(kWaterIndex, 2), 0, 0, 1, 6);
    expectCounts(sut.binCounts(kObstacleIndex, 2), 1, 0, 0, 6);
    EXPECT_EQ(sut.ignoredPixels(), 1);
    EXPECT_EQ(sut.binCounts(kGroundIndex, 3).total(), 0);
    const ClassRates ground = ratesOf(sut.binCounts(kGroundIndex, 2));
    EXPECT_NEAR(ground.tpr, 2.0 / 3.0, kTol);
    EXPECT_NEAR(ground.fnr, 1.0 / 3.0, kTol);
    EXPECT_NEAR(ground.fpr, 1.0 / 4.0, kTol);
    EXPECT_NEAR(ground.tnr, 3.0 / 4.0, kTol);
    EXPECT_NEAR(ground.accuracy, 5.0 / 7.0, kTol);
    EXPECT_NEAR(ground.iou, 2.0 / 4.0, kTol);
}

TEST(LabelScorer, summariesExcludePixelsWithoutRange) {
    // All GT ground. d: 20 (0.5 m), 4 (2.5 m), 1.25 (8 m), 0 (none), 0.625 (16 m).
    // The result misses the no-range pixel only.
    const cv::Mat truth = labelImage(1, 5, {kG, kG, kG, kG, kG});
    const cv::Mat result = labelImage(1, 5, {kG, kG, kG, kU, kG});
    const cv::Mat disparity = disparityImage(1, 5, {20.0F, 4.0F, 1.25F, 0.0F, 0.625F});
    constexpr double kExtraRangeM = 8.5;
    LabelScorer sut({kExtraRangeM});

    ASSERT_TRUE(sut.addFrame(truth, disparity, result, kGeometry).ok());

    expectCounts(sut.binCounts(kGroundIndex, 0), 1, 0, 0, 0);
    expectCounts(sut.binCounts(kGroundIndex, 2), 1, 0, 0, 0);
    expectCounts(sut.binCounts(kGroundIndex, 8), 1, 0, 0, 0);
    expectCounts(sut.binCounts(kGroundIndex, kBeyondBin), 1, 0, 0, 0);
    expectCounts(sut.binCounts(kGroundIndex, kNoRangeBin), 0, 0, 1, 0);
    ASSERT_EQ(sut.summaryRangesM().size(), 4U);                    // 7, 8, 10, 8.5
    expectCounts(sut.summaryCounts(0)[kGroundIndex], 2, 0, 0, 0);  // < 7 m
    expectCounts(sut.summaryCounts(1)[kGroundIndex], 2, 0, 0, 0);  // < 8 m: 8 m itself is out
    expectCounts(sut.summaryCounts(2)[kGroundIndex], 3, 0, 0, 0);  // < 10 m
    expectCounts(sut.summaryCounts(3)[kGroundIndex], 3, 0, 0, 0);  // < 8.5 m
    expectCounts(sut.overallCounts()[kGroundIndex], 4, 0, 1, 0);
}

TEST(LabelScorer, duplicateSummaryRangeIsDropped) {
    LabelScorer sut({10.0});
    EXPECT_EQ(sut.summaryRangesM().size(), kStandardSummaryRangesM.size());
}

TEST(LabelScorer, rejectsSizeMismatch) {
    const cv::Mat truth(2, 4, CV_8UC1, cv::Scalar(kG));
    const cv::Mat result(2, 5, CV_8UC1, cv::Scalar(kG));
    const cv::Mat disparity(2, 4, CV_32FC1, cv::Scalar(4.0));
    LabelScorer sut;

    const Status status = sut.addFrame(truth, disparity, result, kGeometry);

    EXPECT_FALSE(status.ok());
    EXPECT_NE(status.error().message.find("5x2"), std::string::npos);
}

TEST(ClassRates, undefinedRatesAreNaN) {
    const ClassRates sut = ratesOf(ConfusionCounts{});
    EXPECT_TRUE(std::isnan(sut.tpr));
    EXPECT_TRUE(std::isnan(sut.fpr));
    EXPECT_TRUE(std::isnan(sut.iou));
}

TEST(Stats, medianOfOddAndEvenCounts) {
    EXPECT_DOUBLE_EQ(median({5.0, 1.0, 3.0}), 3.0);
    EXPECT_DOUBLE_EQ(median({4.0, 1.0, 3.0, 2.0}), 2.5);
    EXPECT_TRUE(std::isnan(median({})));
}

// 40 x 60 labels: trunk A columns 10..14, rows 5..29 (25 rows x 5 px) with a
// root flare columns 8..16, rows 30..34 (5 rows x 9 px), d = 5 (2 m); trunk B
// columns 40..43, rows 5..34, d = 4 (2.5 m); a 2x2 speck (below the minimum).
struct TrunkScene {
    cv::Mat labels = cv::Mat(40, 60, CV_8UC1, cv::Scalar(kG));
    cv::Mat disparity = cv::Mat(40, 60, CV_32FC1, cv::Scalar(1.0));

    TrunkScene() {
        paint(cv::Rect(10, 5, 5, 25), 5.0F);
        paint(cv::Rect(8, 30, 9, 5), 5.0F);
        paint(cv::Rect(40, 5, 4, 30), 4.0F);
        paint(cv::Rect(55, 1, 2, 2), 4.0F);
    }
    void paint(const cv::Rect& box, float disparityPx) {
        labels(box).setTo(kT);
        disparity(box).setTo(disparityPx);
    }
};

TEST(TrunkObjects, extractsComponentsWithMedianRangeAndWidth) {
    const TrunkScene scene;
    constexpr int kMinPixels = 30;

    const auto sut = extractObjects(scene.labels, scene.disparity, kGeometry, kMinPixels);

    ASSERT_EQ(sut.size(), 2U);
    EXPECT_EQ(sut[0].uMinPx, 8);
    EXPECT_EQ(sut[0].uMaxPx, 16);
    EXPECT_EQ(sut[0].pixelCount, 25 * 5 + 5 * 9);
    EXPECT_NEAR(sut[0].depthM, 2.0, kTol);
    EXPECT_NEAR(sut[0].diameterM, 5 * 2.0 / 100.0, kTol);  // median row width 5 px
    EXPECT_EQ(sut[1].uMinPx, 40);
    EXPECT_EQ(sut[1].uMaxPx, 43);
    EXPECT_NEAR(sut[1].depthM, 2.5, kTol);
    EXPECT_NEAR(sut[1].diameterM, 4 * 2.5 / 100.0, kTol);
}

TEST(TrunkObjects, withoutDisparityRangeIsUnknown) {
    const TrunkScene scene;
    const auto sut = extractObjects(scene.labels, cv::Mat(), kGeometry, 1);
    ASSERT_EQ(sut.size(), 3U);
    EXPECT_TRUE(std::isnan(sut[0].depthM));
    EXPECT_TRUE(std::isnan(sut[0].diameterM));
}

TEST(TrunkObjects, columnIouOfSpans) {
    const TrunkObject a{0, 9, 1.0, 0.1, 1.0, 0};
    const TrunkObject b{5, 14, 1.0, 0.1, 1.0, 0};
    const TrunkObject c{20, 29, 1.0, 0.1, 1.0, 0};
    EXPECT_NEAR(columnIou(a, b), 5.0 / 15.0, kTol);
    EXPECT_NEAR(columnIou(a, c), 0.0, kTol);
    EXPECT_NEAR(columnIou(a, a), 1.0, kTol);
}

TrunkObject trunk(int uMin, int uMax, double depthM, double diameterM) {
    return TrunkObject{uMin, uMax, depthM, diameterM, 1.0, 0};
}

TEST(TrunkScorer, countsMissFalseTrunkAndDiameterError) {
    const std::vector<TrunkObject> truth = {trunk(10, 14, 2.0, 0.10), trunk(40, 43, 2.5, 0.10)};
    const std::vector<TrunkObject> detected = {
        trunk(11, 15, 2.1, 0.12),  // matches truth 0 (IoU 4/6, 5 % range): diameter error 20 %
        trunk(25, 29, 3.0, 0.10),  // overlaps nothing: false trunk
        trunk(40, 43, 4.0, 0.10),  // right columns, range off by 60 % > 20 %: false; truth 1 missed
    };
    TrunkScorer sut;

    sut.addFrame(truth, detected);

    const TrunkCounts& c = sut.counts();
    EXPECT_EQ(c.truthObjects, 2);
    EXPECT_EQ(c.matchedTruth, 1);
    EXPECT_EQ(c.detections, 3);
    EXPECT_EQ(c.matchedDetections, 1);
    EXPECT_EQ(c.falseTrunks(), 2);
    const TrunkRates rates = ratesOf(c);
    EXPECT_NEAR(rates.recall, 0.5, kTol);
    EXPECT_NEAR(rates.precision, 1.0 / 3.0, kTol);
    EXPECT_NEAR(rates.falseTrunksPerFrame, 2.0, kTol);
    EXPECT_NEAR(rates.medianDiameterRelError, 0.2, kTol);
}

TEST(TrunkScorer, oneDetectionMatchesOneTruthOnly) {
    const std::vector<TrunkObject> truth = {trunk(10, 19, 2.0, 0.1), trunk(12, 21, 2.0, 0.1)};
    const std::vector<TrunkObject> detected = {trunk(10, 20, 2.0, 0.1)};
    TrunkScorer sut;

    sut.addFrame(truth, detected);

    EXPECT_EQ(sut.counts().matchedTruth, 1);
    EXPECT_EQ(sut.counts().matchedDetections, 1);
}

TEST(TrunkScorer, countsTrunksSeenNarrowApart) {
    // Three GT trunks: one wide and found, one seen as a 0.05 m sliver and
    // missed, one seen 0.06 m wide and found.
    const std::vector<TrunkObject> truth = {trunk(10, 19, 3.0, 0.30), trunk(40, 41, 4.0, 0.05),
                                            trunk(60, 61, 4.0, 0.06)};
    const std::vector<TrunkObject> detected = {trunk(10, 19, 3.0, 0.30), trunk(60, 62, 4.0, 0.08)};
    TrunkScorer sut;
    ASSERT_DOUBLE_EQ(sut.config().narrowDiameterM, 0.08);

    sut.addFrame(truth, detected);

    const TrunkCounts& c = sut.counts();
    EXPECT_EQ(c.truthObjects, 3);
    EXPECT_EQ(c.matchedTruth, 2);
    EXPECT_EQ(c.narrowTruth, 2);
    EXPECT_EQ(c.narrowMatchedTruth, 1);
    const TrunkRates rates = ratesOf(c);
    EXPECT_NEAR(rates.recall, 2.0 / 3.0, kTol);  // the narrow ones stay in
    EXPECT_NEAR(rates.recallWithoutNarrow, 1.0, kTol);
}

TEST(TrunkScorer, recallWithoutNarrowIsUnknownWhenEveryTrunkIsNarrow) {
    TrunkScorer sut;

    sut.addFrame({trunk(40, 41, 4.0, 0.05)}, {});

    EXPECT_TRUE(std::isnan(ratesOf(sut.counts()).recallWithoutNarrow));
    EXPECT_NEAR(ratesOf(sut.counts()).recall, 0.0, kTol);
}

TEST(TrunkScorer, restrictsToMaxRange) {
    TrunkMatchConfig config;
    config.maxRangeM = 10.0;
    // A far trunk found at 12 m, an unmatched far detection, an unmatched detection of unknown
    // range.
    const std::vector<TrunkObject> truth = {trunk(10, 14, 12.0, 0.3)};
    const std::vector<TrunkObject> detected = {trunk(10, 14, 12.0, 0.3), trunk(30, 34, 11.0, 0.3),
                                               trunk(50, 54, std::nan(""), std::nan(""))};
    TrunkScorer sut(config);

    sut.addFrame(truth, detected);

    EXPECT_EQ(sut.counts().truthObjects, 0);
    EXPECT_EQ(sut.counts().detections, 1);  // only the unknown-range one
    EXPECT_EQ(sut.counts().falseTrunks(), 1);
    EXPECT_TRUE(sut.counts().diameterRelErrors.empty());
}

class TrunksCsv : public ::testing::Test {
  protected:
    std::filesystem::path path_ =
        std::filesystem::path(::testing::TempDir()) / "canopy_eval_trunks.csv";
    void write(const std::string& text) { std::ofstream(path_) << text; }
    void TearDown() override { std::filesystem::remove(path_); }
};

TEST_F(TrunksCsv, readsDetectionsPerFrame) {
    write(
        "frame,u_min,u_max,depth_m,range_m,bearing_deg,diameter_m,confidence\n"
        "0,10,14,2.5,2.7,-3.0,0.21,0.9\n"
        "0,40,43,5.0,5.1,4.0,,0.5\n"
        "2,1,3,nan,nan,0.0,nan,1\n");

    const auto sut = readTrunksCsv(path_);

    ASSERT_TRUE(sut.ok()) << sut.error().message;
    ASSERT_EQ(sut->size(), 2U);
    ASSERT_EQ(sut->at(0).size(), 2U);
    EXPECT_EQ(sut->at(0)[0].uMinPx, 10);
    EXPECT_EQ(sut->at(0)[0].uMaxPx, 14);
    EXPECT_NEAR(sut->at(0)[0].depthM, 2.5, kTol);  // depth_m, not range_m
    EXPECT_NEAR(sut->at(0)[0].diameterM, 0.21, kTol);
    EXPECT_NEAR(sut->at(0)[0].confidence, 0.9, kTol);
    EXPECT_TRUE(std::isnan(sut->at(0)[1].diameterM));
    EXPECT_TRUE(std::isnan(sut->at(2)[0].depthM));
}

TEST_F(TrunksCsv, rangeWithoutDepthIsRefusedNotTakenForTheDepth) {
    // The layout before depth_m: its range_m held the depth, today's is the axis.
    write("frame,u_min,u_max,range_m,bearing_deg,diameter_m,confidence\n0,10,14,2.5,0,0.2,1\n");

    const auto sut = readTrunksCsv(path_);

    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find("no depth_m"), std::string::npos) << sut.error().message;
}

TEST_F(TrunksCsv, badLineNamesFileAndLine) {
    write(
        "frame,u_min,u_max,depth_m,range_m,bearing_deg,diameter_m,confidence\n0,10,14,2.5,2.6,0,0."
        "2,"
        "1\n1,abc,3,1,1.1,0,0.1,1\n");

    const auto sut = readTrunksCsv(path_);

    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find(path_.string() + ":3"), std::string::npos)
        << sut.error().message;
}

TEST(DisparityMetrics, badPixelsAndDensityByHand) {
    // GT 10 everywhere but index 4 (none). Estimates: errors 0.5, 1.5, 3, missing, -, 0.
    const cv::Mat truth = disparityImage(1, 6, {10.0F, 10.0F, 10.0F, 10.0F, 0.0F, 10.0F});
    const cv::Mat estimate = disparityImage(1, 6, {10.5F, 11.5F, 13.0F, 0.0F, 5.0F, 10.0F});
    DisparityCounts counts;

    ASSERT_TRUE(accumulateDisparity(truth, estimate, {}, counts).ok());
    const DisparityRates sut = ratesOf(counts);

    EXPECT_EQ(counts.truthValid, 5);
    EXPECT_EQ(counts.estimated, 4);
    EXPECT_NEAR(sut.badAll[0], (2.0 + 1.0) / 5.0, kTol);  // 1.5 and 3 bad, plus the missing one
    EXPECT_NEAR(sut.badAll[1], (1.0 + 1.0) / 5.0, kTol);  // 3 bad, plus the missing one
    EXPECT_NEAR(sut.badValid[0], 2.0 / 4.0, kTol);
    EXPECT_NEAR(sut.badValid[1], 1.0 / 4.0, kTol);
    EXPECT_NEAR(sut.density, 4.0 / 5.0, kTol);
}

TEST(DisparityMetrics, maskKeepsOnly255AndMinTruthLimitsRange) {
    const cv::Mat truth = disparityImage(1, 6, {10.0F, 10.0F, 10.0F, 10.0F, 0.0F, 4.0F});
    const cv::Mat estimate = disparityImage(1, 6, {10.5F, 11.5F, 13.0F, 0.0F, 5.0F, 4.0F});
    const cv::Mat mask = labelImage(1, 6, {255, 0, 0, 255, 255, 128});
    DisparityCounts masked;
    DisparityCounts near;
    constexpr double kMinTruthPx = 5.0;

    ASSERT_TRUE(accumulateDisparity(truth, estimate, mask, masked).ok());
    ASSERT_TRUE(accumulateDisparity(truth, estimate, {}, near, kMinTruthPx).ok());

    EXPECT_EQ(masked.truthValid, 2);  // indices 0 and 3
    EXPECT_EQ(masked.estimated, 1);
    EXPECT_NEAR(ratesOf(masked).badAll[0], 0.5, kTol);
    EXPECT_EQ(near.truthValid, 4);  // index 5 (d = 4 < 5) is out of range
}

TEST(DisparityMetrics, rejectsSizeMismatch) {
    DisparityCounts counts;
    const Status sut = accumulateDisparity(cv::Mat(2, 2, CV_32FC1, cv::Scalar(1.0)),
                                           cv::Mat(2, 3, CV_32FC1, cv::Scalar(1.0)), {}, counts);
    EXPECT_FALSE(sut.ok());
}

}  // namespace
}  // namespace canopy::eval
