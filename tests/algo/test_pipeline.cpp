// Pipeline end to end on a rendered scene: config validation, bad input,
// accuracy, determinism, rectification, stall injection, stage names.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include <opencv2/imgproc.hpp>

#include "canopy/algo/pipeline.h"
#include "canopy/algo/rectifier.h"
#include "canopy/common/class_ids.h"
#include "synthetic_scene.h"

namespace canopy::algo {
namespace {

constexpr int kWidthPx = 320;
constexpr int kHeightPx = 240;
constexpr int kNumDisparities = 32;  // f*B = 30 px*m at this size: reaches 1 m
constexpr uint32_t kTextureSeed = 3;
constexpr double kTrueHeightM = 1.25;
constexpr double kTruePitchDeg = -14.0;
constexpr double kHeightToleranceM = 0.1;  // real matching at quarter resolution
constexpr double kPitchToleranceDeg = 1.0;

test::SceneSpec scene() {
    test::SceneSpec s;
    s.camera = test::scaledCamera(kWidthPx, kHeightPx);
    s.trueHeightM = kTrueHeightM;
    s.truePitchDeg = kTruePitchDeg;
    return s;
}

PipelineConfig config(DisparityAlgorithm algorithm = DisparityAlgorithm::kBlockMatching) {
    PipelineConfig c;
    c.camera = scene().camera;
    c.disparity.algorithm = algorithm;
    c.disparity.numDisparities = kNumDisparities;
    return c;
}

struct StereoPair {
    cv::Mat left, right;
};

const StereoPair& renderedPair() {
    static const StereoPair pair = [] {
        StereoPair p;
        test::renderStereoPair(scene(), kTextureSeed, p.left, p.right);
        return p;
    }();
    return pair;
}

std::unique_ptr<Pipeline> makePipeline(const PipelineConfig& c) {
    auto created = Pipeline::create(c);
    EXPECT_TRUE(created.ok()) << (created.ok() ? "" : created.error().message);
    return created.ok() ? std::move(created.value()) : nullptr;
}

bool sameBytes(const cv::Mat& a, const cv::Mat& b) {
    return a.size() == b.size() && a.type() == b.type() && a.isContinuous() && b.isContinuous() &&
           std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

TEST(Pipeline, CreateRejectsBadConfigNamingTheParam) {
    PipelineConfig badDisparity = config();
    badDisparity.disparity.numDisparities = 40;
    PipelineConfig badGround = config();
    badGround.ground.maxObstacleHeightM = badGround.ground.maxHeightAboveGroundM;
    PipelineConfig badGrid = config();
    badGrid.grid.cellM = 0.0;
    const std::pair<PipelineConfig, const char*> cases[] = {{badDisparity, "num_disparities"},
                                                            {badGround, "max_obstacle_height_m"},
                                                            {badGrid, "cell_m"}};
    for (const auto& [c, name] : cases) {
        auto sut = Pipeline::create(c);

        ASSERT_FALSE(sut.ok()) << name;
        EXPECT_NE(sut.error().message.find(name), std::string::npos) << sut.error().message;
    }
}

TEST(Pipeline, WrongInputSizeIsBadInput) {
    auto sut = makePipeline(config());
    ASSERT_TRUE(sut);
    FrameResult result;
    sut->prepareResult(result);
    const cv::Mat small(kHeightPx / 2, kWidthPx / 2, CV_8UC3, cv::Scalar::all(0));

    EXPECT_EQ(sut->process(small, small, result), FrameStatus::kBadInput);
}

TEST(Pipeline, ConfigReturnsTheConfig) {
    auto sut = makePipeline(config(DisparityAlgorithm::kSgbm));
    ASSERT_TRUE(sut);

    EXPECT_EQ(sut->config().disparity.algorithm, DisparityAlgorithm::kSgbm);
    EXPECT_EQ(sut->config().disparity.numDisparities, kNumDisparities);
}

class PipelineOnScene : public ::testing::TestWithParam<DisparityAlgorithm> {};

TEST_P(PipelineOnScene, RecoversGroundAndMapsTheBox) {
    auto sut = makePipeline(config(GetParam()));
    ASSERT_TRUE(sut);
    FrameResult result;
    sut->prepareResult(result);

    ASSERT_EQ(sut->process(renderedPair().left, renderedPair().right, result), FrameStatus::kOk);

    ASSERT_TRUE(result.ground.valid);
    EXPECT_NEAR(result.ground.cameraHeightM, kTrueHeightM, kHeightToleranceM);
    EXPECT_NEAR(result.ground.cameraPitchDeg, kTruePitchDeg, kPitchToleranceDeg);
    // Metrics in the log, so that a change in accuracy shows in review.
    std::printf(
        "[ metric ] matcher %d: height %.3f m (truth %.3f), pitch %.2f deg (truth %.2f), valid px "
        "%.1f %%\n",
        static_cast<int>(GetParam()), result.ground.cameraHeightM, kTrueHeightM,
        result.ground.cameraPitchDeg, kTruePitchDeg,
        100.0 * cv::countNonZero(result.disparityPx > 0.0) / result.disparityPx.total());
    const test::BoxObstacle box = scene().box;
    const GridParams& grid = sut->config().grid;
    int boxObstacleCells = 0;
    for (double xM = box.xNearM - 0.2; xM <= box.xNearM + box.depthM; xM += grid.cellM)
        for (double yM = box.yMinM; yM <= box.yMaxM; yM += grid.cellM) {
            const auto cell = static_cast<size_t>(result.grid.cellAt(xM, yM).value());
            boxObstacleCells += result.grid.cost[cell] == 100;
        }
    EXPECT_GE(boxObstacleCells, 3);
    const auto groundCell = static_cast<size_t>(result.grid.cellAt(3.05, 1.55).value());
    EXPECT_EQ(result.grid.cost[groundCell], 0);
    for (const Stage s : kPipelineStages) EXPECT_GE(result.stageNs[stageIndex(s)], 0);
}

INSTANTIATE_TEST_SUITE_P(Matchers, PipelineOnScene,
                         ::testing::Values(DisparityAlgorithm::kBlockMatching,
                                           DisparityAlgorithm::kSgbm,
                                           DisparityAlgorithm::kSgbm3Way));

// The 90 deg polarizer side is darker (strongly on water): matching on
// clipped x-gradients (no absolute brightness) keeps working.
TEST_P(PipelineOnScene, DarkerRightImageStillMatches) {
    constexpr double kRightGain = 0.6;
    cv::Mat left, right;
    test::renderStereoPair(scene(), kTextureSeed, left, right, kRightGain);
    auto reference = makePipeline(config(GetParam()));
    auto sut = makePipeline(config(GetParam()));
    ASSERT_TRUE(reference && sut);
    FrameResult expected, actual;
    reference->prepareResult(expected);
    sut->prepareResult(actual);
    ASSERT_EQ(reference->process(renderedPair().left, renderedPair().right, expected),
              FrameStatus::kOk);

    ASSERT_EQ(sut->process(left, right, actual), FrameStatus::kOk);

    const int validEqualGain = cv::countNonZero(expected.disparityPx > 0.0);
    const int validDarker = cv::countNonZero(actual.disparityPx > 0.0);
    EXPECT_GT(validDarker, 0.9 * validEqualGain);
    ASSERT_TRUE(actual.ground.valid);
    EXPECT_NEAR(actual.ground.cameraHeightM, kTrueHeightM, kHeightToleranceM);
    EXPECT_NEAR(actual.ground.cameraPitchDeg, kTruePitchDeg, kPitchToleranceDeg);
}

TEST(Pipeline, TwoRunsGiveIdenticalBytes) {
    auto first = makePipeline(config());
    auto second = makePipeline(config());
    ASSERT_TRUE(first && second);
    FrameResult a, b;
    first->prepareResult(a);
    second->prepareResult(b);

    ASSERT_EQ(first->process(renderedPair().left, renderedPair().right, a), FrameStatus::kOk);
    ASSERT_EQ(second->process(renderedPair().left, renderedPair().right, b), FrameStatus::kOk);
    ASSERT_EQ(second->process(renderedPair().left, renderedPair().right, b), FrameStatus::kOk);

    EXPECT_TRUE(sameBytes(a.labels, b.labels));
    EXPECT_TRUE(sameBytes(a.confidence, b.confidence));
    EXPECT_TRUE(sameBytes(a.disparityPx, b.disparityPx));
    EXPECT_EQ(a.grid.classId, b.grid.classId);
    EXPECT_EQ(a.grid.cost, b.grid.cost);
    EXPECT_EQ(a.grid.heightM, b.grid.heightM);
    EXPECT_EQ(a.ground.vdispSlope, b.ground.vdispSlope);
}

TEST(Pipeline, IdentityCalibrationMatchesPassthrough) {
    PipelineConfig rectified = config();
    const CameraModel& cam = rectified.camera;
    const cv::Mat k =
        (cv::Mat_<double>(3, 3) << cam.focalPx, 0, cam.cxPx, 0, cam.focalPx, cam.cyPx, 0, 0, 1);
    rectified.calibration = {k,
                             cv::Mat::zeros(1, 5, CV_64F),
                             k.clone(),
                             cv::Mat::zeros(1, 5, CV_64F),
                             cv::Mat::eye(3, 3, CV_64F),
                             (cv::Mat_<double>(3, 1) << -cam.baselineM, 0, 0)};
    auto passthrough = makePipeline(config());
    auto sut = makePipeline(rectified);
    ASSERT_TRUE(passthrough && sut);
    FrameResult expected, actual;
    passthrough->prepareResult(expected);
    sut->prepareResult(actual);

    ASSERT_EQ(passthrough->process(renderedPair().left, renderedPair().right, expected),
              FrameStatus::kOk);
    ASSERT_EQ(sut->process(renderedPair().left, renderedPair().right, actual), FrameStatus::kOk);

    const cv::Mat bothValid = (expected.disparityPx > 0.0) & (actual.disparityPx > 0.0);
    cv::Mat diff;
    cv::absdiff(expected.disparityPx, actual.disparityPx, diff);
    const int agreeing = cv::countNonZero((diff <= 0.25) & bothValid);
    EXPECT_GT(agreeing, 0.95 * cv::countNonZero(bothValid));
    EXPECT_GT(cv::countNonZero(bothValid), 0.95 * cv::countNonZero(expected.disparityPx > 0.0));
}

// With a calibration the water stage and the ground fill get the rectified
// colour image: the identity calibration must give the input colours back.
TEST(Pipeline, RectifierProducesRectifiedColour) {
    const CameraModel cam = config().camera;
    const cv::Mat k =
        (cv::Mat_<double>(3, 3) << cam.focalPx, 0, cam.cxPx, 0, cam.focalPx, cam.cyPx, 0, 0, 1);
    const StereoCalibration identity{k,
                                     cv::Mat::zeros(1, 5, CV_64F),
                                     k.clone(),
                                     cv::Mat::zeros(1, 5, CV_64F),
                                     cv::Mat::eye(3, 3, CV_64F),
                                     (cv::Mat_<double>(3, 1) << -cam.baselineM, 0, 0)};
    const cv::Size size(kWidthPx, kHeightPx);
    auto sut = Rectifier::create(identity, size);
    ASSERT_TRUE(sut.ok());
    cv::Mat leftGray(size, CV_8UC1), rightGray(size, CV_8UC1), colour(size, CV_8UC3);
    const cv::Mat& left = renderedPair().left;

    sut->rectify(left, renderedPair().right, leftGray, rightGray, colour);

    const cv::Rect inner(2, 2, kWidthPx - 4, kHeightPx - 4);
    cv::Mat diff;
    cv::absdiff(colour(inner), left(inner), diff);
    constexpr int kMaxLevels = 2;  // fixed-point bilinear weights
    EXPECT_LE(cv::norm(diff, cv::NORM_INF), kMaxLevels);
    cv::Mat grayOfColour;
    cv::cvtColor(colour, grayOfColour, cv::COLOR_BGR2GRAY);
    cv::absdiff(grayOfColour(inner), leftGray(inner), diff);
    EXPECT_LE(cv::norm(diff, cv::NORM_INF), kMaxLevels);
}

// The thesis method end to end: valid ground close to the scene's pose.
TEST(Pipeline, KmeansGroundMethodRecoversGround) {
    PipelineConfig c = config();
    c.ground.method = GroundMethod::kKmeans;
    auto sut = makePipeline(c);
    ASSERT_TRUE(sut);
    FrameResult result;
    sut->prepareResult(result);

    ASSERT_EQ(sut->process(renderedPair().left, renderedPair().right, result), FrameStatus::kOk);

    ASSERT_TRUE(result.ground.valid);
    EXPECT_NEAR(result.ground.cameraHeightM, kTrueHeightM, kHeightToleranceM);
    EXPECT_NEAR(result.ground.cameraPitchDeg, kTruePitchDeg, kPitchToleranceDeg);
}

TEST(Pipeline, GroundSmoothingBlendsWithThePreviousFrame) {
    constexpr double kAlpha = 0.5;
    test::SceneSpec steeper = scene();
    steeper.truePitchDeg = kTruePitchDeg - 2.0;
    cv::Mat steeperLeft, steeperRight;
    test::renderStereoPair(steeper, kTextureSeed, steeperLeft, steeperRight);
    PipelineConfig untracked = config();
    untracked.ground.slopeTrackingAlpha = 0.0;  // the smoothing alone
    auto perFrame = makePipeline(untracked);
    PipelineConfig smoothed = untracked;
    smoothed.ground.smoothingAlpha = kAlpha;
    auto sut = makePipeline(smoothed);
    ASSERT_TRUE(perFrame && sut);
    FrameResult first, second, result;
    perFrame->prepareResult(first);
    perFrame->prepareResult(second);
    sut->prepareResult(result);
    ASSERT_EQ(perFrame->process(renderedPair().left, renderedPair().right, first),
              FrameStatus::kOk);
    ASSERT_EQ(perFrame->process(steeperLeft, steeperRight, second), FrameStatus::kOk);
    ASSERT_TRUE(first.ground.valid && second.ground.valid);
    ASSERT_EQ(sut->process(renderedPair().left, renderedPair().right, result), FrameStatus::kOk);

    ASSERT_EQ(sut->process(steeperLeft, steeperRight, result), FrameStatus::kOk);

    constexpr double kExact = 1e-9;
    EXPECT_NEAR(result.ground.vdispIntercept,
                kAlpha * first.ground.vdispIntercept + (1 - kAlpha) * second.ground.vdispIntercept,
                kExact);
    EXPECT_NEAR(result.ground.vdispSlope,
                kAlpha * first.ground.vdispSlope + (1 - kAlpha) * second.ground.vdispSlope, kExact);
    EXPECT_LT(second.ground.cameraPitchDeg, result.ground.cameraPitchDeg);
}

TEST(Pipeline, ItsStagesAreTheAlgoRowsOfTheStageTable) {
    const std::array<Stage, 10> expected = {
        Stage::kRectify, Stage::kDisparity, Stage::kVDisparity, Stage::kGround, Stage::kLabels,
        Stage::kTrunks,  Stage::kWater,     Stage::kFill,       Stage::kMap,    Stage::kObstacles};
    EXPECT_EQ(kPipelineStages, expected);
    EXPECT_STREQ(stageName(Stage::kRectify), "rectify");
    EXPECT_STREQ(stageName(Stage::kDisparity), "disparity");
    EXPECT_STREQ(stageName(Stage::kVDisparity), "vdisparity");
    EXPECT_STREQ(stageName(Stage::kGround), "ground");
    EXPECT_STREQ(stageName(Stage::kLabels), "labels");
    EXPECT_STREQ(stageName(Stage::kTrunks), "trunks");
    EXPECT_STREQ(stageName(Stage::kWater), "water");
    EXPECT_STREQ(stageName(Stage::kFill), "fill");
    EXPECT_STREQ(stageName(Stage::kMap), "map");
    EXPECT_STREQ(stageName(Stage::kObstacles), "obstacles");
}

TEST(Pipeline, TimesOnlyItsOwnStages) {
    constexpr int64_t kUntouched = -1;
    auto sut = makePipeline(config());
    ASSERT_TRUE(sut);
    FrameResult result;
    sut->prepareResult(result);
    result.stageNs.fill(kUntouched);

    ASSERT_EQ(sut->process(renderedPair().left, renderedPair().right, result), FrameStatus::kOk);

    for (const StageInfo& stage : kStages) {
        const int64_t ns = result.stageNs[stageIndex(stage.stage)];
        if (stage.kind == StageKind::kAlgo) {
            EXPECT_GE(ns, 0) << stage.name;
        } else {
            EXPECT_EQ(ns, kUntouched) << stage.name << " is the daemon's to measure";
        }
    }
}

}  // namespace
}  // namespace canopy::algo
