// Bumblebee2Source against the simulated Bumblebee2 (SimBus): set-up and
// register programming, conversion against the rendered pair, polarizer
// side mapping, gain/shutter modes, frame-counter drop detection and every
// injected fault with its recovery time (printed as RECOVERY lines).
//
// Stepped sim mode (frames only on emitFrames) for the deterministic
// tests; paced mode (a frame every period) for the fault tests, whose reads
// wait on conditions with deadlines.
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>

#include "canopy/common/clock.h"
#include "canopy/drivers/bumblebee2_source.h"
#include "canopy/drivers/pgr_registers.h"
#include "canopy/drivers/sim_bumblebee.h"
#include "canopy/sim/renderer.h"

namespace canopy::drivers {
namespace {

constexpr int kWidthPx = 160;
constexpr int kHeightPx = 120;
constexpr int kSceneFrames = 2;
constexpr double kSteppedFps = 15.0;
constexpr double kPacedFps = 60.0;
constexpr int64_t kReadTimeoutNs = 20 * kNsPerMs;
constexpr int64_t kStepTimeoutNs = 200 * kNsPerMs;
constexpr int64_t kConditionDeadlineNs = 5 * kNsPerS;
constexpr int64_t kLostAfterMs = 150;
constexpr double kDemosaicToleranceLevels = 12.0;  // bilinear debayer of a rendered pair: ~6 levels
constexpr int kSeed = 5;

struct RenderedScene {
    std::vector<cv::Mat> left;  // BGR, as rendered
    std::vector<cv::Mat> right;
    SimScene scene;  // the same, through the colour filter
};

const RenderedScene& renderedScene() {
    static const RenderedScene rendered = [] {
        RenderedScene r;
        sim::SimConfig config;
        config.preset = "simple";
        config.seed = kSeed;
        config.widthPx = kWidthPx;
        config.heightPx = kHeightPx;
        auto renderer = sim::Renderer::create(config);
        EXPECT_TRUE(renderer.ok());
        sim::RenderedFrame frame;
        for (int i = 0; i < kSceneFrames; ++i) {
            renderer->render(i, frame);
            r.left.push_back(frame.left.clone());
            r.right.push_back(frame.right.clone());
            cv::Mat lb;
            cv::Mat rb;
            (void)mosaic(frame.left, BayerPattern::kRggb, lb);
            (void)mosaic(frame.right, BayerPattern::kRggb, rb);
            r.scene.leftBayer.push_back(lb);
            r.scene.rightBayer.push_back(rb);
        }
        return r;
    }();
    return rendered;
}

double meanAbsDiff(const cv::Mat& a, const cv::Mat& b) {
    return cv::norm(a, b, cv::NORM_L1) / static_cast<double>(a.total() * a.channels());
}

double meanLevel(const cv::Mat& image) {
    const cv::Scalar m = cv::mean(image);
    return (m[0] + m[1] + m[2]) / 3.0;
}

struct Rig {
    std::shared_ptr<SimBumblebee> camera;
    std::unique_ptr<Bumblebee2Source> sut;
    StereoFrame frame;
};

Bumblebee2Config sourceConfig(double fps) {
    Bumblebee2Config c;
    c.widthPx = kWidthPx;
    c.heightPx = kHeightPx;
    c.fps = fps;
    c.dmaBuffers = 4;
    c.lostAfterMs = kLostAfterMs;
    c.backoffInitialMs = 10;
    c.backoffMaxMs = 100;
    c.recoveryTimeoutMs = 3000;
    return c;
}

Rig makeRig(bool paced, const Bumblebee2Config& config, SimBumblebeeConfig simConfig = {},
            const SimScene* scene = nullptr) {
    Rig rig;
    simConfig.paced = paced;
    auto camera = SimBumblebee::create(simConfig, scene ? *scene : renderedScene().scene);
    EXPECT_TRUE(camera.ok()) << (camera.ok() ? "" : camera.error().message);
    rig.camera = camera.value();
    auto source = Bumblebee2Source::create(std::make_unique<SimBus>(rig.camera), config);
    EXPECT_TRUE(source.ok());
    rig.sut = std::move(source.value());
    rig.frame.allocate(kWidthPx, kHeightPx);
    return rig;
}

// Stepped mode: one frame on the wire, then read it.
FrameStatus stepAndRead(Rig& rig) {
    rig.camera->emitFrames(1);
    return rig.sut->read(rig.frame, kStepTimeoutNs);
}

// Reads until `done` holds or the deadline passes; true when it held.
bool readUntil(Rig& rig, const std::function<bool(FrameStatus)>& done) {
    const int64_t deadline = monotonicNs() + kConditionDeadlineNs;
    while (monotonicNs() < deadline) {
        if (done(rig.sut->read(rig.frame, kReadTimeoutNs))) return true;
    }
    return false;
}

bool deliveredWhileRunning(Rig& rig, FrameStatus st) {
    return st == FrameStatus::kOk && rig.sut->state() == SourceState::kRunning;
}

void printRecovery(const char* fault, int64_t elapsedNs) {
    std::printf("RECOVERY %-22s %7.1f ms (fault injected -> next frame delivered)\n", fault,
                static_cast<double>(elapsedNs) / static_cast<double>(kNsPerMs));
}

// ---- set-up -----------------------------------------------------------------

TEST(Bumblebee2Setup, ProgramsAndReadsBackRegisters) {
    Bumblebee2Config config = sourceConfig(kSteppedFps);
    config.imageOrder = StereoOrder::kRightFirst;
    Rig rig = makeRig(false, config);

    const Status started = rig.sut->start();

    ASSERT_TRUE(started.ok()) << started.error().message;
    EXPECT_EQ(rig.camera->registerValue(pgr::kImageOrder), pgr::kImageOrderRightFirst);
    EXPECT_EQ(rig.camera->registerValue(pgr::kImageDataFormat), pgr::kByteOrderNative);
    const uint32_t want = pgr::kFrameInfoTimestamp | pgr::kFrameInfoCounter;
    EXPECT_EQ(rig.camera->registerValue(pgr::kFrameInfo) & want, want);
    EXPECT_EQ(rig.sut->serialNumber(), rig.camera->config().serialNumber);
    EXPECT_EQ(rig.sut->guid(), rig.camera->config().guid);
    EXPECT_EQ(rig.sut->bayerPattern(), BayerPattern::kRggb);
    EXPECT_TRUE(rig.camera->transmitting());
    EXPECT_EQ(rig.sut->state(), SourceState::kRunning);
    EXPECT_EQ(stepAndRead(rig), FrameStatus::kOk);
}

TEST(Bumblebee2Setup, PacketSizeFollowsFrameRate) {
    constexpr uint32_t kBb2PacketAt15FpsBytes = 1152;  // 640*480*2*15/8000
    EXPECT_EQ(format7PacketBytes(640, 480, 15.0), kBb2PacketAt15FpsBytes);
    Rig rig = makeRig(false, sourceConfig(kPacedFps));
    ASSERT_TRUE(rig.sut->start().ok());
    EXPECT_NEAR(rig.camera->framePeriodS(), 1.0 / kPacedFps, 1e-3);
}

TEST(Bumblebee2Setup, OversizedRoiIsAClearError) {
    Bumblebee2Config config = sourceConfig(kSteppedFps);
    config.widthPx = 1280;
    config.heightPx = 960;
    Rig rig = makeRig(false, config);

    const Status started = rig.sut->start();

    ASSERT_FALSE(started.ok());
    EXPECT_NE(started.error().message.find("sensor board"), std::string::npos)
        << started.error().message;
}

TEST(Bumblebee2Setup, WrongGuidIsAClearError) {
    Bumblebee2Config config = sourceConfig(kSteppedFps);
    config.guid = 0x1234;
    Rig rig = makeRig(false, config);

    const Status started = rig.sut->start();

    ASSERT_FALSE(started.ok());
    EXPECT_NE(started.error().message.find("0x0000000000001234"), std::string::npos)
        << started.error().message;
}

// Issue 19: no camera is not a start-up error; the source waits, saying so.
TEST(Bumblebee2Setup, NoCameraOnTheBusStartsLostAndSaysSo) {
    Rig rig = makeRig(false, sourceConfig(kSteppedFps));
    rig.camera->unplug();

    const Status started = rig.sut->start();

    ASSERT_TRUE(started.ok()) << started.error().message;
    EXPECT_NE(rig.sut->state(), SourceState::kRunning);
    EXPECT_FALSE(rig.sut->fatal());
    EXPECT_NE(rig.sut->stateDetail().find("no camera attached"), std::string::npos)
        << rig.sut->stateDetail();
    EXPECT_NE(rig.sut->stateDetail().find("no Point Grey Bumblebee"), std::string::npos);
    EXPECT_EQ(rig.sut->read(rig.frame, kReadTimeoutNs), FrameStatus::kTimeout);
}

TEST(Bumblebee2Setup, RegisterThatDoesNotReadBackIsAClearError) {
    SimBumblebeeConfig simConfig;
    simConfig.imageOrderWritable = false;  // stays 0 = right-first
    Bumblebee2Config config = sourceConfig(kSteppedFps);
    config.imageOrder = StereoOrder::kLeftFirst;
    Rig rig = makeRig(false, config, simConfig);

    const Status started = rig.sut->start();

    ASSERT_FALSE(started.ok());
    EXPECT_NE(started.error().message.find("0x884 reads back 0 after writing 1"), std::string::npos)
        << started.error().message;
    EXPECT_FALSE(rig.camera->transmitting());
}

TEST(Bumblebee2Setup, MonoModelUsesMono16AndGreyOutput) {
    SimBumblebeeConfig simConfig;
    simConfig.mono = true;
    Rig rig = makeRig(false, sourceConfig(kSteppedFps), simConfig);
    ASSERT_TRUE(rig.sut->start().ok());

    ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);

