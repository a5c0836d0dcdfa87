// Issue 19: the camera path at full speed, and no camera at start.
//
// Packet size: the driver picks the largest Format7 packet the camera and
// the S400 cycle allow (shortest transfer), FRAME_RATE keeps the configured
// rate, and a bandwidth shortfall steps the packet down. The simulated
// camera queues each frame exposure + transfer after its exposure starts,
// so at 640x480 RAW16 the capture stage is ~19 ms, not a whole 66.7 ms
// period (printed as LATENCY lines). No camera at start: the source starts
// lost, says so, is not fatal, and picks the camera up when it appears.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <functional>
#include <vector>

#include "canopy/common/clock.h"
#include "canopy/drivers/bumblebee2_source.h"
#include "canopy/drivers/pgr_registers.h"
#include "canopy/drivers/sim_bumblebee.h"

namespace canopy::drivers {
namespace {

constexpr int kFullWidthPx = 640;
constexpr int kFullHeightPx = 480;
constexpr int kSmallWidthPx = 160;
constexpr int kSmallHeightPx = 120;
constexpr double kFps = 15.0;
constexpr double kFastFps = 60.0;
constexpr uint32_t kPacketUnitBytes = 4;
constexpr uint32_t kPeriodPacketAt15FpsBytes = 1152;  // 640*480*2*15/8000
constexpr double kTransferAtS400MaxMs = 18.75;        // 614400 B / (4096 B * 8000 /s)
constexpr double kMsPerNs = 1e-6;
constexpr int64_t kReadTimeoutNs = 200 * kNsPerMs;
constexpr int64_t kConditionDeadlineNs = 5 * kNsPerS;
// Host scheduling on a shared 2-core machine (and sanitizers) on top of the model.
constexpr double kLatencyToleranceMs = 15.0;
constexpr double kPacingToleranceMs = 8.0;
constexpr int kFramesTimed = 10;

double toMs(int64_t ns) {
    return static_cast<double>(ns) * kMsPerNs;
}

SimScene flatScene(int widthPx, int heightPx) {
    constexpr int kGreyLevel = 100;
    SimScene scene;
    scene.leftBayer = {cv::Mat(heightPx, widthPx, CV_8UC1, cv::Scalar(kGreyLevel))};
    scene.rightBayer = {cv::Mat(heightPx, widthPx, CV_8UC1, cv::Scalar(kGreyLevel))};
    return scene;
}

Bumblebee2Config sourceConfig(int widthPx, int heightPx, double fps) {
    Bumblebee2Config c;
    c.widthPx = widthPx;
    c.heightPx = heightPx;
    c.fps = fps;
    c.lostAfterMs = 500;
    c.backoffInitialMs = 10;
    c.backoffMaxMs = 100;
    c.recoveryTimeoutMs = 3000;
    return c;
}

struct Rig {
    std::shared_ptr<SimBumblebee> camera;
    SimBus* bus = nullptr;  // owned by sut
    std::unique_ptr<Bumblebee2Source> sut;
    StereoFrame frame;
};

Rig makeRig(const Bumblebee2Config& config, SimBumblebeeConfig simConfig,
            int absentEnumerations = 0) {
    Rig rig;
    auto camera = SimBumblebee::create(simConfig, flatScene(config.widthPx, config.heightPx));
    EXPECT_TRUE(camera.ok()) << (camera.ok() ? "" : camera.error().message);
    rig.camera = camera.value();
    auto bus = std::make_unique<SimBus>(rig.camera, absentEnumerations);
    rig.bus = bus.get();
    auto source = Bumblebee2Source::create(std::move(bus), config);
    EXPECT_TRUE(source.ok());
    rig.sut = std::move(source.value());
    rig.frame.allocate(config.widthPx, config.heightPx);
    return rig;
}

SimBumblebeeConfig stepped() {
    SimBumblebeeConfig c;
    c.paced = false;
    return c;
}

bool readUntil(Rig& rig, const std::function<bool(FrameStatus)>& done) {
    const int64_t deadline = monotonicNs() + kConditionDeadlineNs;
    while (monotonicNs() < deadline) {
        if (done(rig.sut->read(rig.frame, kReadTimeoutNs))) return true;
    }
    return false;
}

// ---- packet size ------------------------------------------------------------

TEST(Bumblebee2Packets, PlanTakesTheLargestPacketTheBusAllows) {
    const Format7PacketLimits camera{kPacketUnitBytes, 2 * pgr::kS400MaxIsoBytesPerCycle, true};

    auto sut = planFormat7Packets(camera, kFullWidthPx, kFullHeightPx, kFps);

    ASSERT_TRUE(sut.ok()) << sut.error().message;
    EXPECT_EQ(sut->maxBytes, pgr::kS400MaxIsoBytesPerCycle);  // capped by the S400 cycle
    EXPECT_EQ(sut->minBytes, kPeriodPacketAt15FpsBytes);
}

TEST(Bumblebee2Packets, PlanTakesTheCameraMaximumInWholeUnits) {
    constexpr uint32_t kUnitBytes = 8;
    constexpr uint32_t kCameraMaxBytes = 3004;  // not a whole number of 8 B units
    const Format7PacketLimits camera{kUnitBytes, kCameraMaxBytes, true};

    auto sut = planFormat7Packets(camera, kFullWidthPx, kFullHeightPx, kFps);

    ASSERT_TRUE(sut.ok());
    EXPECT_EQ(sut->maxBytes, kCameraMaxBytes / kUnitBytes * kUnitBytes);
    EXPECT_EQ(sut->maxBytes % kUnitBytes, 0U);
}

TEST(Bumblebee2Packets, WithoutFrameRateControlThePeriodPacketKeepsTheRate) {
    const Format7PacketLimits camera{kPacketUnitBytes, pgr::kS400MaxIsoBytesPerCycle, false};

    auto sut = planFormat7Packets(camera, kFullWidthPx, kFullHeightPx, kFps);

    ASSERT_TRUE(sut.ok());
    EXPECT_EQ(sut->maxBytes, kPeriodPacketAt15FpsBytes);
}

TEST(Bumblebee2Packets, RateTheBusCannotCarryIsAClearError) {
    constexpr double kTooFastFps = 100.0;  // 7680 B per packet
    const Format7PacketLimits camera{kPacketUnitBytes, pgr::kS400MaxIsoBytesPerCycle, true};

    auto sut = planFormat7Packets(camera, kFullWidthPx, kFullHeightPx, kTooFastFps);

    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find("at most 4096 B"), std::string::npos) << sut.error().message;
}

TEST(Bumblebee2Packets, FallbackStepsDownToThePeriodPacket) {
    const Format7PacketPlan plan{kPacketUnitBytes, pgr::kS400MaxIsoBytesPerCycle,
                                 kPeriodPacketAt15FpsBytes, true};
    constexpr int kRetries = 3;

    uint32_t previous = fallbackPacketBytes(plan, 0, kRetries);
    EXPECT_EQ(previous, plan.maxBytes);
    for (int retry = 1; retry <= kRetries; ++retry) {
        const uint32_t sut = fallbackPacketBytes(plan, retry, kRetries);
        EXPECT_LT(sut, previous);
        EXPECT_EQ(sut % kPacketUnitBytes, 0U);
        previous = sut;
    }
    EXPECT_EQ(previous, plan.minBytes);
}

TEST(Bumblebee2Packets, TransferTimeFollowsPacketSize) {
    EXPECT_NEAR(toMs(format7TransferNs(kFullWidthPx, kFullHeightPx, pgr::kS400MaxIsoBytesPerCycle)),
                kTransferAtS400MaxMs, 1e-3);
    EXPECT_NEAR(toMs(format7TransferNs(kFullWidthPx, kFullHeightPx, kPeriodPacketAt15FpsBytes)),
                1000.0 / kFps, 1e-3);
}

TEST(Bumblebee2Packets, SourceUsesTheMaximumPacketAndHoldsTheFrameRate) {
    Rig rig = makeRig(sourceConfig(kFullWidthPx, kFullHeightPx, kFps), stepped());

    const Status started = rig.sut->start();

    ASSERT_TRUE(started.ok()) << started.error().message;
    EXPECT_EQ(rig.camera->packetBytes(), pgr::kS400MaxIsoBytesPerCycle);
    EXPECT_EQ(rig.sut->counters().packetBytes.load(), pgr::kS400MaxIsoBytesPerCycle);
    EXPECT_NEAR(toMs(rig.sut->counters().transferNs.load()), kTransferAtS400MaxMs, 1e-3);
    EXPECT_FLOAT_EQ(rig.camera->frameRateHz(), static_cast<float>(kFps));
    EXPECT_NEAR(rig.camera->framePeriodS(), 1.0 / kFps, 1e-6);
    EXPECT_NEAR(rig.camera->transferS() * 1000.0, kTransferAtS400MaxMs, 1e-3);
    std::printf("PACKET %u B, transfer %.2f ms per 640x480 stereo frame (period %.1f ms)\n",
                rig.sut->counters().packetBytes.load(), toMs(rig.sut->counters().transferNs.load()),
                1000.0 / kFps);
}

TEST(Bumblebee2Packets, BandwidthShortfallFallsBackToSmallerPackets) {
    constexpr uint32_t kFreeBytesPerCycle = 2500;  // another device holds the rest
    SimBumblebeeConfig simConfig = stepped();
    simConfig.isoFreeBytesPerCycle = kFreeBytesPerCycle;
    const Bumblebee2Config config = sourceConfig(kFullWidthPx, kFullHeightPx, kFps);
    Rig rig = makeRig(config, simConfig);

    const Status started = rig.sut->start();

    ASSERT_TRUE(started.ok()) << started.error().message;
    const uint32_t packet = rig.sut->counters().packetBytes.load();
    EXPECT_LE(packet, kFreeBytesPerCycle);
    EXPECT_GT(packet, kPeriodPacketAt15FpsBytes);  // still shorter than a period
    EXPECT_EQ(rig.camera->packetBytes(), packet);
    EXPECT_GE(rig.sut->stats().bandwidthRetries.load(), 1U);
    EXPECT_EQ(rig.sut->counters().transferNs.load(),
              format7TransferNs(kFullWidthPx, kFullHeightPx, packet));
    rig.camera->emitFrames(1);
    EXPECT_EQ(rig.sut->read(rig.frame, kReadTimeoutNs), FrameStatus::kOk);
}

// ---- capture latency --------------------------------------------------------

double median(std::vector<double> values) {
    std::sort(values.begin(), values.end());
    return values[values.size() / 2];
}

// Medians of kFramesTimed frames: robust to a late wake-up on a shared machine.
TEST(Bumblebee2Latency, SimCaptureLatencyIsExposurePlusTransferNotAPeriod) {
    Rig rig = makeRig(sourceConfig(kFullWidthPx, kFullHeightPx, kFps), SimBumblebeeConfig{});
    ASSERT_TRUE(rig.sut->start().ok());
    const double periodMs = 1000.0 / kFps;
    const double shutterMs =
        static_cast<double>(rig.camera->featureAbsolute(CameraFeature::kShutter)) * 1000.0;
    const double modelMs = shutterMs + kTransferAtS400MaxMs;

    std::vector<double> exposureToDeliveryMs;
    std::vector<double> stampToDeliveryMs;
    int64_t firstDeliveryNs = 0;
    int64_t lastDeliveryNs = 0;
    for (int timed = 0; timed < kFramesTimed; ++timed) {
        ASSERT_TRUE(readUntil(rig, [](FrameStatus st) { return st == FrameStatus::kOk; }));
        const int64_t deliveredNs = monotonicNs();
        const SimFrameTiming timing = rig.camera->lastFrameTiming();
        // Only frames read before the next was queued pair with their timing.
        if (timing.frames == rig.sut->counters().delivered.load()) {
            exposureToDeliveryMs.push_back(toMs(deliveredNs - timing.exposureStartNs));
        }
        stampToDeliveryMs.push_back(toMs(deliveredNs - rig.frame.captureMonoNs));
        if (timed == 0) firstDeliveryNs = deliveredNs;
        lastDeliveryNs = deliveredNs;
    }
    ASSERT_FALSE(exposureToDeliveryMs.empty());
    const double exposureMs = median(exposureToDeliveryMs);
    const double stampMs = median(stampToDeliveryMs);
    const double spacingMs = toMs(lastDeliveryNs - firstDeliveryNs) / (kFramesTimed - 1);

    std::printf(
        "LATENCY 640x480 %.0f fps: exposure start -> delivered %.1f ms median (model %.2f = "
        "shutter %.1f + transfer %.2f), captureMono -> delivered %.1f ms median, spacing %.1f ms "
        "(was: transfer = period %.1f ms)\n",
        kFps, exposureMs, modelMs, shutterMs, kTransferAtS400MaxMs, stampMs, spacingMs, periodMs);
    EXPECT_GE(exposureMs, modelMs - 1.0);
    EXPECT_LT(exposureMs, modelMs + kLatencyToleranceMs);
    EXPECT_LT(stampMs, kTransferAtS400MaxMs + kLatencyToleranceMs);
    EXPECT_LT(stampMs, periodMs / 2);
    EXPECT_NEAR(spacingMs, periodMs, kPacingToleranceMs);  // pacing stays at the configured fps
}

// ---- no camera at start -----------------------------------------------------

TEST(Bumblebee2NoCamera, WaitsWithoutTimingOutThenPicksTheCameraUp) {
    constexpr int kAbsentEnumerations = 8;  // 10+20+40+80+100+100+100 ms of back-off
    Bumblebee2Config config = sourceConfig(kSmallWidthPx, kSmallHeightPx, kFastFps);
    config.recoveryTimeoutMs = 200;  // shorter than the wait: must not count before a first open
    Rig rig = makeRig(config, SimBumblebeeConfig{}, kAbsentEnumerations);

    const Status started = rig.sut->start();

    ASSERT_TRUE(started.ok()) << started.error().message;
    EXPECT_NE(rig.sut->state(), SourceState::kRunning);
    EXPECT_NE(rig.sut->stateDetail().find("no camera attached"), std::string::npos)
        << rig.sut->stateDetail();
    const int64_t startNs = monotonicNs();
    ASSERT_TRUE(readUntil(rig, [](FrameStatus st) { return st == FrameStatus::kOk; }));
    const int64_t waitedNs = monotonicNs() - startNs;
    std::printf(
        "NO CAMERA for %d enumerations: first frame after %.1f ms (recovery_timeout_ms "
        "%lld not counted)\n",
        kAbsentEnumerations, toMs(waitedNs), static_cast<long long>(config.recoveryTimeoutMs));
    EXPECT_FALSE(rig.sut->fatal());
    EXPECT_EQ(rig.sut->state(), SourceState::kRunning);
    EXPECT_TRUE(rig.sut->stateDetail().empty()) << rig.sut->stateDetail();
    EXPECT_GT(rig.bus->enumerations(), kAbsentEnumerations);
    EXPECT_GT(waitedNs, config.recoveryTimeoutMs * kNsPerMs);
    EXPECT_EQ(rig.camera->openCount(), 1);
    for (int i = 0; i < 3; ++i) {
        EXPECT_TRUE(readUntil(rig, [](FrameStatus st) { return st == FrameStatus::kOk; }));
    }
}

TEST(Bumblebee2NoCamera, CameraLostAfterAFirstOpenStillTimesOut) {
    Bumblebee2Config config = sourceConfig(kSmallWidthPx, kSmallHeightPx, kFastFps);
    config.lostAfterMs = 50;
    config.recoveryTimeoutMs = 200;
    Rig rig = makeRig(config, SimBumblebeeConfig{}, 2);
    ASSERT_TRUE(rig.sut->start().ok());
    ASSERT_TRUE(readUntil(rig, [](FrameStatus st) { return st == FrameStatus::kOk; }));

    rig.camera->unplug();

    EXPECT_TRUE(readUntil(rig, [&rig](FrameStatus) { return rig.sut->fatal(); }));
    EXPECT_NE(rig.sut->stateDetail().find("no camera attached"), std::string::npos)
        << rig.sut->stateDetail();
}

}  // namespace
}  // namespace canopy::drivers
