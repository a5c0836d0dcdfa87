// DisparityStage: accuracy on a random-dot pair with a known shift, and
// parameter validation.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>

#include "block_matcher.h"  // algo/src: the matcher's kernels, pinned per instruction set
#include "canopy/algo/disparity.h"
#include "sgm_matcher.h"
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
                                           DisparityAlgorithm::kSgbm, DisparityAlgorithm::kSgbm3Way,
                                           DisparityAlgorithm::kSgm));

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

// Fractions of the pixels in columns [u0, u1) (block margins off) that are
// within tolerance of the shift, and that are valid but wrong.
struct ColumnScore {
    double accurate = 0.0;
    double wrong = 0.0;
};
ColumnScore scoreColumns(const cv::Mat& disparityPx, int marginPx, int u0, int u1) {
    int accurate = 0, wrong = 0, total = 0;
    for (int v = marginPx; v < disparityPx.rows - marginPx; ++v)
        for (int u = u0; u < u1; ++u, ++total) {
            const double d = disparityPx.at<float>(v, u);
            const bool good = std::abs(d - kShiftPx) <= kTolerancePx;
            accurate += good;
            wrong += d > 0.0 && !good;
        }
    return {static_cast<double>(accurate) / total, static_cast<double>(wrong) / total};
}

TEST(DisparityStage, LeftBandIsMatchedOverTheDisparitiesThatFit) {
    // Columns left of num_disparities: StereoBM gives nothing there. Where
    // the true disparity fits (u - r > shift) the band is matched; further
    // left the match lies outside the right image and must stay (almost
    // all) invalid rather than wrong.
    cv::Mat left, right;
    test::randomDotPair(kSize, kShiftPx, kSeed, left, right);
    DisparityParams params;
    const int r = params.blockSizePx / 2;
    cv::Mat withBand, withoutBand;
    auto sut = DisparityStage::create(params, kSize);
    ASSERT_TRUE(sut.ok()) << sut.error().message;
    sut->compute(left, right, withBand);
    params.matchLeftBand = false;
    auto off = DisparityStage::create(params, kSize);
    ASSERT_TRUE(off.ok());
    off->compute(left, right, withoutBand);

    const ColumnScore band =
        scoreColumns(withBand, params.blockSizePx, kShiftPx + r + 2, params.numDisparities);
    EXPECT_GT(band.accurate, kMinAccurateFraction);
    constexpr double kMaxWrongFraction = 0.05;
    EXPECT_LT(scoreColumns(withBand, params.blockSizePx, 0, kShiftPx + r).wrong, kMaxWrongFraction);
    const ColumnScore none =
        scoreColumns(withoutBand, params.blockSizePx, 0, params.numDisparities);
    EXPECT_EQ(none.accurate + none.wrong, 0.0);
    // Away from the band (where no right pixel the left-right check uses
    // has band evidence) both agree exactly.
    const int firstUnaffected = 2 * params.numDisparities + r;
    const cv::Rect interior(firstUnaffected, 0, kSize.width - firstUnaffected, kSize.height);
    EXPECT_EQ(cv::norm(withBand(interior), withoutBand(interior), cv::NORM_INF), 0.0);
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

// The matcher's row kernels are built for baseline x86-64 and for AVX2 and
// picked at run time. They must agree bit for bit, including ties (the first
// disparity holding the minimum wins), uniqueness rejections, the left band
// and the left-right check: a pair of unrelated random images has plenty of
// all of them, a shifted pair has clean matches.
TEST(BlockMatcherKernels, EveryInstructionSetGivesTheSameDisparities) {
    constexpr int kCap = 31;
    constexpr int kBlockPx = 9;
    constexpr int kUniquenessPct = 5;
    constexpr int kLrMaxDiffPx = 1;
    constexpr int16_t kInvalid = -16;
    cv::Mat shiftedLeft, shiftedRight, unrelatedLeft, unrelatedRight;
    test::randomDotPair(kSize, kShiftPx, kSeed, shiftedLeft, shiftedRight);
    test::randomDotPair(kSize, kShiftPx, kSeed + 1, unrelatedLeft, unrelatedRight);
    unrelatedRight = shiftedRight.clone();  // independent of unrelatedLeft
    const std::pair<const cv::Mat*, const cv::Mat*> pairs[] = {{&shiftedLeft, &shiftedRight},
                                                               {&unrelatedLeft, &unrelatedRight}};
    int compared = 0;
    for (const int numDisparities : {64, 80}) {  // 80: the runtime-count kernel
        for (const bool leftBand : {true, false}) {
            for (const auto& [leftGray, rightGray] : pairs) {
                cv::Mat leftPre(kSize, CV_8UC1), rightPre(kSize, CV_8UC1);
                detail::prefilterXSobel(*leftGray, kCap, leftPre);
                detail::prefilterXSobel(*rightGray, kCap, rightPre);
                auto run = [&](detail::BmIsa isa) {
                    detail::BlockMatcher matcher;
                    EXPECT_TRUE(matcher.setIsa(isa));
                    matcher.allocate(kSize, numDisparities, kBlockPx, kCap);
                    cv::Mat disp16(kSize, CV_16SC1);
                    matcher.match(leftPre, rightPre, kUniquenessPct, kLrMaxDiffPx, leftBand,
                                  kInvalid, disp16);
                    return disp16;
                };
                const cv::Mat reference = run(detail::BmIsa::kBaseline);
                ASSERT_GT(cv::countNonZero(reference != kInvalid), 0);
                ASSERT_GT(cv::countNonZero(reference == kInvalid), 0);
                if (!detail::bmIsaSupported(detail::BmIsa::kAvx2)) continue;
                EXPECT_EQ(cv::norm(run(detail::BmIsa::kAvx2), reference, cv::NORM_INF), 0.0)
                    << numDisparities << " disparities, left band " << leftBand;
                ++compared;
            }
        }
    }
    if (compared == 0) GTEST_SKIP() << "only the baseline kernels are built or supported here";
}

// The semi-global matcher's kernels, the same way: baseline and AVX2 agree
// bit for bit on clean matches, ties, uniqueness rejections, the left band
// and the left-right check.
TEST(SgmMatcherKernels, EveryInstructionSetGivesTheSameDisparities) {
    constexpr int kUniquenessPct = 5;
    constexpr int kLrMaxDiffPx = 1;
    constexpr int16_t kInvalid = -16;
    cv::Mat shiftedLeft, shiftedRight, unrelatedLeft, unrelatedRight;
    test::randomDotPair(kSize, kShiftPx, kSeed, shiftedLeft, shiftedRight);
    test::randomDotPair(kSize, kShiftPx, kSeed + 1, unrelatedLeft, unrelatedRight);
    unrelatedRight = shiftedRight.clone();  // independent of unrelatedLeft
    const std::pair<const cv::Mat*, const cv::Mat*> pairs[] = {{&shiftedLeft, &shiftedRight},
                                                               {&unrelatedLeft, &unrelatedRight}};
    int compared = 0;
    for (const int numDisparities : {64, 80}) {  // 80: the runtime-count kernel
        for (const bool leftBand : {true, false}) {
            for (const auto& [leftGray, rightGray] : pairs) {
                auto run = [&](detail::BmIsa isa) {
                    detail::SgmMatcher sut;
                    EXPECT_TRUE(sut.setIsa(isa));
                    sut.allocate(kSize, numDisparities);
                    cv::Mat disp16(kSize, CV_16SC1);
                    sut.match(*leftGray, *rightGray, kUniquenessPct, kLrMaxDiffPx, leftBand,
                              kInvalid, disp16);
                    return disp16;
                };
                const cv::Mat reference = run(detail::BmIsa::kBaseline);
                ASSERT_GT(cv::countNonZero(reference != kInvalid), 0);
                ASSERT_GT(cv::countNonZero(reference == kInvalid), 0);
                if (!detail::bmIsaSupported(detail::BmIsa::kAvx2)) continue;
                EXPECT_EQ(cv::norm(run(detail::BmIsa::kAvx2), reference, cv::NORM_INF), 0.0)
                    << numDisparities << " disparities, left band " << leftBand;
                ++compared;
            }
        }
    }
    if (compared == 0) GTEST_SKIP() << "only the baseline kernels are built or supported here";
}

// Semi-global aggregation fills a textureless band between textured ones
// with the shift, where block matching has no evidence; the band is as wide
// as two block-matching windows, so no block reaches across it.
TEST(SgmMatcher, FillsATexturelessBandThatBlockMatchingLeaves) {
    constexpr int kBandRows = 24;
    cv::Mat left, right;
    test::randomDotPair(kSize, kShiftPx, kSeed, left, right);
    const cv::Rect band(0, kSize.height / 2 - kBandRows / 2, kSize.width, kBandRows);
    constexpr int kFlatGrey = 128;
    left(band).setTo(kFlatGrey);
    right(band).setTo(kFlatGrey);
    DisparityParams params;
    params.algorithm = DisparityAlgorithm::kSgm;
    params.textureThreshold = 0;
    auto sut = DisparityStage::create(params, kSize);
    ASSERT_TRUE(sut.ok()) << sut.error().message;
    cv::Mat disparity;

    sut->compute(left, right, disparity);

    const cv::Mat inner =
        disparity(cv::Rect(params.numDisparities, band.y + kBandRows / 4,
                           kSize.width - 2 * params.numDisparities, kBandRows / 2));
    const cv::Mat right1 = cv::abs(inner - kShiftPx) <= 1.0;
    EXPECT_GT(cv::countNonZero(right1), static_cast<int>(kMinAccurateFraction * inner.total()));
    DisparityParams bmParams = params;
    bmParams.algorithm = DisparityAlgorithm::kBlockMatching;
    auto bm = DisparityStage::create(bmParams, kSize);
    ASSERT_TRUE(bm.ok()) << bm.error().message;
    bm->compute(left, right, disparity);
    EXPECT_LT(cv::countNonZero(cv::abs(inner - kShiftPx) <= 1.0),
              static_cast<int>((1.0 - kMinAccurateFraction) * inner.total()));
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