    std::vector<cv::Mat> channels;
    cv::split(rig.frame.left, channels);
    EXPECT_EQ(cv::norm(channels[0], channels[2], cv::NORM_INF), 0.0);  // grey: B == R
}

TEST(Bumblebee2Setup, CameraWithoutFrameInfoStillDeliversWithHostTimestamps) {
    SimBumblebeeConfig simConfig;
    simConfig.frameInfoPresent = false;
    Rig rig = makeRig(false, sourceConfig(kSteppedFps), simConfig);
    ASSERT_TRUE(rig.sut->start().ok());

    const int64_t before = monotonicNs();
    ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);

    EXPECT_EQ(rig.camera->registerValue(pgr::kFrameInfo) & pgr::kFrameInfoEnableMask, 0U);
    EXPECT_LE(rig.frame.captureMonoNs, monotonicNs());
    EXPECT_GT(rig.frame.captureMonoNs, before - kNsPerS);
}

TEST(Bumblebee2Setup, BandwidthFailureIsRetriedAfterIsoRelease) {
    Rig rig = makeRig(false, sourceConfig(kSteppedFps));
    constexpr int kFailures = 2;
    rig.camera->failBandwidthAllocations(kFailures);

    const Status started = rig.sut->start();

    ASSERT_TRUE(started.ok()) << started.error().message;
    EXPECT_EQ(rig.sut->stats().bandwidthRetries.load(), static_cast<uint64_t>(kFailures));
    EXPECT_GE(rig.camera->isoReleaseCount(), kFailures);
}

