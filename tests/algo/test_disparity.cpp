// DisparityStage: accuracy on a random-dot pair with a known shift, and
// parameter validation.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "canopy/algo/disparity.h"
#include "synthetic_scene.h"

namespace canopy::algo {
namespace {

constexpr int kShiftPx = 12;
constexpr double kTolerancePx = 0.25;
constexpr double kMinAccurateFraction = 0.9;
constexpr uint32_t kSeed = 7;
const cv::Size kSize(320, 240);

// Fraction of interior pixels (away from the left border where the right
// image has no match, and from the block margins) within tolerance of the shift.
double accurateFraction(const cv::Mat& disparityPx, int marginPx, int numDisparities = 64) {
    int accurate = 0, total = 0;
    for (int v = marginPx; v < disparityPx.rows - marginPx; ++v)
        for (int u = marginPx + numDisparities; u < disparityPx.cols - marginPx; ++u, ++total)
            if (std::abs(static_cast<double>(disparityPx.at<float>(v, u)) - kShiftPx) <=
                kTolerancePx)
                ++accurate;
    return static_cast<double>(accurate) / total;
}

class DisparityAccuracy : public ::testing::TestWithParam<DisparityAlgorithm> {};

TEST_P(DisparityAccuracy, RandomDotShiftRecoveredWithinQuarterPixel) {
    cv::Mat left, right;
    test::randomDotPair(kSize, kShiftPx, kSeed, left, right);
    DisparityParams params;
    params.algorithm = GetParam();
    params.blockSizePx = GetParam() == DisparityAlgorithm::kBlockMatching ? 11 : 5;
    auto sut = DisparityStage::create(params, kSize);
    ASSERT_TRUE(sut.ok()) << sut.error().message;
    cv::Mat disparity;

    sut->compute(left, right, disparity);

    ASSERT_EQ(disparity.type(), CV_32FC1);
    ASSERT_EQ(disparity.size(), kSize);
    EXPECT_GT(accurateFraction(disparity, params.blockSizePx), kMinAccurateFraction);
}

INSTANTIATE_TEST_SUITE_P(AllMatchers, DisparityAccuracy,
                         ::testing::Values(DisparityAlgorithm::kBlockMatching,
                                           DisparityAlgorithm::kSgbm,
                                           DisparityAlgorithm::kSgbm3Way));

// 80 disparities has no compile-time kernel: exercises the generic one.
TEST(DisparityStage, BlockMatchingWithUncommonDisparityCount) {
    constexpr int kUncommonDisparities = 80;
    cv::Mat left, right;
    test::randomDotPair(kSize, kShiftPx, kSeed, left, right);
    DisparityParams params;
    params.numDisparities = kUncommonDisparities;
    auto sut = DisparityStage::create(params, kSize);
    ASSERT_TRUE(sut.ok()) << sut.error().message;
    cv::Mat disparity;

    sut->compute(left, right, disparity);

    EXPECT_GT(accurateFraction(disparity, params.blockSizePx, kUncommonDisparities),
              kMinAccurateFraction);
}

TEST(DisparityStage, TexturelessImageIsInvalidNotZero) {
    const cv::Mat flat(kSize, CV_8UC1, cv::Scalar(128));
    for (auto algorithm : {DisparityAlgorithm::kBlockMatching, DisparityAlgorithm::kSgbm}) {
        DisparityParams params;
        params.algorithm = algorithm;
        auto sut = DisparityStage::create(params, kSize);
        ASSERT_TRUE(sut.ok());
        cv::Mat disparity;

        sut->compute(flat, flat, disparity);

        EXPECT_EQ(cv::countNonZero(disparity > 0.0), 0)
            << "algorithm " << static_cast<int>(algorithm);
    }
}

struct BadParam {
    const char* name = nullptr;  // expected in the error message
    DisparityParams params;
};

DisparityParams with(void (*edit)(DisparityParams&)) {
    DisparityParams p;
    edit(p);
    return p;
}

TEST(DisparityStage, CreateRejectsBadParamsNamingThem) {
    const BadParam cases[] = {
        {"num_disparities", with([](DisparityParams& p) { p.numDisparities = 40; })},
        {"num_disparities", with([](DisparityParams& p) { p.numDisparities = 0; })},
        {"block_size_px", with([](DisparityParams& p) { p.blockSizePx = 10; })},
        {"block_size_px", with([](DisparityParams& p) { p.blockSizePx = 3; })},
        {"texture_threshold", with([](DisparityParams& p) { p.textureThreshold = -1; })},
        {"uniqueness_ratio_pct", with([](DisparityParams& p) { p.uniquenessRatioPct = 101; })},
        {"speckle_window_px", with([](DisparityParams& p) { p.speckleWindowPx = -5; })},
        {"speckle_range_px", with([](DisparityParams& p) { p.speckleRangePx = 0; })},
    };
    for (const auto& bad : cases) {
        auto sut = DisparityStage::create(bad.params, kSize);

        ASSERT_FALSE(sut.ok()) << bad.name;
        EXPECT_NE(sut.error().message.find(bad.name), std::string::npos) << sut.error().message;
    }
}

TEST(DisparityStage, CreateAcceptsDefaults) {
    auto sut = DisparityStage::create(DisparityParams{}, kSize);

    EXPECT_TRUE(sut.ok());
}

}  // namespace
}  // namespace canopy::algo
