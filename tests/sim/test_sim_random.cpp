// --preset random: a pure function of the seed (two renders bit-identical,
// scene.json replays the draw), different seeds draw different scenes, and
// the draw stays inside its documented ranges (tests/sim/README.md).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <numbers>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "canopy/common/class_ids.h"
#include "canopy/sim/sim_sequence.h"

namespace canopy::sim {
namespace {

namespace fs = std::filesystem;

constexpr int kWidthPx = 96;
constexpr int kHeightPx = 72;
constexpr int kFrames = 2;
constexpr int kDrawSeeds = 400;

std::string readFile(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

fs::path writeRandom(uint32_t seed, const std::string& tag) {
    SimConfig config;
    config.preset = kRandomPresetName;
    config.seed = seed;
    config.widthPx = kWidthPx;
    config.heightPx = kHeightPx;
    const fs::path dir = fs::temp_directory_path() / ("canopy_sim_random_" + tag);
    fs::remove_all(dir);
    auto renderer = Renderer::create(config);
    EXPECT_TRUE(renderer.ok());
    if (renderer.ok()) {
        EXPECT_TRUE(writeSimSequence(renderer.value(), kFrames, dir, {}).ok());
    }
    return dir;
}

TEST(SimRandom, IsListedAsAPreset) {
    const auto& names = presetNames();
    EXPECT_NE(std::find(names.begin(), names.end(), kRandomPresetName), names.end());
}

TEST(SimRandom, OneSeedRendersBitIdenticalSequences) {
    const fs::path a = writeRandom(17, "a");
    const fs::path b = writeRandom(17, "b");
    int compared = 0;
    for (const auto& entry : fs::recursive_directory_iterator(a)) {
        if (!entry.is_regular_file()) continue;
        const fs::path other = b / fs::relative(entry.path(), a);
        EXPECT_EQ(readFile(entry.path()), readFile(other)) << other;
        ++compared;
    }
    EXPECT_GE(compared, 4 * kFrames + 3);  // 4 images a frame, yaml, poses, scene
    fs::remove_all(a);
    fs::remove_all(b);
}

TEST(SimRandom, DifferentSeedsDrawDifferentScenes) {
    const fs::path a = writeRandom(17, "c");
    const fs::path b = writeRandom(18, "d");
    const auto sceneA = nlohmann::json::parse(readFile(a / "scene.json"));
    const auto sceneB = nlohmann::json::parse(readFile(b / "scene.json"));
    EXPECT_EQ(sceneA["preset"], kRandomPresetName);
    EXPECT_NE(sceneA["scene"], sceneB["scene"]);
    EXPECT_NE(sceneA["trunks"], sceneB["trunks"]);
    EXPECT_NE(readFile(a / "left" / "000000.png"), readFile(b / "left" / "000000.png"));
    fs::remove_all(a);
    fs::remove_all(b);
}

TEST(SimRandom, DrawStaysInItsRanges) {
    constexpr double kMaxSlope = 0.2;
    int water = 0;
    int dusk = 0;
    for (uint32_t seed = 1; seed <= kDrawSeeds; ++seed) {
        const ScenePreset p = randomPreset(seed);
        SCOPED_TRACE(seed);
        ASSERT_TRUE(p.drawnMount);
        EXPECT_GE(p.mountHeightM, 0.8);
        EXPECT_LE(p.mountHeightM, 1.8);
        EXPECT_GE(p.mountPitchDeg, -25.0);
        EXPECT_LE(p.mountPitchDeg, -5.0);
        EXPECT_LE(std::fabs(p.nominalMountHeightM - p.mountHeightM), 0.08 + 1e-9);
        EXPECT_LE(std::fabs(p.nominalMountPitchDeg - p.mountPitchDeg), 4.0 + 1e-9);
        EXPECT_LE(std::fabs(p.slopeAlong), kMaxSlope);
        EXPECT_LE(std::fabs(p.downhillSlope), kMaxSlope);
        EXPECT_LE(p.maxTrunkTiltDeg, 30.0);
        water += p.water != WaterKind::kNone ? 1 : 0;
        dusk += p.light == "dusk" ? 1 : 0;
        EXPECT_EQ(randomPreset(seed).mountHeightM, p.mountHeightM);  // pure function
    }
    // Half the draws hold water (so water is scored), a fifth are dusk.
    EXPECT_NEAR(static_cast<double>(water) / kDrawSeeds, 0.5, 0.08);
    EXPECT_NEAR(static_cast<double>(dusk) / kDrawSeeds, 0.2, 0.06);
}

// Over a handful of seeds the draw holds every obstacle kind the presets
// lack, in their size ranges, saplings and trunks leaning past 20 deg.
TEST(SimRandom, DrawsUndergrowthRocksAndLogs) {
    constexpr int kSeeds = 12;
    constexpr int kFramesSeen = 30;
    std::map<std::string, int> kinds;
    int saplings = 0;
    int leaning = 0;
    for (uint32_t seed = 1; seed <= kSeeds; ++seed) {
        SimConfig config;
        config.preset = kRandomPresetName;
        config.seed = seed;
        auto sut = Renderer::create(config);
        ASSERT_TRUE(sut.ok());
        const SceneTruth truth = sut->sceneTruth(kFramesSeen);
        for (const TrunkTruth& t : truth.trunks) {
            EXPECT_LE(t.tiltDeg, 30.0 + 1e-9);
            saplings += t.diameterM >= 0.03 && t.diameterM <= 0.08 ? 1 : 0;
            leaning += t.tiltDeg > 20.0 ? 1 : 0;
        }
        for (const ObstacleTruth& o : truth.obstacles) {
            ++kinds[o.kind];
            if (o.kind == "log") {
                EXPECT_GE(o.sizeYM, 0.15 - 1e-9);
                EXPECT_LE(o.sizeYM, 0.6 + 1e-9);
                EXPECT_LT(o.sizeZM, o.sizeYM + 0.5 + 1e-9);  // propped at most 0.5 m
            }
            if (o.kind == "bush" || o.kind == "fern") {
                EXPECT_LE(o.sizeZM, 1.5 + 1e-6);
            }
        }
    }
    EXPECT_GT(saplings, 0);
    EXPECT_GT(leaning, 0);
    for (const char* kind : {"rock", "bush", "fern", "log", "ditch"}) {
        EXPECT_GT(kinds[kind], 0) << kind;
    }
}

// Driven motion: speeds within 0-3 m/s with stops, yaw rates within
// 30 deg/s with real turns, heading 0 at frame 0 (the odom frame's x).
TEST(SimRandom, MotionTurnsStopsAndStaysInRange) {
    constexpr int kSeeds = 8;
    constexpr int kFramesDriven = 120;
    constexpr double kMaxSpeedMps = 3.0;
    constexpr double kMaxYawRateDegS = 30.0;
    double fastestTurn = 0.0;
    int stoppedFrames = 0;
    for (uint32_t seed = 1; seed <= kSeeds; ++seed) {
        SimConfig config;
        config.preset = kRandomPresetName;
        config.seed = seed;
        auto sut = Renderer::create(config);
        ASSERT_TRUE(sut.ok());
        double previousHeading = 0.0;
        SequencePose previous = sut->sequencePose(0);
        for (int f = 1; f < kFramesDriven; ++f) {
            const CameraPose pose = sut->cameraPose(f);
            const SequencePose now = sut->sequencePose(f);
            const double speed = std::hypot(now.positionM[0] - previous.positionM[0],
                                            now.positionM[1] - previous.positionM[1]) *
                                 config.fps;
            const double heading =
                std::atan2(pose.zAxis[1], pose.zAxis[0]) * 180.0 / std::numbers::pi;
            const double yawRate = std::fabs(heading - previousHeading) * config.fps;
            EXPECT_LE(speed, kMaxSpeedMps + 1e-6);
            if (f > 1) {
                EXPECT_LE(yawRate, kMaxYawRateDegS + 1e-6);
                fastestTurn = std::max(fastestTurn, yawRate);
            }
            stoppedFrames += speed < 1e-3 ? 1 : 0;
            previous = now;
            previousHeading = heading;
        }
    }
    EXPECT_GT(fastestTurn, 5.0);
    EXPECT_GT(stoppedFrames, 0);
}

// A deep ditch a few metres ahead: every pixel whose ground-truth 3D point
// (disparity from the true surface) lies in its footprint, lower than the
// step below the surrounding ground, is class 4. From a camera 1-2 m high
// most of a narrow ditch's bottom hides behind its near lip: what shows is
// the far wall.
TEST(SimRandom, DitchBottomIsLabelledObstacle) {
    constexpr double kMinDepthM = 0.5;
    constexpr double kBumpMarginM = 0.13;  // flat draws: bumps of at most +/-0.06 m
    constexpr int kMaxSeed = 500;
    uint32_t seed = 0;
    NegativeObstacle ditch;
    for (uint32_t s = 1; s <= kMaxSeed && seed == 0; ++s) {
        const ScenePreset draw = randomPreset(s);
        if (draw.ground != GroundKind::kFlat) continue;  // a level bottom: z tells bottom from wall
        for (const NegativeObstacle& n : draw.negativeObstacles) {
            if (n.kind == NegativeObstacle::Kind::kDitch && n.depthM >= kMinDepthM && n.xM > 3.0 &&
                n.xM < 7.0 && std::fabs(n.yM) < 1.0 && n.widthM > 1.2) {
                seed = s;
                ditch = n;
                break;
            }
        }
    }
    ASSERT_NE(seed, 0U) << "no seed in 1.." << kMaxSeed << " draws a near ditch";
    SimConfig config;
    config.preset = kRandomPresetName;
    config.seed = seed;
    config.widthPx = 320;
    config.heightPx = 240;
    auto sut = Renderer::create(config);
    ASSERT_TRUE(sut.ok());
    RenderedFrame frame;
    sut->render(0, frame);
    const CameraPose pose = sut->cameraPose(0);
    const double f = config.effectiveFocalPx();
    const double cx = 0.5 * (config.widthPx - 1);
    const double cy = 0.5 * (config.heightPx - 1);
    const double yaw = ditch.yawDeg * std::numbers::pi / 180.0;
    const SceneTruth truth = sut->sceneTruth(1);
    double bottomZ = 0.0;
    for (const ObstacleTruth& o : truth.obstacles) {
        if (o.kind == "ditch" && std::fabs(o.xM + truth.originM[0] - ditch.xM) < 1e-9) {
            bottomZ = o.zM + truth.originM[2];
        }
    }
    int onBottom = 0;
    int obstacle = 0;
    for (int v = 0; v < frame.labels.rows; ++v) {
        for (int u = 0; u < frame.labels.cols; ++u) {
            const double d = frame.disparityPx.at<float>(v, u);
            if (d <= 0.0) continue;
            const double z = f * config.baselineM / d;
            double p[3];
            for (int i = 0; i < 3; ++i) {
                p[i] = pose.positionM[i] + z * (pose.zAxis[i] + pose.xAxis[i] * (u - cx) / f +
                                                pose.yAxis[i] * (v - cy) / f);
            }
            const double dx = p[0] - ditch.xM;
            const double dy = p[1] - ditch.yM;
            const double across = dx * std::cos(yaw) + dy * std::sin(yaw);
            const double along = -dx * std::sin(yaw) + dy * std::cos(yaw);
            if (std::fabs(across) > 0.5 * ditch.widthM ||
                std::fabs(along) > 0.5 * ditch.lengthM - ditch.wallM) {
                continue;
            }
            // Below the rim by more than the step (and not a trunk standing in it).
            if (p[2] > bottomZ + ditch.depthM - kTraversableStepM - kBumpMarginM) continue;
            ++onBottom;
            obstacle += frame.labels.at<uint8_t>(v, u) == toByte(ClassId::kObstacle) ? 1 : 0;
        }
    }
    SCOPED_TRACE("seed " + std::to_string(seed));
    EXPECT_GE(onBottom, 40);
    EXPECT_EQ(obstacle, onBottom);
}

}  // namespace
}  // namespace canopy::sim