TEST(Bumblebee2Setup, PersistentBandwidthFailureIsAClearError) {
    Bumblebee2Config config = sourceConfig(kSteppedFps);
    Rig rig = makeRig(false, config);
    rig.camera->failBandwidthAllocations(config.bandwidthRetries + 1);

    const Status started = rig.sut->start();

    ASSERT_FALSE(started.ok());
    EXPECT_NE(started.error().message.find("iso bandwidth"), std::string::npos)
        << started.error().message;
}

// ---- conversion ---------------------------------------------------------------

struct OrderCase {
    StereoOrder order;
    uint32_t byteOrder;
};

class Bumblebee2Conversion : public ::testing::TestWithParam<OrderCase> {};

TEST_P(Bumblebee2Conversion, DeliveredPairEqualsTheRenderedPair) {
    Bumblebee2Config config = sourceConfig(kSteppedFps);
    config.imageOrder = GetParam().order;
    config.byteOrder = GetParam().byteOrder;
    Rig rig = makeRig(false, config);
    ASSERT_TRUE(rig.sut->start().ok());
    const uchar* leftData = rig.frame.left.data;
    const RenderedScene& truth = renderedScene();

    for (int i = 0; i < kSceneFrames; ++i) {
        ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);
        // The sim serves scene frame (tick % frames); tick i+1 -> frame (i+1) % 2.
        const size_t index = static_cast<size_t>(i + 1) % kSceneFrames;
        const double leftErr = meanAbsDiff(rig.frame.left, truth.left[index]);
        const double rightErr = meanAbsDiff(rig.frame.right, truth.right[index]);
        const double swappedErr = meanAbsDiff(rig.frame.left, truth.right[index]);
        std::printf("conversion %s/%08x frame %d: left %.4f right %.4f (swapped would be %.4f)\n",
                    toString(GetParam().order), GetParam().byteOrder, i, leftErr, rightErr,
                    swappedErr);
        EXPECT_LT(leftErr, kDemosaicToleranceLevels);
        EXPECT_LT(rightErr, kDemosaicToleranceLevels);
        EXPECT_GT(swappedErr, leftErr);
    }
    EXPECT_EQ(rig.frame.left.data, leftData);  // written in place, no reallocation
}

INSTANTIATE_TEST_SUITE_P(
    AllOrders, Bumblebee2Conversion,
    ::testing::Values(OrderCase{StereoOrder::kLeftFirst, pgr::kByteOrderNative},
                      OrderCase{StereoOrder::kRightFirst, pgr::kByteOrderNative},
                      OrderCase{StereoOrder::kLeftFirst, pgr::kByteOrderSwapped},
                      OrderCase{StereoOrder::kRightFirst, pgr::kByteOrderSwapped}));

TEST(Bumblebee2Cost, FullSizeReadTimePrinted) {
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "a timing budget means nothing under a sanitizer";
#endif
    constexpr int kFullWidthPx = 640;
    constexpr int kFullHeightPx = 480;
    constexpr int kFramesTimed = 20;
    SimScene scene;
    cv::Mat noise(kFullHeightPx, kFullWidthPx, CV_8UC1);
    cv::randu(noise, 0, 255);
    scene.leftBayer = {noise};
    scene.rightBayer = {noise.clone()};
    SimBumblebeeConfig simConfig;
    simConfig.paced = false;
    auto camera = SimBumblebee::create(simConfig, scene);
    ASSERT_TRUE(camera.ok());
    Bumblebee2Config config = sourceConfig(kSteppedFps);
    config.widthPx = kFullWidthPx;
    config.heightPx = kFullHeightPx;
    auto sut = Bumblebee2Source::create(std::make_unique<SimBus>(*camera), config);
    ASSERT_TRUE(sut.ok() && (*sut)->start().ok());
    StereoFrame frame;
    frame.allocate(kFullWidthPx, kFullHeightPx);

    const int64_t start = monotonicNs();
    for (int i = 0; i < kFramesTimed; ++i) {
        (*camera)->emitFrames(1);
        ASSERT_EQ((*sut)->read(frame, kStepTimeoutNs), FrameStatus::kOk);
    }
    const double usPerFrame = static_cast<double>(monotonicNs() - start) / kFramesTimed / 1e3;

    std::printf(
        "640x480 read (sim frame build + deinterlace + 2x debayer + metering): %.0f us/frame\n",
        usPerFrame);
    EXPECT_LT(usPerFrame, 1e6 / kSteppedFps);  // far inside one 15 fps period
}

