// scene.json and poses.txt agree with the rendered labels: every listed
// trunk, reprojected with its frame's pose, lands on trunk pixels at that
// trunk's own depth (ground-truth disparity), and every listed rock or bush
// on obstacle pixels at its depth. Read back from the written files,
// exactly as canopy-eval reads them (sequence-format.md).
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "canopy/common/class_ids.h"
#include "canopy/drivers/sequence.h"
#include "canopy/sim/sim_sequence.h"

namespace canopy::sim {
namespace {

namespace fs = std::filesystem;

constexpr int kWidthPx = 320;
constexpr int kHeightPx = 240;
constexpr int kFrames = 3;
constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kProbeHeightM = 1.6;  // above every bush and rock top of the presets
constexpr double kMinDepthM = 2.0;
constexpr double kMaxDepthM = 12.0;
constexpr double kMinHalfWidthPx = 1.5;  // a probe must fall well inside the trunk
constexpr int kBorderPx = 2;
constexpr double kMinTrunkHitShare = 0.9;
constexpr double kMinObstacleHitShare = 0.8;
constexpr int kMinProbes = 8;
constexpr double kBaselineM = 0.12;           // SimConfig's default
constexpr double kDisparityTolerance = 0.03;  // relative, beyond the object's depth span

struct Pose {
    std::array<double, 3> p{};
    std::array<double, 9> r{};  // camera -> world, row-major
};

std::vector<Pose> readPoses(const fs::path& file) {
    std::vector<Pose> poses;
    std::ifstream in(file);
    int index = 0;
    double x, y, z, qx, qy, qz, qw;
    while (in >> index >> x >> y >> z >> qx >> qy >> qz >> qw) {
        Pose pose;
        pose.p = {x, y, z};
        pose.r = {
            1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw),     2 * (qx * qz + qy * qw),
            2 * (qx * qy + qz * qw),     1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw),
            2 * (qx * qz - qy * qw),     2 * (qy * qz + qx * qw),     1 - 2 * (qx * qx + qy * qy)};
        poses.push_back(pose);
    }
    return poses;
}

// World point -> camera coordinates (x right, y down, z forward).
std::array<double, 3> toCamera(const Pose& pose, const std::array<double, 3>& w) {
    const double d[3] = {w[0] - pose.p[0], w[1] - pose.p[1], w[2] - pose.p[2]};
    std::array<double, 3> c{};
    for (int i = 0; i < 3; ++i) {
        c[static_cast<size_t>(i)] = pose.r[static_cast<size_t>(i)] * d[0] +
                                    pose.r[static_cast<size_t>(3 + i)] * d[1] +
                                    pose.r[static_cast<size_t>(6 + i)] * d[2];
    }
    return c;
}

struct Probe {
    std::array<double, 3> point;
    double radiusM;         // lateral half-width (sets the minimum pixel size)
    double depthHalfSpanM;  // the surface lies within this of the point in depth
};

struct Tally {
    int probes = 0;
    int hits = 0;
    double share() const { return probes > 0 ? static_cast<double>(hits) / probes : 0.0; }
};

class SceneTruthTest : public ::testing::Test {
  protected:
    void render(const char* preset, uint32_t seed) {
        SimConfig config;
        config.preset = preset;
        config.seed = seed;
        config.widthPx = kWidthPx;
        config.heightPx = kHeightPx;
        auto renderer = Renderer::create(config);
        ASSERT_TRUE(renderer.ok());
        dir_ = fs::temp_directory_path() /
               ("canopy_sim_scene_truth_" + std::string(preset) + std::to_string(seed));
        fs::remove_all(dir_);
        ASSERT_TRUE(writeSimSequence(renderer.value(), kFrames, dir_, {}).ok());
        focalPx_ = config.effectiveFocalPx();
        std::ifstream in(dir_ / "scene.json");
        scene_ = nlohmann::json::parse(in);
        poses_ = readPoses(dir_ / "poses.txt");
    }
    void TearDown() override { fs::remove_all(dir_); }

    // Share of probes, over all frames, whose pixel holds one of `classes` at
    // the probe's depth.
    Tally tally(const std::vector<Probe>& probes, std::initializer_list<ClassId> classes) const {
        Tally t;
        const double cx = 0.5 * (kWidthPx - 1);
        const double cy = 0.5 * (kHeightPx - 1);
        for (int f = 0; f < kFrames; ++f) {
            const cv::Mat labels =
                cv::imread(drivers::framePath(dir_, drivers::SequenceStream::kLabels, f).string(),
                           cv::IMREAD_UNCHANGED);
            const cv::Mat disparity16 = cv::imread(
                drivers::framePath(dir_, drivers::SequenceStream::kDisparity, f).string(),
                cv::IMREAD_UNCHANGED);
            for (const Probe& probe : probes) {
                const auto c = toCamera(poses_[static_cast<size_t>(f)], probe.point);
                if (c[2] < kMinDepthM || c[2] > kMaxDepthM) continue;
                if (probe.radiusM * focalPx_ / c[2] < kMinHalfWidthPx) continue;
                const int u = static_cast<int>(std::lround(focalPx_ * c[0] / c[2] + cx));
                const int v = static_cast<int>(std::lround(focalPx_ * c[1] / c[2] + cy));
                if (u < kBorderPx || v < kBorderPx || u >= kWidthPx - kBorderPx ||
                    v >= kHeightPx - kBorderPx) {
                    continue;
                }
                const uint8_t label = labels.at<uint8_t>(v, u);
                const double d = disparity16.at<uint16_t>(v, u) / 256.0;
                const double fb = focalPx_ * kBaselineM;
                const double dMin = fb / (c[2] + probe.depthHalfSpanM) * (1 - kDisparityTolerance);
                const double dMax = fb / (c[2] - probe.depthHalfSpanM) * (1 + kDisparityTolerance);
                if (d > dMax) continue;  // something nearer stands in front: hidden
                ++t.probes;
                bool classOk = false;
                for (const ClassId id : classes) classOk = classOk || label == toByte(id);
                t.hits += classOk && d >= dMin && d <= dMax ? 1 : 0;
            }
        }
        return t;
    }

