// canopy-sim output is a pure function of (preset, seed, frame): identical
// bytes across renderers, thread counts and render order; different seeds
// give different scenes. Also checks what every preset promises to contain.
#include <string>

#include <gtest/gtest.h>

#include "canopy/common/class_ids.h"
#include "sim_test_support.h"

namespace canopy::sim {
namespace {

using testing::kSmallHeightPx;
using testing::kSmallWidthPx;

constexpr int kFrame = 4;

SimConfig noisyConfig(const char* preset, uint32_t seed, int threads) {
    SimConfig c;  // every physics effect on, noise included
    c.preset = preset;
    c.seed = seed;
    c.widthPx = kSmallWidthPx;
    c.heightPx = kSmallHeightPx;
    c.threads = threads;
    return c;
}

RenderedFrame renderOne(const SimConfig& config, int frame) {
    auto r = Renderer::create(config);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    RenderedFrame out;
    if (r.ok()) r->render(frame, out);
    return out;
}

bool sameBytes(const cv::Mat& a, const cv::Mat& b) {
    return a.size() == b.size() && a.type() == b.type() &&
           std::equal(a.datastart, a.dataend, b.datastart);
}

void expectIdentical(const RenderedFrame& a, const RenderedFrame& b) {
    EXPECT_TRUE(sameBytes(a.left, b.left));
    EXPECT_TRUE(sameBytes(a.right, b.right));
    EXPECT_TRUE(sameBytes(a.labels, b.labels));
    EXPECT_TRUE(sameBytes(a.disparityPx, b.disparityPx));
    EXPECT_EQ(a.captureUs, b.captureUs);
}

TEST(SimDeterminism, SamePresetAndSeedGiveIdenticalBytes) {
    for (const char* preset : {"complex", "running-water"}) {
        const RenderedFrame first = renderOne(noisyConfig(preset, 7, 1), kFrame);
        const RenderedFrame second = renderOne(noisyConfig(preset, 7, 1), kFrame);
        SCOPED_TRACE(preset);
        expectIdentical(first, second);
    }
}

TEST(SimDeterminism, ThreadCountDoesNotChangeTheOutput) {
    constexpr int kThreads = 3;
    const RenderedFrame single = renderOne(noisyConfig("standing-water", 11, 1), kFrame);
    const RenderedFrame multi = renderOne(noisyConfig("standing-water", 11, kThreads), kFrame);
    expectIdentical(single, multi);
}

TEST(SimDeterminism, RenderOrderDoesNotChangeAFrame) {
    auto sut = Renderer::create(noisyConfig("moderate", 2, 1));
    ASSERT_TRUE(sut.ok());
    RenderedFrame scratch;
    for (int i = 0; i < kFrame; ++i) sut->render(i, scratch);
    RenderedFrame afterOthers;
    sut->render(kFrame, afterOthers);
    expectIdentical(afterOthers, renderOne(noisyConfig("moderate", 2, 1), kFrame));
}

TEST(SimDeterminism, DifferentSeedsGiveDifferentScenes) {
    const RenderedFrame a = renderOne(noisyConfig("moderate", 1, 1), 0);
    const RenderedFrame b = renderOne(noisyConfig("moderate", 2, 1), 0);
    EXPECT_FALSE(sameBytes(a.left, b.left));
    EXPECT_FALSE(sameBytes(a.labels, b.labels));
}

TEST(SimDeterminism, ConsecutiveFramesMoveForward) {
    auto sut = Renderer::create(noisyConfig("simple", 1, 1));
    ASSERT_TRUE(sut.ok());
    const double speedMps = sut->config().speedMps;
    const double fps = sut->config().fps;
    constexpr double kToleranceM = 1e-9;
    EXPECT_NEAR(sut->cameraPose(1).positionM[0] - sut->cameraPose(0).positionM[0], speedMps / fps,
                kToleranceM);
}

// What each preset promises at every seed: ground in the lower image,
// trunks within 2-10 m, water within 2-7 m for the water presets.
struct ContentCount {
    int lowerGround = 0;
    int lowerPixels = 0;
    int nearTrunk = 0;
    int nearWater = 0;
};

ContentCount countContent(const RenderedFrame& f, double focalBaselinePxM) {
    constexpr double kTrunkMinM = 2.0, kTrunkMaxM = 10.0;
    constexpr double kWaterMinM = 2.0, kWaterMaxM = 7.0;
    ContentCount c;
    for (int v = 0; v < f.labels.rows; ++v) {
        for (int u = 0; u < f.labels.cols; ++u) {
            const uint8_t label = f.labels.at<uint8_t>(v, u);
            const auto d = static_cast<double>(f.disparityPx.at<float>(v, u));
            const double z = d > 0.0 ? focalBaselinePxM / d : 0.0;
            if (v >= f.labels.rows / 2) {
                ++c.lowerPixels;
                if (label == toByte(ClassId::kGround)) ++c.lowerGround;
            }
            if (label == toByte(ClassId::kTrunk) && z >= kTrunkMinM && z <= kTrunkMaxM)
                ++c.nearTrunk;
            if (label == toByte(ClassId::kWater) && z >= kWaterMinM && z <= kWaterMaxM)
                ++c.nearWater;
        }
    }
    return c;
}

TEST(SimPresets, EveryPresetHasGroundTrunksAndItsWater) {
    constexpr uint32_t kSeeds[] = {1, 2, 3};
    constexpr double kMinLowerGroundFraction = 0.3;
    constexpr int kMinPixels = 20;
    for (const std::string& preset : presetNames()) {
        for (const uint32_t seed : kSeeds) {
            auto sut = Renderer::create(noisyConfig(preset.c_str(), seed, 1));
            ASSERT_TRUE(sut.ok());
            RenderedFrame frame;
            sut->render(0, frame);
            const auto info = sut->sequenceInfo(1);
            const ContentCount c = countContent(frame, info.focalPx * info.baselineM);
            SCOPED_TRACE(preset + " seed " + std::to_string(seed));
            EXPECT_GT(c.lowerGround, kMinLowerGroundFraction * c.lowerPixels);
            EXPECT_GT(c.nearTrunk, kMinPixels);
            if (sut->scene().water != WaterKind::kNone)
                EXPECT_GT(c.nearWater, kMinPixels);
            else
                EXPECT_EQ(c.nearWater, 0);
        }
    }
}

TEST(SimPresets, UnknownPresetAndBadConfigAreNamedInTheError) {
    SimConfig config = noisyConfig("swamp", 1, 1);
    auto unknown = Renderer::create(config);
    ASSERT_FALSE(unknown.ok());
    EXPECT_NE(unknown.error().message.find("swamp"), std::string::npos);
    config.preset = "simple";
    config.polarizerRightDeg = 0.0;  // both at 0: no reference side
    auto bad = Renderer::create(config);
    ASSERT_FALSE(bad.ok());
    EXPECT_NE(bad.error().message.find("polarizer"), std::string::npos);
}

}  // namespace
}  // namespace canopy::sim