// ---- polarizer sides ------------------------------------------------------------

class Bumblebee2Sides : public ::testing::TestWithParam<bool> {};

TEST_P(Bumblebee2Sides, FramesAreTaggedWithTheReferenceSide) {
    Bumblebee2Config config = sourceConfig(kSteppedFps);
    config.polarizer0degLeft = GetParam();
    Rig rig = makeRig(false, config);
    ASSERT_TRUE(rig.sut->start().ok());

    ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);

    EXPECT_EQ(rig.frame.referenceIsLeft, GetParam());
    EXPECT_EQ(rig.sut->geometry().referenceIsLeft, GetParam());
    // Physical sides do not move with the polarizer mounting.
    EXPECT_LT(meanAbsDiff(rig.frame.left, renderedScene().left[1]), kDemosaicToleranceLevels);
}

INSTANTIATE_TEST_SUITE_P(BothMountings, Bumblebee2Sides, ::testing::Bool());

// ---- gain and shutter ------------------------------------------------------------

TEST(Bumblebee2Exposure, ManualAbsoluteValuesReachTheCameraAndTheImage) {
    Rig rig = makeRig(false, sourceConfig(kSteppedFps));
    ASSERT_TRUE(rig.sut->start().ok());
    ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);
    const double baseLevel = meanLevel(rig.frame.left);
    constexpr float kGainDb = 6.0206F;  // x2
    constexpr float kShutterMs = 2.5F;  // x0.25 of the scene's 10 ms: x0.5 in all
    ExposureSettings settings;
    settings.gain = {FeatureMode::kManual, kGainDb};
    settings.shutter = {FeatureMode::kManual, kShutterMs};

    ASSERT_TRUE(rig.sut->setExposure(settings).ok());
    ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);  // scene frame 0
    ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);  // scene frame 1, as the base

    EXPECT_EQ(rig.camera->featureMode(CameraFeature::kGain), FeatureMode::kManual);
    EXPECT_TRUE(rig.camera->absoluteControl(CameraFeature::kGain));
    EXPECT_NEAR(rig.camera->featureAbsolute(CameraFeature::kGain), kGainDb, 1e-4);
    EXPECT_NEAR(rig.camera->featureAbsolute(CameraFeature::kShutter), kShutterMs / 1000.0F, 1e-6);
    EXPECT_FLOAT_EQ(rig.frame.gainDb, kGainDb);
    EXPECT_FLOAT_EQ(rig.frame.shutterMs, kShutterMs);
    // Brightness halves, without a capture restart.
    EXPECT_NEAR(meanLevel(rig.frame.left) / baseLevel, 0.5, 0.02);
    EXPECT_EQ(rig.camera->openCount(), 1);
}

TEST(Bumblebee2Exposure, ShutterChangeScalesBrightness) {
    Rig rig = makeRig(false, sourceConfig(kSteppedFps));
    ASSERT_TRUE(rig.sut->start().ok());
    rig.camera->emitFrames(1);  // skip to scene frame 0 on the next tick
    ASSERT_EQ(rig.sut->read(rig.frame, kStepTimeoutNs), FrameStatus::kOk);
    ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);
    const double baseLevel = meanLevel(rig.frame.right);
    ExposureSettings settings;
    settings.shutter = {FeatureMode::kManual, 5.0F};

    ASSERT_TRUE(rig.sut->setExposure(settings).ok());
    rig.camera->emitFrames(1);
    ASSERT_EQ(rig.sut->read(rig.frame, kStepTimeoutNs), FrameStatus::kOk);
    ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);  // same scene frame as the base

    EXPECT_NEAR(meanLevel(rig.frame.right) / baseLevel, 0.5, 0.02);
}

TEST(Bumblebee2Exposure, AutoAndOnePushModes) {
    Rig rig = makeRig(false, sourceConfig(kSteppedFps));
    ASSERT_TRUE(rig.sut->start().ok());
    ExposureSettings settings;
    settings.gain = {FeatureMode::kAuto, 0.0F};
    settings.shutter = {FeatureMode::kOnePush, 0.0F};

    ASSERT_TRUE(rig.sut->setExposure(settings).ok());
    ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);  // applied before this frame

    EXPECT_EQ(rig.camera->featureMode(CameraFeature::kGain), FeatureMode::kAuto);
    // One-push converges once, then the camera holds the value in manual.
    EXPECT_EQ(rig.camera->featureMode(CameraFeature::kShutter), FeatureMode::kManual);
    EXPECT_NEAR(rig.frame.shutterMs, 10.0F, 1e-3);
    EXPECT_NEAR(rig.frame.gainDb, 0.0F, 1e-3);  // auto: read back from the camera
}

