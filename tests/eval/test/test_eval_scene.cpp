// Unit tests of the scene.json / poses.txt readers and of the object scoring
// that uses them, on a tiny synthetic camera looking along world +x.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "canopy/eval/scene.h"
#include "canopy/eval/scene_objects.h"
#include "canopy/eval/trunk_objects.h"

namespace canopy::eval {
namespace {

namespace fs = std::filesystem;

constexpr double kTol = 1e-9;
constexpr uint8_t kT = toByte(ClassId::kTrunk);
constexpr uint8_t kO = toByte(ClassId::kObstacle);
constexpr uint8_t kG = toByte(ClassId::kGround);

// 64x48, f = 50 px, principal point at the centre, baseline 0.1 m.
const PinholeCamera kCamera{50.0, 32.0, 24.0, 64, 48, 0.1};
constexpr double kCameraHeightM = 1.0;

// Camera 1 m above the world origin looking along +x: optical x = world -y,
// optical y = world -z, optical z = world x (the rotation's columns).
CameraPose forwardPose() {
    CameraPose pose;
    pose.rotation = cv::Matx33d(0, 0, 1, -1, 0, 0, 0, -1, 0);
    pose.centreM = {0.0, 0.0, kCameraHeightM};
    return pose;
}

float disparityAt(double depthM) {
    return static_cast<float>(kCamera.focalPx * kCamera.baselineM / depthM);
}

class SceneFiles : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() /
               ("canopy_eval_scene_" +
                std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path write(const std::string& name, const std::string& text) {
        std::ofstream(dir_ / name) << text;
        return dir_ / name;
    }
    fs::path dir_;
};

constexpr const char* kGoodScene = R"({"format": "terrain-scene/1", "generator": "test",
  "trunks": [{"x": 4, "y": 0.5, "diameter_m": 0.4, "height_m": 12, "tilt_deg": 10, "tilt_dir_deg": 90}],
  "obstacles": [{"kind": "ditch", "x": 3, "y": 0, "z": -0.5, "size_x_m": 0.8, "size_y_m": 4,
                 "size_z_m": 0.5, "yaw_deg": 0},
                {"kind": "rock", "x": 2, "y": 1, "z": 0, "size_x_m": 0.5, "size_y_m": 0.4,
                 "size_z_m": 0.3, "yaw_deg": 30}]})";

TEST_F(SceneFiles, readsTrunksAndObstacles) {
    auto sut = readScene(write("scene.json", kGoodScene));

    ASSERT_TRUE(sut.ok()) << sut.error().message;
    ASSERT_EQ(sut->trunks.size(), 1U);
    EXPECT_NEAR(sut->trunks[0].yM, 0.5, kTol);
    EXPECT_NEAR(sut->trunks[0].diameterM, 0.4, kTol);
    EXPECT_NEAR(sut->trunks[0].tiltDirDeg, 90.0, kTol);
    EXPECT_NEAR(sut->trunks[0].baseZM, 0.0, kTol);  // "z" absent
    ASSERT_EQ(sut->obstacles.size(), 2U);
    EXPECT_TRUE(sut->obstacles[0].isNegative());
    EXPECT_NEAR(sut->obstacles[0].zM, -0.5, kTol);
    EXPECT_FALSE(sut->obstacles[1].isNegative());
    EXPECT_NEAR(sut->obstacles[1].yawDeg, 30.0, kTol);
}

TEST_F(SceneFiles, missingFieldIsNamed) {
    std::string text = kGoodScene;
    text.replace(text.find("\"size_y_m\": 0.4,"), std::string("\"size_y_m\": 0.4,").size(), "");

    auto sut = readScene(write("scene.json", text));

    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find("scene.json: obstacles[1].size_y_m: missing"),
              std::string::npos)
        << sut.error().message;
}

TEST_F(SceneFiles, wrongTypeAndBadValueAreNamed) {
    std::string text = kGoodScene;
    text.replace(text.find("\"diameter_m\": 0.4"), std::string("\"diameter_m\": 0.4").size(),
                 "\"diameter_m\": \"wide\"");
    auto wrongType = readScene(write("scene.json", text));
    std::string negative = kGoodScene;
    negative.replace(negative.find("\"height_m\": 12"), std::string("\"height_m\": 12").size(),
                     "\"height_m\": -1");
    auto badValue = readScene(write("scene2.json", negative));

    ASSERT_FALSE(wrongType.ok());
    EXPECT_NE(wrongType.error().message.find("trunks[0].diameter_m: not a number"),
              std::string::npos);
    ASSERT_FALSE(badValue.ok());
    EXPECT_NE(badValue.error().message.find("trunks[0].height_m: must be > 0"), std::string::npos);
}