    // A point on each trunk's axis kProbeHeightM above its base, shifted
    // sideways (world y) by `offsetDiameters` trunk diameters.
    std::vector<Probe> trunkProbes(double offsetDiameters) const {
        std::vector<Probe> probes;
        for (const auto& t : scene_["trunks"]) {
            const double tilt = t["tilt_deg"].get<double>() * kDegToRad;
            const double dir = t["tilt_dir_deg"].get<double>() * kDegToRad;
            const double along = kProbeHeightM / std::cos(tilt);
            const double d = t["diameter_m"].get<double>();
            probes.push_back({{t["x"].get<double>() + along * std::sin(tilt) * std::cos(dir),
                               t["y"].get<double>() + along * std::sin(tilt) * std::sin(dir) +
                                   offsetDiameters * d,
                               t["z"].get<double>() + kProbeHeightM},
                              0.5 * d,
                              0.5 * d});
        }
        return probes;
    }

    // The middle of each obstacle's visible height above its base.
    std::vector<Probe> obstacleProbes() const {
        std::vector<Probe> probes;
        for (const auto& o : scene_["obstacles"]) {
            const double sizeZ = o["size_z_m"].get<double>();
            const double half =
                0.5 * std::min(o["size_x_m"].get<double>(), o["size_y_m"].get<double>());
            probes.push_back(
                {{o["x"].get<double>(), o["y"].get<double>(), o["z"].get<double>() + 0.5 * sizeZ},
                 std::min(half, 0.5 * sizeZ),
                 0.5 * std::max(o["size_x_m"].get<double>(), o["size_y_m"].get<double>())});
        }
        return probes;
    }

    fs::path dir_;
    nlohmann::json scene_;
    std::vector<Pose> poses_;
    double focalPx_ = 0.0;
};

TEST_F(SceneTruthTest, FilesFollowTheSpec) {
    render("moderate", 4);
    EXPECT_EQ(scene_["format"], "terrain-scene/1");
    EXPECT_EQ(scene_["generator"]["name"], "canopy-sim");
    ASSERT_EQ(poses_.size(), static_cast<size_t>(kFrames));
    // Origin on the ground below the camera at frame 0: x = y = 0, z = height.
    EXPECT_DOUBLE_EQ(poses_[0].p[0], 0.0);
    EXPECT_DOUBLE_EQ(poses_[0].p[1], 0.0);
    EXPECT_GT(poses_[0].p[2], 1.0);
    // Optical axis (camera z, third column) looks forward (+x) and down.
    EXPECT_GT(poses_[0].r[2], 0.9);
    EXPECT_LT(poses_[0].r[8], 0.0);
    // Camera x (right) is world -y.
    EXPECT_LT(poses_[0].r[3], -0.9);
}

TEST_F(SceneTruthTest, ReprojectedTrunksLandOnTrunkLabels) {
    for (const char* preset : {"moderate", "complex", "standing-water", "random"}) {
        SCOPED_TRACE(preset);
        render(preset, 5);
        const Tally onAxis = tally(trunkProbes(0.0), {ClassId::kTrunk});
        EXPECT_GE(onAxis.probes, kMinProbes);
        EXPECT_GE(onAxis.share(), kMinTrunkHitShare) << onAxis.hits << "/" << onAxis.probes;
        // Control: two diameters to the side is not that trunk.
        const Tally beside = tally(trunkProbes(2.0), {ClassId::kTrunk});
        EXPECT_LT(beside.share(), 0.3) << beside.hits << "/" << beside.probes;
    }
}

TEST_F(SceneTruthTest, ReprojectedObstaclesLandOnObstacleLabels) {
    for (const auto& [preset, seed] :
         {std::pair{"complex", 6U}, std::pair{"random", 3U}, std::pair{"random", 8U}}) {
        SCOPED_TRACE(std::string(preset) + " " + std::to_string(seed));
        render(preset, seed);
        const Tally t = tally(obstacleProbes(), {ClassId::kObstacle, ClassId::kTrunk});
        EXPECT_GE(t.probes, kMinProbes);
        EXPECT_GE(t.share(), kMinObstacleHitShare) << t.hits << "/" << t.probes;
        const Tally obstacle = tally(obstacleProbes(), {ClassId::kObstacle});
        EXPECT_GE(obstacle.share(), 0.6) << obstacle.hits << "/" << obstacle.probes;
    }
}

}  // namespace
}  // namespace canopy::sim
