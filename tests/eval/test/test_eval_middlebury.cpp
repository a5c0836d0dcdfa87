// Middlebury v2 loading (GT scaling per scene, palette PNGs) and scoring,
// against the shared copy of the benchmark. Skips when the data is absent.
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "canopy/eval/middlebury.h"

namespace canopy::eval {
namespace {

const std::filesystem::path kRoot = CANOPY_MIDDLEBURY_ROOT;
constexpr double kTol = 1e-6;
constexpr uint8_t kInRegion = 255;

struct SceneFacts {
    const char* name;
    double scale;
    int maxDisparityPx;
    double minTruthPx;  // over pixels with GT
    double maxTruthPx;
};

// From shared/data/middlebury-v2/SOURCE.txt ("Checked here").
const SceneFacts kFacts[] = {
    {"cones", 4.0, 59, 5.5, 55.0},
    {"teddy", 4.0, 59, 12.5, 52.75},
    {"tsukuba", 16.0, 15, 5.0, 14.0},
    {"venus", 8.0, 19, 3.0, 19.75},
};

class MiddleburyData : public ::testing::TestWithParam<SceneFacts> {
  protected:
    void SetUp() override {
        if (!std::filesystem::is_directory(kRoot)) GTEST_SKIP() << kRoot << " absent";
    }
};

TEST_P(MiddleburyData, loadsWithSceneScale) {
    const SceneFacts facts = GetParam();

    const auto sut = loadMiddleburyScene(kRoot, facts.name);

    ASSERT_TRUE(sut.ok()) << sut.error().message;
    EXPECT_DOUBLE_EQ(sut->scale, facts.scale);
    EXPECT_EQ(sut->maxDisparityPx, facts.maxDisparityPx);
    double minPx = 0.0;
    double maxPx = 0.0;
    cv::minMaxLoc(sut->truthPx, nullptr, &maxPx);
    cv::minMaxLoc(sut->truthPx, &minPx, nullptr, nullptr, nullptr, sut->truthPx > 0.0);
    EXPECT_NEAR(minPx, facts.minTruthPx, kTol);
    EXPECT_NEAR(maxPx, facts.maxTruthPx, kTol);
    EXPECT_EQ(sut->leftBgr.size(), sut->truthPx.size());
    EXPECT_EQ(sut->rightBgr.size(), sut->truthPx.size());
}

TEST_P(MiddleburyData, regionsNestAsInTheBenchmark) {
    const auto sut = loadMiddleburyScene(kRoot, GetParam().name);
    ASSERT_TRUE(sut.ok()) << sut.error().message;

    const cv::Mat nonocc = sut->mask(MiddleburyRegion::kNonOcc) == kInRegion;
    const cv::Mat all = sut->mask(MiddleburyRegion::kAll) == kInRegion;
    const cv::Mat disc = sut->mask(MiddleburyRegion::kDisc) == kInRegion;

    EXPECT_GT(cv::countNonZero(disc), 0);
    EXPECT_LT(cv::countNonZero(disc), cv::countNonZero(nonocc));
    EXPECT_LT(cv::countNonZero(nonocc), cv::countNonZero(all));
    EXPECT_EQ(cv::countNonZero(nonocc & ~all), 0);  // nonocc is inside all
}

TEST_P(MiddleburyData, groundTruthAgainstItselfIsPerfect) {
    const auto scene = loadMiddleburyScene(kRoot, GetParam().name);
    ASSERT_TRUE(scene.ok()) << scene.error().message;

    const auto sut = scoreMiddlebury(scene.value(), scene->truthPx);

    ASSERT_TRUE(sut.ok()) << sut.error().message;
    for (auto region : kMiddleburyRegions) {
        const DisparityRates rates = ratesOf(sut->region(region));
        EXPECT_GT(sut->region(region).truthValid, 0) << regionName(region);
        EXPECT_NEAR(rates.badAll[0], 0.0, kTol) << regionName(region);
        EXPECT_NEAR(rates.badAll[1], 0.0, kTol) << regionName(region);
        EXPECT_NEAR(rates.density, 1.0, kTol) << regionName(region);
    }
}

TEST_P(MiddleburyData, shiftedEstimateIsBadAtOnePixelOnly) {
    constexpr double kShiftPx = 1.5;
    const auto scene = loadMiddleburyScene(kRoot, GetParam().name);
    ASSERT_TRUE(scene.ok()) << scene.error().message;
    cv::Mat shifted = scene->truthPx + kShiftPx;

    const auto sut = scoreMiddlebury(scene.value(), shifted);

    ASSERT_TRUE(sut.ok());
    const DisparityRates rates = ratesOf(sut->region(MiddleburyRegion::kNonOcc));
    EXPECT_NEAR(rates.badValid[0], 1.0, kTol);
    EXPECT_NEAR(rates.badValid[1], 0.0, kTol);
}

INSTANTIATE_TEST_SUITE_P(Scenes, MiddleburyData, ::testing::ValuesIn(kFacts),
                         [](const auto& testInfo) { return std::string(testInfo.param.name); });

TEST(Middlebury, listsScenesSorted) {
    if (!std::filesystem::is_directory(kRoot)) GTEST_SKIP() << kRoot << " absent";
    const auto sut = listMiddleburyScenes(kRoot);
    ASSERT_TRUE(sut.ok());
    EXPECT_EQ(sut.value(), (std::vector<std::string>{"cones", "teddy", "tsukuba", "venus"}));
}

TEST(Middlebury, missingSceneNamesTheFile) {
    const auto sut = loadMiddleburyScene(kRoot, "no-such-scene");
    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find("no-such-scene"), std::string::npos);
}

TEST(Middlebury, rejectsResultOfWrongSize) {
    MiddleburyScene scene;
    scene.truthPx = cv::Mat(4, 4, CV_32FC1, cv::Scalar(1.0));
    const auto sut = scoreMiddlebury(scene, cv::Mat(4, 5, CV_32FC1, cv::Scalar(1.0)));
    EXPECT_FALSE(sut.ok());
}

}  // namespace
}  // namespace canopy::eval
