// canopy-eval end to end: tiny ground-truth sequences and result folders
// written here, the real binary run on them, its exit code, messages, JSON
// and plots checked.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "canopy/common/class_ids.h"
#include "canopy/drivers/sequence.h"
#include "canopy/eval/plots.h"

namespace canopy::eval {
namespace {

namespace fs = std::filesystem;
using drivers::SequenceStream;

constexpr const char* kBinary = CANOPY_EVAL_BIN;
constexpr int kWidthPx = 32;
constexpr int kHeightPx = 24;
constexpr int kFrames = 2;
constexpr double kFocalPx = 100.0;
constexpr double kBaselineM = 0.1;
// Layout: rows 0-1 ignore, ground from row 12 down, a trunk in columns 20-23, rows 2-21.
const cv::Rect kIgnoreBand(0, 0, kWidthPx, 2);
const cv::Rect kGroundBand(0, 12, kWidthPx, kHeightPx - 12);
const cv::Rect kTrunkBox(20, 2, 4, 20);
constexpr float kGroundDisparityPx = 20.0F;  // 0.5 m
constexpr float kTrunkDisparityPx = 5.0F;    // 2 m
constexpr float kOtherDisparityPx = 2.0F;    // 5 m
// The result misses the ground in the bottom row (below the trunk).
const int kMissedGroundPerFrame = kWidthPx;
const int kGroundPerFrame = kGroundBand.area() - (kTrunkBox & kGroundBand).area();
constexpr int kExitOk = 0;
constexpr int kExitDataError = 1;
constexpr int kExitUsage = 2;

cv::Mat truthLabels() {
    cv::Mat labels(kHeightPx, kWidthPx, CV_8UC1, cv::Scalar(toByte(ClassId::kUnknown)));
    labels(kGroundBand).setTo(toByte(ClassId::kGround));
    labels(kTrunkBox).setTo(toByte(ClassId::kTrunk));
    labels(kIgnoreBand).setTo(toByte(ClassId::kIgnore));
    return labels;
}

cv::Mat truthDisparityPng() {
    cv::Mat disparity(kHeightPx, kWidthPx, CV_32FC1, cv::Scalar(kOtherDisparityPx));
    disparity(kGroundBand).setTo(kGroundDisparityPx);
    disparity(kTrunkBox).setTo(kTrunkDisparityPx);
    cv::Mat encoded;
    drivers::encodeDisparityPng(disparity, encoded);
    return encoded;
}

cv::Mat resultLabels() {
    cv::Mat labels = truthLabels();
    labels(kIgnoreBand).setTo(toByte(ClassId::kUnknown));
    labels.row(kHeightPx - 1).setTo(toByte(ClassId::kUnknown));
    labels(kTrunkBox).setTo(toByte(ClassId::kTrunk));
    return labels;
}

// Reads the number after the keys found in order (a light JSON walk). A
// "key" holding ':' is matched as raw text (e.g. a key with its value).
double numberAfter(const std::string& json, const std::vector<std::string>& keys) {
    size_t at = 0;
    for (const auto& key : keys) {
        const std::string needle = key.find(':') == std::string::npos ? "\"" + key + "\"" : key;
        at = json.find(needle, at);
        if (at == std::string::npos) return -1.0;
        at += needle.size();
    }
    const size_t colon = json.find(':', at);
    return std::strtod(json.c_str() + colon + 1, nullptr);
}

std::string slurp(const fs::path& path) {
    std::ifstream file(path);
    std::stringstream text;
    text << file.rdbuf();
    return text.str();
}

class EvalCli : public ::testing::Test {
  protected:
    fs::path root_;
    fs::path truth_;
    fs::path result_;