// A running capture: manual -> auto -> one-push through requestExposure()
// (the reload path), each applied between two frames; the frame counter
// runs on and the camera is never reopened.
TEST(Bumblebee2Exposure, LiveModeChangesTakeEffectWithoutRestart) {
    constexpr float kManualGainDb = 6.0F;
    constexpr float kManualShutterMs = 5.0F;
    constexpr float kSceneShutterMs = 10.0F;  // what the sim's AE / one-push converge to
    constexpr float kSceneGainDb = 0.0F;
    Rig rig = makeRig(false, sourceConfig(kSteppedFps));
    ASSERT_TRUE(rig.sut->start().ok());
    ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);
    uint64_t lastSequence = rig.frame.sequence;
    auto stepExpectingNextFrame = [&] {
        ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);
        EXPECT_EQ(rig.frame.sequence, lastSequence + 1);  // no gap, no restart
        lastSequence = rig.frame.sequence;
    };
    CameraExposure manual = rig.sut->exposure();
    manual.exposure.gain = {FeatureMode::kManual, kManualGainDb};
    manual.exposure.shutter = {FeatureMode::kManual, kManualShutterMs};
    CameraExposure automatic = manual;
    automatic.exposure.gain.mode = FeatureMode::kAuto;
    automatic.exposure.shutter.mode = FeatureMode::kAuto;
    CameraExposure onePush = manual;
    onePush.exposure.gain.mode = FeatureMode::kOnePush;
    onePush.exposure.shutter.mode = FeatureMode::kOnePush;

    ASSERT_TRUE(rig.sut->requestExposure(manual).ok());
    stepExpectingNextFrame();
    EXPECT_EQ(rig.camera->featureMode(CameraFeature::kGain), FeatureMode::kManual);
    EXPECT_NEAR(rig.camera->featureAbsolute(CameraFeature::kShutter), kManualShutterMs / 1000.0F,
                1e-6);
    EXPECT_FLOAT_EQ(rig.frame.gainDb, kManualGainDb);
    EXPECT_FLOAT_EQ(rig.frame.shutterMs, kManualShutterMs);

    ASSERT_TRUE(rig.sut->requestExposure(automatic).ok());
    stepExpectingNextFrame();
    EXPECT_EQ(rig.camera->featureMode(CameraFeature::kGain), FeatureMode::kAuto);
    EXPECT_EQ(rig.camera->featureMode(CameraFeature::kShutter), FeatureMode::kAuto);
    EXPECT_NEAR(rig.frame.shutterMs, kSceneShutterMs, 1e-3);  // read back in ms
    EXPECT_NEAR(rig.frame.gainDb, kSceneGainDb, 1e-3);        // read back in dB

    ASSERT_TRUE(rig.sut->requestExposure(manual).ok());
    stepExpectingNextFrame();
    ASSERT_TRUE(rig.sut->requestExposure(onePush).ok());
    stepExpectingNextFrame();
    EXPECT_EQ(rig.camera->featureMode(CameraFeature::kShutter), FeatureMode::kManual);  // held
    EXPECT_NEAR(rig.frame.shutterMs, kSceneShutterMs, 1e-3);
    EXPECT_NEAR(rig.sut->shutterMsNow(), kSceneShutterMs, 1e-3);
    EXPECT_NEAR(rig.sut->gainDbNow(), kSceneGainDb, 1e-3);

    EXPECT_EQ(rig.camera->openCount(), 1);
    EXPECT_EQ(rig.sut->stats().exposureUpdates.load(), 4U);
    EXPECT_EQ(rig.sut->stats().exposureErrors.load(), 0U);
    EXPECT_EQ(rig.sut->counters().faults.load(), 0U);
}

// Only the newest of several requests posted between two frames is applied.
TEST(Bumblebee2Exposure, NewestRequestWinsBetweenFrames) {
    Rig rig = makeRig(false, sourceConfig(kSteppedFps));
    ASSERT_TRUE(rig.sut->start().ok());
    constexpr float kGainsDb[] = {1.0F, 2.0F, 3.0F};
    for (const float g : kGainsDb) {
        ExposureSettings settings;
        settings.gain = {FeatureMode::kManual, g};
        ASSERT_TRUE(rig.sut->setExposure(settings).ok());
    }

    ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);

    EXPECT_FLOAT_EQ(rig.frame.gainDb, kGainsDb[2]);
    EXPECT_EQ(rig.sut->stats().exposureUpdates.load(), 1U);
}

TEST(Bumblebee2Exposure, SettingsRequestedDuringRecoveryApplyAtReopen) {
    constexpr float kGainDb = 4.0F;
    Rig rig = makeRig(false, sourceConfig(kSteppedFps));
    ASSERT_TRUE(rig.sut->start().ok());
    ExposureSettings settings;
    settings.gain = {FeatureMode::kManual, kGainDb};
    ASSERT_TRUE(rig.sut->setExposure(settings).ok());

    // The capture thread's write fails on the reset camera; the reopen applies the kept settings.
    rig.camera->busReset();
    ASSERT_EQ(stepAndRead(rig), FrameStatus::kSourceFault);
    const int64_t deadline = monotonicNs() + kConditionDeadlineNs;
    while (rig.sut->state() != SourceState::kRunning && monotonicNs() < deadline) {
        (void)rig.sut->read(rig.frame, kReadTimeoutNs);
    }

    ASSERT_EQ(rig.sut->state(), SourceState::kRunning);
    EXPECT_NEAR(rig.camera->featureAbsolute(CameraFeature::kGain), kGainDb, 1e-4);
    ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);
    EXPECT_FLOAT_EQ(rig.frame.gainDb, kGainDb);
}