TEST_F(SceneFiles, notJsonOrWrongFormatIsAnError) {
    auto broken = readScene(write("scene.json", "{\"format\": "));
    auto wrongFormat = readScene(
        write("other.json", R"({"format": "terrain-scene/2", "trunks": [], "obstacles": []})"));
    auto missing = readScene(dir_ / "absent.json");

    ASSERT_FALSE(broken.ok());
    EXPECT_NE(broken.error().message.find("scene.json: not valid JSON"), std::string::npos);
    ASSERT_FALSE(wrongFormat.ok());
    EXPECT_NE(wrongFormat.error().message.find("other.json: format"), std::string::npos);
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.error().message.find("absent.json: cannot open"), std::string::npos);
}

TEST_F(SceneFiles, readsPosesInFrameOrder) {
    const double halfSqrt2 = std::sqrt(0.5);
    auto sut =
        readPoses(write("poses.txt", "0 0 0 1 0 0 0 1\n\n1 2 0 1 0 0 " + std::to_string(halfSqrt2) +
                                         " " + std::to_string(halfSqrt2) + "\n"),
                  2);

    ASSERT_TRUE(sut.ok()) << sut.error().message;
    ASSERT_EQ(sut->size(), 2U);
    EXPECT_NEAR((*sut)[1].centreM[0], 2.0, kTol);
    // 90 deg about z: camera x maps to world y.
    const cv::Vec3d world = (*sut)[1].rotation * cv::Vec3d(1, 0, 0);
    EXPECT_NEAR(world[0], 0.0, 1e-6);
    EXPECT_NEAR(world[1], 1.0, 1e-6);
    const cv::Vec3d back = (*sut)[1].toCamera((*sut)[1].toWorld({1.0, 2.0, 3.0}));
    EXPECT_NEAR(back[2], 3.0, 1e-9);
}

TEST_F(SceneFiles, badPoseLinesNameFileAndLine) {
    auto shortLine = readPoses(write("a.txt", "0 0 0 1 0 0 0 1\n1 0 0 1 0 0\n"), 2);
    auto outOfOrder = readPoses(write("b.txt", "0 0 0 1 0 0 0 1\n2 0 0 1 0 0 0 1\n"), 2);
    auto notUnit = readPoses(write("c.txt", "0 0 0 1 0 0 0 2\n"), 1);
    auto tooFew = readPoses(write("d.txt", "0 0 0 1 0 0 0 1\n"), 3);

    ASSERT_FALSE(shortLine.ok());
    EXPECT_NE(shortLine.error().message.find("a.txt:2: expected"), std::string::npos);
    ASSERT_FALSE(outOfOrder.ok());
    EXPECT_NE(outOfOrder.error().message.find("b.txt:2: frame 2, expected 1"), std::string::npos);
    ASSERT_FALSE(notUnit.ok());
    EXPECT_NE(notUnit.error().message.find("c.txt:1: quaternion norm"), std::string::npos);
    ASSERT_FALSE(tooFew.ok());
    EXPECT_NE(tooFew.error().message.find("holds 1 poses"), std::string::npos);
}

// A vertical 0.4 m trunk 4 m ahead: axis at column 32, +-2.5 px, rows 0..36;
// its visible surface at 3.8 m is painted in the truth.
constexpr double kTrunkXM = 4.0;
constexpr double kTrunkDiameterM = 0.4;
constexpr double kSurfaceDepthM = kTrunkXM - kTrunkDiameterM / 2.0;
const cv::Rect kTrunkPixels(30, 0, 5, 37);

struct TruthImages {
    cv::Mat labels = cv::Mat(kCamera.heightPx, kCamera.widthPx, CV_8UC1, cv::Scalar(kG));
    cv::Mat disparity = cv::Mat(kCamera.heightPx, kCamera.widthPx, CV_32FC1, cv::Scalar(20.0F));
};

