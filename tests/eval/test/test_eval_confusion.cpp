// Unit tests of the full confusion matrix and the hazard figures drawn from
// it, on hand-made label images whose counts are worked out in the comments.
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "canopy/eval/label_metrics.h"

namespace canopy::eval {
namespace {

constexpr double kTol = 1e-9;
constexpr uint8_t kU = toByte(ClassId::kUnknown);
constexpr uint8_t kG = toByte(ClassId::kGround);
constexpr uint8_t kT = toByte(ClassId::kTrunk);
constexpr uint8_t kW = toByte(ClassId::kWater);
constexpr uint8_t kO = toByte(ClassId::kObstacle);
constexpr uint8_t kX = toByte(ClassId::kIgnore);
constexpr uint8_t kOutOfTable = 7;  // no class: counts as unknown

// f*B = 10 px*m: Z = 10 / d.
const StereoGeometry kGeometry{100.0, 0.1};

cv::Mat labelImage(int rows, int cols, std::initializer_list<uint8_t> values) {
    CV_Assert(static_cast<int>(values.size()) == rows * cols);
    return cv::Mat(std::vector<uint8_t>(values), true).reshape(1, rows).clone();
}

TEST(ConfusionMatrix, truthRowsPredictionColumnsIgnoreSkipped) {
    // GT      G G T O O O X      result  G T T T O U G
    // (X = 255 is skipped whatever the result says)
    const cv::Mat truth = labelImage(1, 7, {kG, kG, kT, kO, kO, kO, kX});
    const cv::Mat result = labelImage(1, 7, {kG, kT, kT, kT, kO, kU, kG});
    const cv::Mat disparity(1, 7, CV_32FC1, cv::Scalar(4.0));  // 2.5 m: bin 2
    LabelScorer sut;

    ASSERT_TRUE(sut.addFrame(truth, disparity, result, kGeometry).ok());

    const ConfusionMatrix& m = sut.binMatrix(2);
    EXPECT_EQ(m.total(), 6);
    EXPECT_EQ(m.at(ClassId::kGround, ClassId::kGround), 1);
    EXPECT_EQ(m.at(ClassId::kGround, ClassId::kTrunk), 1);
    EXPECT_EQ(m.at(ClassId::kTrunk, ClassId::kTrunk), 1);
    EXPECT_EQ(m.at(ClassId::kObstacle, ClassId::kTrunk), 1);
    EXPECT_EQ(m.at(ClassId::kObstacle, ClassId::kObstacle), 1);
    EXPECT_EQ(m.at(ClassId::kObstacle, ClassId::kUnknown), 1);
    EXPECT_EQ(m.truthTotal(ClassId::kObstacle), 3);
    EXPECT_EQ(sut.binMatrix(3).total(), 0);
    EXPECT_EQ(sut.summaryMatrix(0).total(), 6);  // all within 7 m
    EXPECT_EQ(sut.overallMatrix().total(), 6);
}

TEST(ConfusionMatrix, valueOutsideTheTableCountsAsUnknown) {
    ConfusionMatrix sut;

    sut.add(kW, kOutOfTable);
    sut.add(kOutOfTable, kG);

    EXPECT_EQ(sut.at(ClassId::kWater, ClassId::kUnknown), 1);
    EXPECT_EQ(sut.at(ClassId::kUnknown, ClassId::kGround), 1);
    EXPECT_EQ(sut.total(), 2);
}

TEST(ConfusionMatrix, summariesFollowTheTruthRange) {
    // d 20 -> 0.5 m, 1.25 -> 8 m, 0 -> no range: within 7 m holds only the first.
    const cv::Mat truth = labelImage(1, 3, {kO, kO, kO});
    const cv::Mat result = labelImage(1, 3, {kO, kT, kU});
    const cv::Mat disparity = (cv::Mat_<float>(1, 3) << 20.0F, 1.25F, 0.0F);
    LabelScorer sut;

    ASSERT_TRUE(sut.addFrame(truth, disparity, result, kGeometry).ok());

    EXPECT_EQ(sut.summaryMatrix(0).at(ClassId::kObstacle, ClassId::kObstacle), 1);
    EXPECT_EQ(sut.summaryMatrix(0).total(), 1);
    EXPECT_EQ(sut.summaryMatrix(2).total(), 2);  // < 10 m
    EXPECT_EQ(sut.binMatrix(kNoRangeBin).at(ClassId::kObstacle, ClassId::kUnknown), 1);
    EXPECT_EQ(sut.overallMatrix().total(), 3);
}

TEST(HazardFigures, fromTheMatrixByHand) {
    // Truth trunk: 3 as trunk, 1 as ground. Truth obstacle (a ditch counts
    // here too): 2 as obstacle, 1 as trunk, 1 as unknown. Truth ground: 5 as
    // ground, 1 as obstacle, 1 as trunk, 1 as water.
    ConfusionMatrix sut;
    for (int i = 0; i < 3; ++i) sut.add(kT, kT);
    sut.add(kT, kG);
    for (int i = 0; i < 2; ++i) sut.add(kO, kO);
    sut.add(kO, kT);
    sut.add(kO, kU);
    for (int i = 0; i < 5; ++i) sut.add(kG, kG);
    sut.add(kG, kO);
    sut.add(kG, kT);
    sut.add(kG, kW);

    const HazardFigures figures = hazardFiguresOf(sut);

    EXPECT_NEAR(figures.hazardRecall, (3.0 + 2.0 + 1.0) / 8.0, kTol);
    EXPECT_NEAR(figures.obstacleAsTrunk, 1.0 / 4.0, kTol);
    EXPECT_NEAR(figures.obstacleAsObstacle, 2.0 / 4.0, kTol);
    EXPECT_NEAR(figures.groundAsHazard, 2.0 / 8.0, kTol);
}

TEST(HazardFigures, undefinedWithoutTheTruthClass) {
    ConfusionMatrix sut;
    sut.add(kW, kW);

    const HazardFigures figures = hazardFiguresOf(sut);

    EXPECT_TRUE(std::isnan(figures.hazardRecall));
    EXPECT_TRUE(std::isnan(figures.obstacleAsTrunk));
    EXPECT_TRUE(std::isnan(figures.groundAsHazard));
}

}  // namespace
}  // namespace canopy::eval