TEST(Bumblebee2Exposure, OutOfRangeValueIsRejected) {
    Rig rig = makeRig(false, sourceConfig(kSteppedFps));
    ASSERT_TRUE(rig.sut->start().ok());
    ExposureSettings settings;
    settings.gain = {FeatureMode::kManual, 99.0F};

    const Status s = rig.sut->setExposure(settings);

    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.error().message.find("gain"), std::string::npos);
}

// ---- driver-side auto-exposure ----------------------------------------------------

class Bumblebee2AutoExposure : public ::testing::Test {
  protected:
    void SetUp() override {
        // One still scene frame, so only the exposure changes the image.
        scene_.leftBayer = {renderedScene().scene.leftBayer[0]};
        scene_.rightBayer = {renderedScene().scene.rightBayer[0]};
        config_ = sourceConfig(kSteppedFps);
        config_.autoExposure.enabled = true;
        roi_ =
            cv::Rect(kWidthPx / 4, kHeightPx / 2, kWidthPx / 2, kHeightPx / 2);  // default region
        // Target: the metered (left = 0 deg) level at the scene's 10 ms.
        config_.autoExposure.targetLevel = cv::mean(scene_.leftBayer[0](roi_))[0];
        config_.exposure.shutter = {FeatureMode::kManual, kStartShutterMs};
    }

    // Steps frames until the delivered shutter is within 5 % of `wantMs`.
    int framesToConverge(Rig& rig, float wantMs) {
        for (int i = 1; i <= kMaxFrames; ++i) {
            EXPECT_EQ(stepAndRead(rig), FrameStatus::kOk);
            if (std::abs(rig.frame.shutterMs - wantMs) < 0.05F * wantMs) return i;
        }
        return -1;
    }

    static constexpr float kStartShutterMs = 2.5F;  // 4x too dark
    static constexpr int kMaxFrames = 40;
    SimScene scene_;
    Bumblebee2Config config_;
    cv::Rect roi_;
};

TEST_F(Bumblebee2AutoExposure, ConvergesThenFollowsABrightnessStep) {
    Rig rig = makeRig(false, config_, {}, &scene_);
    ASSERT_TRUE(rig.sut->start().ok());

    const int initial = framesToConverge(rig, 10.0F);
    rig.camera->setIllumination(0.5F);  // a cloud: half the light
    const int afterStep = framesToConverge(rig, 20.0F);

    std::printf("AE: 2.5 -> 10 ms in %d frames; light x0.5: 10 -> 20 ms in %d frames\n", initial,
                afterStep);
    ASSERT_GT(initial, 0);
    ASSERT_GT(afterStep, 0);
    EXPECT_FLOAT_EQ(rig.frame.gainDb, 0.0F);  // shutter first
    EXPECT_EQ(rig.camera->featureMode(CameraFeature::kShutter), FeatureMode::kManual);
    EXPECT_EQ(rig.camera->openCount(), 1);  // no restart
}

TEST_F(Bumblebee2AutoExposure, GainTakesOverAtTheShutterLimit) {
    Rig rig = makeRig(false, config_, {}, &scene_);
    ASSERT_TRUE(rig.sut->start().ok());
    rig.camera->setIllumination(0.25F);  // needs 40 ms; the limit is 30 ms

    const int frames = framesToConverge(rig, config_.autoExposure.maxShutterMs);
    for (int i = 0; i < 10; ++i) ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);  // gain settles

    ASSERT_GT(frames, 0);
    const float wantGainDb = 20.0F * std::log10(40.0F / config_.autoExposure.maxShutterMs);
    EXPECT_NEAR(rig.frame.gainDb, wantGainDb, 0.5F);
    EXPECT_NEAR(rig.camera->featureAbsolute(CameraFeature::kGain), rig.frame.gainDb, 1e-4);
}

TEST_F(Bumblebee2AutoExposure, ReportsTheLeftRightBrightnessRatio) {
    config_.autoExposure.enabled = false;
    config_.exposure.shutter = {FeatureMode::kManual, 10.0F};
    Rig rig = makeRig(false, config_, {}, &scene_);
    ASSERT_TRUE(rig.sut->start().ok());

    ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);

    const double want =
        cv::mean(scene_.leftBayer[0](roi_))[0] / cv::mean(scene_.rightBayer[0](roi_))[0];
    EXPECT_NEAR(rig.frame.brightnessRatio, want, 1e-3);
}

// Driver AE switched on by a reload (manual 2.5 ms before), then its
// metered side and limits changed again, all without a reopen.
TEST_F(Bumblebee2AutoExposure, TurnedOnAndRetunedLive) {
    config_.autoExposure.enabled = false;
    Rig rig = makeRig(false, config_, {}, &scene_);
    ASSERT_TRUE(rig.sut->start().ok());
    ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);
    ASSERT_FLOAT_EQ(rig.frame.shutterMs, kStartShutterMs);
    CameraExposure on = rig.sut->exposure();
    on.autoExposure.enabled = true;
    constexpr float kLowerMaxShutterMs = 5.0F;  // the scene needs 10 ms: gain must make up x2

    ASSERT_TRUE(rig.sut->requestExposure(on).ok());
    const int frames = framesToConverge(rig, 10.0F);
    CameraExposure limited = on;
    limited.autoExposure.maxShutterMs = kLowerMaxShutterMs;
    ASSERT_TRUE(rig.sut->requestExposure(limited).ok());
    for (int i = 0; i < kMaxFrames / 2; ++i) ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);

    std::printf("AE switched on live: 2.5 -> 10 ms in %d frames\n", frames);
    ASSERT_GT(frames, 0);
    EXPECT_FLOAT_EQ(rig.frame.shutterMs, kLowerMaxShutterMs);
    EXPECT_NEAR(rig.frame.gainDb, 20.0F * std::log10(10.0F / kLowerMaxShutterMs), 0.5F);
    EXPECT_EQ(rig.camera->openCount(), 1);
}