TruthImages trunkTruth() {
    TruthImages truth;
    truth.labels(kTrunkPixels).setTo(kT);
    truth.disparity(kTrunkPixels).setTo(disparityAt(kSurfaceDepthM));
    return truth;
}

SceneTrunk trunkAt(double xM) {
    SceneTrunk trunk;
    trunk.xM = xM;
    trunk.diameterM = kTrunkDiameterM;
    trunk.heightM = 3.0;
    return trunk;
}

TEST(SceneTrunks, projectsTheAxisAndMeasuresTheVisibleSurface) {
    const TruthImages truth = trunkTruth();
    constexpr int kMinPixels = 30;

    const auto sut = truthTrunksInFrame({trunkAt(kTrunkXM)}, forwardPose(), kCamera, truth.labels,
                                        truth.disparity, kMinPixels);

    ASSERT_EQ(sut.size(), 1U);
    EXPECT_TRUE(sut[0].scored);
    EXPECT_EQ(sut[0].uMinPx, 29);  // floor(32 - 2.5)
    EXPECT_EQ(sut[0].uMaxPx, 35);  // ceil(32 + 2.5)
    EXPECT_NEAR(sut[0].depthM, kSurfaceDepthM, 1e-4);
    EXPECT_NEAR(sut[0].diameterM, kTrunkDiameterM, kTol);  // exact, from scene.json
    EXPECT_EQ(sut[0].pixelCount, kTrunkPixels.area());
    // 5 px a row at 3.8 m, f = 50 px: the width seen, for the narrow split.
    EXPECT_NEAR(sut[0].seenWidthM, kTrunkPixels.width * kSurfaceDepthM / kCamera.focalPx, 1e-4);
}

TEST(SceneTrunks, trunkHiddenBehindAnotherIsKeptButNotScored) {
    const TruthImages truth = trunkTruth();
    constexpr int kMinPixels = 30;
    const SceneTrunk behindTheImage = [] {
        SceneTrunk t = trunkAt(kTrunkXM);
        t.yM = 50.0;  // far to the left, outside the view
        return t;
    }();

    const auto sut = truthTrunksInFrame({trunkAt(2.0 * kTrunkXM), behindTheImage}, forwardPose(),
                                        kCamera, truth.labels, truth.disparity, kMinPixels);

    ASSERT_EQ(sut.size(), 1U);  // the one outside the view is not there at all
    EXPECT_FALSE(sut[0].scored);
    EXPECT_EQ(sut[0].pixelCount, 0);  // the pixels in its columns are nearer: not its surface
}

TEST(SceneTrunks, matcherCountsHiddenTrunkNeitherMissedNorFalse) {
    const TruthImages truth = trunkTruth();
    constexpr int kMinPixels = 30;
    const auto truthTrunks =
        truthTrunksInFrame({trunkAt(kTrunkXM), trunkAt(2.0 * kTrunkXM)}, forwardPose(), kCamera,
                           truth.labels, truth.disparity, kMinPixels);
    ASSERT_EQ(truthTrunks.size(), 2U);
    TrunkObject nearDetection;  // 10 % wider than the truth, 0.1 m deeper
    nearDetection.uMinPx = 29;
    nearDetection.uMaxPx = 35;
    nearDetection.depthM = kSurfaceDepthM + 0.1;
    nearDetection.diameterM = 1.1 * kTrunkDiameterM;
    TrunkObject hiddenDetection = truthTrunks[1];  // a detection of the hidden one
    TrunkMatchConfig config;
    config.maxRangeM = 10.0;
    TrunkScorer sut(config);

    sut.addFrame(truthTrunks, {nearDetection, hiddenDetection});

    EXPECT_EQ(sut.counts().truthObjects, 1);
    EXPECT_EQ(sut.counts().matchedTruth, 1);
    EXPECT_EQ(sut.counts().detections, 2);
    EXPECT_EQ(sut.counts().falseTrunks(), 0);
    ASSERT_EQ(sut.counts().diameterRelErrors.size(), 1U);
    EXPECT_NEAR(sut.counts().diameterRelErrors[0], 0.1, 1e-9);
}