    void SetUp() override {
        root_ = fs::path(::testing::TempDir()) /
                ("canopy_eval_cli_" +
                 std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
        fs::remove_all(root_);
        truth_ = root_ / "truth";
        result_ = root_ / "result";
        writeTruth(truth_);
        writeResult(result_);
    }
    void TearDown() override { fs::remove_all(root_); }

    static void writeTruth(const fs::path& dir) {
        drivers::SequenceInfo info;
        info.imageWidthPx = kWidthPx;
        info.imageHeightPx = kHeightPx;
        info.fps = 15.0;
        info.focalPx = kFocalPx;
        info.cxPx = kWidthPx / 2.0;
        info.cyPx = kHeightPx / 2.0;
        info.baselineM = kBaselineM;
        info.frameCount = kFrames;
        ASSERT_TRUE(drivers::writeSequenceInfo(dir, info).ok());
        for (int i = 0; i < kFrames; ++i) {
            ASSERT_TRUE(cv::imwrite(drivers::framePath(dir, SequenceStream::kLabels, i).string(),
                                    truthLabels()));
            ASSERT_TRUE(cv::imwrite(drivers::framePath(dir, SequenceStream::kDisparity, i).string(),
                                    truthDisparityPng()));
        }
    }

    static void writeResult(const fs::path& dir) {
        fs::create_directories(dir / "labels");
        fs::create_directories(dir / "disparity");
        for (int i = 0; i < kFrames; ++i) {
            ASSERT_TRUE(cv::imwrite(drivers::framePath(dir, SequenceStream::kLabels, i).string(),
                                    resultLabels()));
            ASSERT_TRUE(cv::imwrite(drivers::framePath(dir, SequenceStream::kDisparity, i).string(),
                                    truthDisparityPng()));
        }
    }

    // Runs canopy-eval with `args`; returns the exit code, fills stdout/stderr text.
    int run(const std::string& args) {
        const fs::path out = root_ / "stdout.txt";
        const fs::path err = root_ / "stderr.txt";
        const std::string command =
            std::string(kBinary) + " " + args + " >" + out.string() + " 2>" + err.string();
        const int status = std::system(command.c_str());
        stdout_ = slurp(out);
        stderr_ = slurp(err);
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }

    std::string stdout_;
    std::string stderr_;
};

TEST_F(EvalCli, scoresSequenceAndWritesJsonAndPlots) {
    const fs::path json = root_ / "eval.json";
    const fs::path plots = root_ / "plots";

    const int sut = run("--truth " + truth_.string() + " --result " + result_.string() +
                        " --json " + json.string() + " --plots " + plots.string());

    ASSERT_EQ(sut, kExitOk) << stderr_;
    EXPECT_NE(stdout_.find("Summary within 7.0 m"), std::string::npos);
    EXPECT_NE(stdout_.find("Trunk objects"), std::string::npos);
    const std::string text = slurp(json);
    EXPECT_DOUBLE_EQ(numberAfter(text, {"classes", "ground", "overall", "tp"}),
                     kFrames * (kGroundPerFrame - kMissedGroundPerFrame));
    EXPECT_DOUBLE_EQ(numberAfter(text, {"classes", "ground", "overall", "fn"}),
                     kFrames * kMissedGroundPerFrame);
    EXPECT_DOUBLE_EQ(numberAfter(text, {"ignored_pixels"}), kFrames * kIgnoreBand.area());
    EXPECT_DOUBLE_EQ(numberAfter(text, {"trunks", "truth_objects"}), kFrames);
    EXPECT_DOUBLE_EQ(numberAfter(text, {"trunks", "recall"}), 1.0);
    EXPECT_DOUBLE_EQ(numberAfter(text, {"disparity", "all", "density"}), 1.0);
    EXPECT_FALSE(cv::imread((plots / kErrorPlotName).string()).empty());
    EXPECT_FALSE(cv::imread((plots / kPerformancePlotName).string()).empty());
}

TEST_F(EvalCli, aggregatesPairsAndUsesTrunksCsv) {
    const fs::path json = root_ / "eval.json";
    // Frame 1 adds a false trunk at columns 2-5.
    std::ofstream(result_ / "trunks.csv")
        << "frame,u_min,u_max,depth_m,range_m,bearing_deg,diameter_m,confidence\n"
           "0,20,23,2.0,2.05,0,0.08,1\n1,20,23,2.0,2.05,0,0.08,1\n1,2,5,3.0,3.05,0,0.1,1\n";

    const int sut =
        run("--truth " + truth_.string() + " " + truth_.string() + " --result " + result_.string() +
            " " + result_.string() + " --max-range 6 --json " + json.string());

    ASSERT_EQ(sut, kExitOk) << stderr_;
    const std::string text = slurp(json);
    EXPECT_DOUBLE_EQ(numberAfter(text, {"frames"}), 2 * kFrames);
    EXPECT_NE(text.find("\"trunks_source\": \"trunks.csv\""), std::string::npos);
    EXPECT_DOUBLE_EQ(numberAfter(text, {"trunks", "detections"}), 2 * 3);
    EXPECT_DOUBLE_EQ(numberAfter(text, {"trunks", "false_trunks"}), 2);
    EXPECT_DOUBLE_EQ(
        numberAfter(text, {"classes", "ground", "within", "\"max_range_m\": 6,", "tp"}),
        2 * kFrames * (kGroundPerFrame - kMissedGroundPerFrame));
}

// The truth's trunk (columns 20-23, surface at 2 m, 0.08 m wide) as a scene
// object: the camera 1 m up looking along world +x (optical x = -y, y = -z),
// the axis 2.04 m ahead and 0.1122 m right so that it projects onto column 21.5.
constexpr const char* kSceneJson = R"({"format": "terrain-scene/1", "generator": "test",
  "trunks": [{"x": 2.04, "y": -0.1122, "diameter_m": 0.08, "height_m": 3, "tilt_deg": 0,
              "tilt_dir_deg": 0}],
  "obstacles": [{"kind": "rock", "x": 6, "y": 0, "z": 0, "size_x_m": 0.5, "size_y_m": 0.5,
                 "size_z_m": 0.4, "yaw_deg": 0}]})";
constexpr const char* kForwardPose = " 0 0 1 -0.5 0.5 -0.5 0.5\n";

TEST_F(EvalCli, sceneJsonGivesExactTrunksAndObstacleObjects) {
    const fs::path json = root_ / "eval.json";
    std::ofstream(truth_ / "scene.json") << kSceneJson;
    std::ofstream(truth_ / "poses.txt") << "0" << kForwardPose << "1" << kForwardPose;

    const int sut = run("--truth " + truth_.string() + " --result " + result_.string() +
                        " --json " + json.string());

    ASSERT_EQ(sut, kExitOk) << stderr_;
    const std::string text = slurp(json);
    EXPECT_NE(text.find("\"truth_objects\": \"scene.json\""), std::string::npos);
    EXPECT_DOUBLE_EQ(numberAfter(text, {"trunks", "truth_objects"}), kFrames);
    EXPECT_DOUBLE_EQ(numberAfter(text, {"trunks", "recall"}), 1.0);
    EXPECT_DOUBLE_EQ(numberAfter(text, {"objects", "obstacles", "instances"}), 0);
    EXPECT_NE(stdout_.find("Obstacle objects (scene.json"), std::string::npos);
}

TEST_F(EvalCli, sceneJsonWithoutPosesIsDataErrorNamingPoses) {
    std::ofstream(truth_ / "scene.json") << kSceneJson;

    const int sut = run("--truth " + truth_.string() + " --result " + result_.string());

    EXPECT_EQ(sut, kExitDataError);
    EXPECT_NE(stderr_.find("poses.txt: missing"), std::string::npos) << stderr_;
}

TEST_F(EvalCli, badPoseLineIsDataErrorNamingFileAndLine) {
    std::ofstream(truth_ / "scene.json") << kSceneJson;
    std::ofstream(truth_ / "poses.txt") << "0" << kForwardPose << "1 0 0 one\n";

    const int sut = run("--truth " + truth_.string() + " --result " + result_.string());

    EXPECT_EQ(sut, kExitDataError);
    EXPECT_NE(stderr_.find("poses.txt:2: expected"), std::string::npos) << stderr_;
}

TEST_F(EvalCli, summaryOfPerSequenceScoresNamesTheWorstAndWritesTheTable) {
    const fs::path json = root_ / "eval.json";
    const fs::path table = root_ / "sequences.csv";
    ASSERT_EQ(run("--truth " + truth_.string() + " --result " + result_.string() + " --json " +
                  json.string()),
              kExitOk);

    const int sut =
        run("--summary " + json.string() + " " + json.string() +
            " --labels first second --pooled " + json.string() + " --table " + table.string());

    ASSERT_EQ(sut, kExitOk) << stderr_;
    EXPECT_NE(stdout_.find("Acceptance figures over 2 sequence(s)"), std::string::npos);
    EXPECT_NE(stdout_.find("ground.tpr@10m"), std::string::npos);
    EXPECT_NE(stdout_.find("first"), std::string::npos);  // ties: the first one is the worst
    const std::string csv = slurp(table);
    EXPECT_EQ(csv.rfind("sequence,json,ground.tpr@10m", 0), 0U) << csv;
    EXPECT_NE(csv.find("\nsecond,"), std::string::npos);
}

TEST_F(EvalCli, summaryUsageErrorsExitTwo) {
    EXPECT_EQ(run("--summary a.json --labels one two"), kExitUsage);
    EXPECT_NE(stderr_.find("--labels lists 2"), std::string::npos) << stderr_;
    EXPECT_EQ(run("--summary a.json --truth " + truth_.string()), kExitUsage);
    EXPECT_EQ(
        run("--truth " + truth_.string() + " --result " + result_.string() + " --table t.csv"),
        kExitUsage);
}

TEST_F(EvalCli, missingTruthFrameIsDataErrorNamingTheFile) {
    const fs::path missing = drivers::framePath(truth_, SequenceStream::kDisparity, 1);
    fs::remove(missing);

    const int sut = run("--truth " + truth_.string() + " --result " + result_.string());

    EXPECT_EQ(sut, kExitDataError);
    EXPECT_NE(stderr_.find(missing.string()), std::string::npos) << stderr_;
}

TEST_F(EvalCli, resultFrameCountMismatchIsDataError) {
    fs::remove(drivers::framePath(result_, SequenceStream::kLabels, 1));

    const int sut = run("--truth " + truth_.string() + " --result " + result_.string());

    EXPECT_EQ(sut, kExitDataError);
    EXPECT_NE(stderr_.find((result_ / "labels").string()), std::string::npos) << stderr_;
}

TEST_F(EvalCli, resultOfWrongSizeIsDataError) {
    const fs::path wrong = drivers::framePath(result_, SequenceStream::kLabels, 0);
    ASSERT_TRUE(
        cv::imwrite(wrong.string(), cv::Mat(kHeightPx, kWidthPx + 1, CV_8UC1, cv::Scalar(0))));

    const int sut = run("--truth " + truth_.string() + " --result " + result_.string());

    EXPECT_EQ(sut, kExitDataError);
    EXPECT_NE(stderr_.find(wrong.string()), std::string::npos) << stderr_;
    EXPECT_NE(stderr_.find("size"), std::string::npos) << stderr_;
}

TEST_F(EvalCli, usageErrorsExitTwo) {
    EXPECT_EQ(run(""), kExitUsage);
    EXPECT_EQ(run("--truth " + truth_.string()), kExitUsage);
    EXPECT_EQ(run("--truth a b --result c"), kExitUsage);
    EXPECT_EQ(run("--truth a --result c --max-range -1"), kExitUsage);
    EXPECT_EQ(run("--bogus"), kExitUsage);
    EXPECT_NE(stderr_.find("usage:"), std::string::npos);
}

TEST_F(EvalCli, middleburyModeScoresEachScene) {
    // One synthetic scene: GT d = 8 px (scale 4 -> grey 32), right half occluded.
    constexpr int kScale = 4;
    constexpr float kDisparityPx = 8.0F;
    const fs::path scene = root_ / "mb" / "flat";
    const fs::path resultDir = root_ / "mb-result";
    fs::create_directories(scene);
    fs::create_directories(resultDir);
    std::ofstream(scene / "info.txt") << kScale << "\n" << 16 << "\n";
    const cv::Mat grey(kHeightPx, kWidthPx, CV_8UC3, cv::Scalar(128, 128, 128));
    cv::Mat nonocc(kHeightPx, kWidthPx, CV_8UC1, cv::Scalar(255));
    nonocc.colRange(kWidthPx / 2, kWidthPx).setTo(0);
    ASSERT_TRUE(cv::imwrite((scene / "imL.png").string(), grey));
    ASSERT_TRUE(cv::imwrite((scene / "imR.png").string(), grey));
    ASSERT_TRUE(
        cv::imwrite((scene / "groundtruth.png").string(),
                    cv::Mat(kHeightPx, kWidthPx, CV_8UC1, cv::Scalar(kDisparityPx * kScale))));
    ASSERT_TRUE(cv::imwrite((scene / "nonocc.png").string(), nonocc));
    ASSERT_TRUE(cv::imwrite((scene / "all.png").string(),
                            cv::Mat(kHeightPx, kWidthPx, CV_8UC1, cv::Scalar(255))));
    ASSERT_TRUE(cv::imwrite((scene / "disc.png").string(), nonocc));
    // The estimate is right on the left half and 3 px off on the right (occluded) half.
    cv::Mat estimate(kHeightPx, kWidthPx, CV_32FC1, cv::Scalar(kDisparityPx));
    estimate.colRange(kWidthPx / 2, kWidthPx).setTo(kDisparityPx + 3.0F);
    cv::Mat encoded;
    drivers::encodeDisparityPng(estimate, encoded);
    ASSERT_TRUE(cv::imwrite((resultDir / "flat.png").string(), encoded));
    const fs::path json = root_ / "mb.json";

    const int sut = run("--middlebury " + (root_ / "mb").string() + " --result " +
                        resultDir.string() + " --json " + json.string());

    ASSERT_EQ(sut, kExitOk) << stderr_;
    const std::string text = slurp(json);
    EXPECT_DOUBLE_EQ(numberAfter(text, {"flat", "nonocc", "bad1_all"}), 0.0);
    EXPECT_DOUBLE_EQ(numberAfter(text, {"flat", "all", "bad1_all"}), 0.5);
    EXPECT_DOUBLE_EQ(numberAfter(text, {"flat", "all", "density"}), 1.0);
}

TEST_F(EvalCli, middleburyMissingResultNamesTheFile) {
    const fs::path mbRoot = CANOPY_MIDDLEBURY_ROOT;
    if (!fs::is_directory(mbRoot)) GTEST_SKIP();
    fs::create_directories(root_ / "empty");

    const int sut =
        run("--middlebury " + mbRoot.string() + " --result " + (root_ / "empty").string());

    EXPECT_EQ(sut, kExitDataError);
    EXPECT_NE(stderr_.find((root_ / "empty" / "cones.png").string()), std::string::npos) << stderr_;
}

}  // namespace
}  // namespace canopy::eval