TEST_F(Bumblebee2AutoExposure, LimitsOutsideTheCameraRangeAreRejected) {
    Rig rig = makeRig(false, config_, {}, &scene_);
    ASSERT_TRUE(rig.sut->start().ok());
    CameraExposure bad = rig.sut->exposure();
    bad.autoExposure.maxShutterMs = 500.0F;  // the sim's shutter ends at 66.7 ms

    const Status s = rig.sut->requestExposure(bad);

    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.error().message.find("outside the camera's range"), std::string::npos)
        << s.error().message;
    EXPECT_EQ(rig.sut->exposure().autoExposure.maxShutterMs, config_.autoExposure.maxShutterMs);
}

// ---- drops, corruption (stepped: exact counts) ------------------------------------

TEST(Bumblebee2Frames, DmaOverflowShowsAsCounterGap) {
    Bumblebee2Config config = sourceConfig(kSteppedFps);
    config.dmaBuffers = 2;
    Rig rig = makeRig(false, config);
    ASSERT_TRUE(rig.sut->start().ok());
    ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);
    const uint64_t firstSequence = rig.frame.sequence;

    rig.camera->emitFrames(3);  // ring of 2: the third is lost on the camera side
    ASSERT_EQ(rig.sut->read(rig.frame, kStepTimeoutNs), FrameStatus::kOk);
    ASSERT_EQ(rig.sut->read(rig.frame, kStepTimeoutNs), FrameStatus::kOk);
    rig.camera->emitFrames(1);
    ASSERT_EQ(rig.sut->read(rig.frame, kStepTimeoutNs), FrameStatus::kOk);

    EXPECT_EQ(rig.sut->counters().skipped.load(), 1U);
    EXPECT_EQ(rig.frame.sequence, firstSequence + 4);
}

TEST(Bumblebee2Frames, CorruptShortAndStuckFramesAreCountedNotDelivered) {
    Rig rig = makeRig(false, sourceConfig(kSteppedFps));
    ASSERT_TRUE(rig.sut->start().ok());
    ASSERT_EQ(stepAndRead(rig), FrameStatus::kOk);

    rig.camera->corruptFrames(1);
    EXPECT_EQ(stepAndRead(rig), FrameStatus::kSourceFault);
    rig.camera->shortFrames(1);
    EXPECT_EQ(stepAndRead(rig), FrameStatus::kSourceFault);
    rig.camera->stickCounter(2);
    EXPECT_EQ(stepAndRead(rig), FrameStatus::kSourceFault);
    EXPECT_EQ(stepAndRead(rig), FrameStatus::kSourceFault);
    EXPECT_EQ(stepAndRead(rig), FrameStatus::kOk);

    EXPECT_EQ(rig.sut->stats().shortFrames.load(), 1U);
    EXPECT_EQ(rig.sut->stats().corrupt.load(), 3U);
    EXPECT_EQ(rig.sut->counters().faults.load(), 4U);
    EXPECT_EQ(rig.sut->stats().recoveries.load(), 0U);
    EXPECT_EQ(rig.sut->state(), SourceState::kRunning);
}

// ---- faults with recovery (paced) --------------------------------------------------

class Bumblebee2Recovery : public ::testing::Test {
  protected:
    void SetUp() override {
        rig_ = makeRig(true, sourceConfig(kPacedFps));
        ASSERT_TRUE(rig_.sut->start().ok());
        ASSERT_TRUE(readUntil(rig_, [](FrameStatus st) { return st == FrameStatus::kOk; }));
    }

    // Injects, then reads until a frame arrives with the source running
    // again after at least one recovery. Returns the elapsed time.
    int64_t injectAndRecover(const std::function<void()>& inject, uint64_t minRecoveries = 1) {
        const int64_t start = monotonicNs();
        inject();
        const bool recovered = readUntil(rig_, [this, minRecoveries](FrameStatus st) {
            return deliveredWhileRunning(rig_, st) &&
                   rig_.sut->stats().recoveries.load() >= minRecoveries;
        });
        EXPECT_TRUE(recovered);
        return monotonicNs() - start;
    }

    Rig rig_;
};

TEST_F(Bumblebee2Recovery, StampsFollowTheCameraClock) {
    constexpr int kFrames = 8;
    const auto periodNs = static_cast<int64_t>(1e9 / kPacedFps);
    constexpr double kStampToleranceNs = 0.1e6;
    int periodic = 0;
    uint64_t lastSequence = rig_.frame.sequence;
    int64_t lastStamp = rig_.frame.captureMonoNs;
    for (int i = 0; i < kFrames; ++i) {
        ASSERT_TRUE(readUntil(rig_, [](FrameStatus st) { return st == FrameStatus::kOk; }));
        const auto frames = static_cast<int64_t>(rig_.frame.sequence - lastSequence);
        const auto dt = static_cast<double>(rig_.frame.captureMonoNs - lastStamp);
        if (std::abs(dt - static_cast<double>(frames * periodNs)) < kStampToleranceNs) ++periodic;
        lastSequence = rig_.frame.sequence;
        lastStamp = rig_.frame.captureMonoNs;
    }
    // Host jitter does not enter the stamps (a host late by > 2 periods re-anchors).
    EXPECT_GE(periodic, kFrames - 2);
    EXPECT_LE(rig_.frame.captureMonoNs, monotonicNs());
}