// A 0.6 x 0.6 x 0.4 m rock centred 3 m ahead: its front face at 2.7 m covers
// rows 36..42, columns 27..37 (77 px).
constexpr double kRockFaceM = 2.7;
const cv::Rect kRockPixels(27, 36, 11, 7);

SceneObstacle rock() {
    SceneObstacle o;
    o.kind = "rock";
    o.xM = kRockFaceM + 0.3;
    o.sizeXM = 0.6;
    o.sizeYM = 0.6;
    o.sizeZM = 0.4;
    return o;
}

TruthImages rockTruth() {
    TruthImages truth;
    truth.labels(kRockPixels).setTo(kO);
    truth.disparity(kRockPixels).setTo(disparityAt(kRockFaceM));
    // An obstacle pixel outside every box (near, low): counted for no one.
    truth.labels.at<uint8_t>(47, 0) = kO;
    return truth;
}

TEST(SceneObstacles, visiblePixelsAreThoseInsideTheBox) {
    const TruthImages truth = rockTruth();
    cv::Mat result(truth.labels.size(), CV_8UC1, cv::Scalar(kG));
    result(cv::Rect(27, 36, 11, 4)).setTo(kT);  // 44 of 77 labelled trunk: still a hazard

    const auto sut = sightObstacles({rock()}, forwardPose(), kCamera, truth.labels, truth.disparity,
                                    result, ObstacleRule{}.boxMarginM);

    ASSERT_EQ(sut.size(), 1U);
    EXPECT_EQ(sut[0].visiblePixels, kRockPixels.area());
    EXPECT_EQ(sut[0].hazardPixels, 44);
    EXPECT_NEAR(sut[0].rangeM, kRockFaceM, 1e-4);
}

TEST(SceneObstacles, foundWithHalfItsPixelsAsHazardElseListedAsMiss) {
    const std::vector<SceneObstacle> obstacles = {rock()};
    constexpr int kVisible = 80;
    ObstacleScorer sut;

    sut.addFrame("seq", 0, obstacles, {{0, kVisible, kVisible / 2, kRockFaceM}});
    sut.addFrame("seq", 1, obstacles, {{0, kVisible, kVisible / 2 - 1, kRockFaceM}});
    sut.addFrame("seq", 2, obstacles, {{0, kVisible, 0, 6.0}});   // only within 7 m
    sut.addFrame("seq", 3, obstacles, {{0, 10, 0, kRockFaceM}});  // too few pixels: not in view

    ASSERT_EQ(sut.positive().size(), 2U);
    EXPECT_EQ(sut.positive()[0].instances, 2);  // within 5 m
    EXPECT_EQ(sut.positive()[0].found, 1);
    EXPECT_EQ(sut.positive()[1].instances, 3);  // within 7 m
    EXPECT_EQ(sut.positive()[1].found, 1);
    ASSERT_EQ(sut.misses().size(), 2U);
    EXPECT_EQ(sut.misses()[0].frame, 1);
    EXPECT_EQ(sut.misses()[0].obstacle.kind, "rock");
    EXPECT_NEAR(sut.misses()[1].rangeM, 6.0, kTol);
    EXPECT_EQ(sut.negative()[0].instances, 0);
}

TEST(SceneObstacles, smallOnesAreNotScoredAndDitchesGoToTheNegativeGroup) {
    SceneObstacle pebble = rock();
    pebble.sizeZM = 0.2;
    SceneObstacle ditch = rock();
    ditch.kind = "ditch";
    ditch.zM = -0.5;
    ditch.sizeZM = 0.5;
    SceneObstacle narrowDitch = ditch;
    narrowDitch.sizeXM = 0.3;
    const std::vector<SceneObstacle> obstacles = {pebble, ditch, narrowDitch};
    constexpr int kVisible = 50;
    ObstacleScorer sut;

    sut.addFrame("seq", 0, obstacles,
                 {{0, kVisible, 0, 2.0}, {1, kVisible, kVisible, 2.0}, {2, kVisible, 0, 2.0}});

    EXPECT_EQ(sut.positive()[0].instances, 0);
    ASSERT_EQ(sut.negative().size(), 1U);
    EXPECT_EQ(sut.negative()[0].instances, 1);
    EXPECT_EQ(sut.negative()[0].found, 1);
    EXPECT_TRUE(sut.misses().empty());
}

}  // namespace
}  // namespace canopy::eval