TEST_F(Bumblebee2Recovery, BusReset) {
    const int64_t elapsed = injectAndRecover([this] { rig_.camera->busReset(); });

    printRecovery("bus reset", elapsed);
    EXPECT_EQ(rig_.camera->openCount(), 2);
    EXPECT_GE(rig_.camera->isoReleaseCount(), 1);
}

TEST_F(Bumblebee2Recovery, DequeueTimeout) {
    constexpr int kStallFrames = 20;  // 333 ms at 60 fps, > lost_after_ms
    const int64_t elapsed = injectAndRecover([this] { rig_.camera->stall(kStallFrames); });

    printRecovery("dequeue timeout", elapsed);
    EXPECT_GT(rig_.sut->counters().timeouts.load(), 0U);
}

TEST_F(Bumblebee2Recovery, UnplugAndReplug) {
    const int64_t start = monotonicNs();
    rig_.camera->unplug();
    ASSERT_TRUE(readUntil(
        rig_, [this](FrameStatus) { return rig_.sut->state() == SourceState::kRecovering; }));
    // Several failed reopen attempts while unplugged, then the camera returns.
    constexpr int64_t kUnpluggedNs = 200 * kNsPerMs;
    ASSERT_TRUE(readUntil(rig_, [this, start](FrameStatus st) {
        EXPECT_NE(st, FrameStatus::kOk);
        return monotonicNs() - start > kUnpluggedNs;
    }));
    EXPECT_EQ(rig_.sut->state(), SourceState::kRecovering);
    const int64_t replugAt = monotonicNs();
    rig_.camera->replug();
    ASSERT_TRUE(
        readUntil(rig_, [this](FrameStatus st) { return deliveredWhileRunning(rig_, st); }));
    const int64_t end = monotonicNs();

    printRecovery("replug (after unplug)", end - replugAt);
    printRecovery("unplug+replug total", end - start);
    EXPECT_EQ(rig_.sut->stats().recoveries.load(), 1U);
    EXPECT_EQ(rig_.camera->openCount(), 2);
}

TEST_F(Bumblebee2Recovery, BandwidthFailureDuringRecovery) {
    const int64_t elapsed = injectAndRecover([this] {
        rig_.camera->failBandwidthAllocations(2);
        rig_.camera->busReset();
    });

    printRecovery("bus reset + 2x bandwidth", elapsed);
    EXPECT_GE(rig_.sut->stats().bandwidthRetries.load(), 2U);
}

TEST_F(Bumblebee2Recovery, StuckCounterBeyondLimitReopens) {
    constexpr int kStuckFrames = 12;  // > max_consecutive_faults (5)
    const int64_t elapsed = injectAndRecover([this] { rig_.camera->stickCounter(kStuckFrames); });

    printRecovery("stuck frame counter", elapsed);
    EXPECT_GE(rig_.sut->stats().corrupt.load(), 5U);
}

TEST_F(Bumblebee2Recovery, CorruptAndShortFramesDoNotReopen) {
    constexpr uint64_t kBadFrames = 2;  // < max_consecutive_faults: dropped, no reopen
    auto measure = [this](const char* fault, const std::function<void()>& inject,
                          const std::atomic<uint64_t>& counter) {
        const uint64_t before = counter.load();
        const int64_t start = monotonicNs();
        inject();
        bool allSeen = false;
        ASSERT_TRUE(readUntil(rig_, [&](FrameStatus st) {
            allSeen = allSeen || counter.load() >= before + kBadFrames;
            return allSeen && st == FrameStatus::kOk;
        }));
        printRecovery(fault, monotonicNs() - start);
    };

    measure(
        "corrupt frames (2)", [this] { rig_.camera->corruptFrames(kBadFrames); },
        rig_.sut->stats().corrupt);
    measure(
        "short frames (2)", [this] { rig_.camera->shortFrames(kBadFrames); },
        rig_.sut->stats().shortFrames);

    EXPECT_EQ(rig_.sut->stats().recoveries.load(), 0U);
    EXPECT_EQ(rig_.camera->openCount(), 1);
}

TEST_F(Bumblebee2Recovery, TooLongRecoveryIsFatal) {
    rig_.camera->unplug();

    const int64_t start = monotonicNs();
    ASSERT_TRUE(readUntil(rig_, [this](FrameStatus) { return rig_.sut->fatal(); }));
    const int64_t elapsed = monotonicNs() - start;

    std::printf("FATAL after %.1f ms unplugged (recovery_timeout_ms 3000)\n",
                static_cast<double>(elapsed) / static_cast<double>(kNsPerMs));
    EXPECT_EQ(rig_.sut->read(rig_.frame, kReadTimeoutNs), FrameStatus::kSourceFault);
    EXPECT_GT(elapsed, 2 * kNsPerS);
}

}  // namespace
}  // namespace canopy::drivers
