// canopyd on the simulated Bumblebee2 (source.kind = "sim") as a real child
// process with a real NOTIFY_SOCKET: a fault schedule (bus reset, unplug and
// replug, stall, stuck counter) runs while the daemon publishes; STATUS must
// report the camera lost and then running again, and the daemon must stay
// supervised and exit 0 at the end of its run. Recovery times seen through
// STATUS are printed.
#include <gtest/gtest.h>

#include <cstdio>

#include "../firmware_service/process_harness.h"
#include "canopy/sim/sim_sequence.h"

namespace canopy::test {
namespace {

constexpr int kWidthPx = 96;
constexpr int kHeightPx = 64;
constexpr int64_t kReadyTimeoutNs = 20'000'000'000;
constexpr int64_t kEventTimeoutNs = 10'000'000'000;
constexpr int64_t kExitTimeoutNs = 30'000'000'000;

void writeRawSequence(const std::filesystem::path& dir) {
    sim::SimConfig config;
    config.preset = "simple";
    config.seed = 9;
    config.widthPx = kWidthPx;
    config.heightPx = kHeightPx;
    auto renderer = sim::Renderer::create(config);
    ASSERT_TRUE(renderer.ok());
    sim::RawOutputOptions raw;
    raw.enabled = true;
    ASSERT_TRUE(sim::writeSimSequence(*renderer, 2, dir, raw).ok());
}

std::string daemonConfig(const std::filesystem::path& dir) {
    return R"([service]
lock_memory = false
run_duration_s = 4.5
status_interval_ms = 50
capture_timeout_ms = 50
state_dir = ")" + (dir / "state").string() + R"("
[camera]
image_width = )" + std::to_string(kWidthPx) + "\nimage_height = " + std::to_string(kHeightPx) + R"(
[source]
kind = "sim"
[source.camera]
sim_path = "seq"
fps = 30.0
lost_after_ms = 200
backoff_initial_ms = 10
backoff_max_ms = 100
sim_faults = "bus-reset@0.8,unplug@1.6,replug@2.0,stall:12@2.8,stuck:8@3.6"
[perception.disparity]
num_disparities = 16
block_size_px = 5
[dds]
domain_id = 71
[threads.capture]
policy = "other"
[threads.perception]
policy = "other"
[threads.publish]
policy = "other"
)";
}

TEST(DaemonSimCamera, SurvivesCameraFaultsAndReportsThemInStatus) {
    useLoopbackDds();
    TempDir tmp;
    writeRawSequence(tmp.path() / "seq");
    const auto configFile = tmp.path() / "canopyd.toml";
    writeFile(configFile, daemonConfig(tmp.path()));
    NotifyListener notify(tmp.path() / "notify.sock");
    ASSERT_TRUE(notify.bound());
    ChildProcess daemon({binPath("canopyd"), "--config", configFile.string()},
                        {{"NOTIFY_SOCKET", notify.path().string()}}, tmp.path() / "canopyd.log");
    ASSERT_TRUE(daemon.spawned());

    ASSERT_TRUE(notify.waitFor("READY=1", kReadyTimeoutNs)) << daemon.log();
    size_t from = 0;
    for (int fault = 0; fault < 4; ++fault) {  // bus reset, unplug, stall, stuck counter
        const auto lost = notify.waitFor("source=lost", kEventTimeoutNs, from);
        const auto recovering = lost ? lost : notify.waitFor("source=recovering", kEventTimeoutNs, from);
        ASSERT_TRUE(recovering) << "fault " << fault << " not reported\n" << daemon.log();
        const auto running = notify.waitFor("source=running", kEventTimeoutNs, *recovering);
        ASSERT_TRUE(running) << "no recovery from fault " << fault << "\n" << daemon.log();
        const double ms = static_cast<double>(notify.messages()[*running].atNs -
                                              notify.messages()[*recovering].atNs) / 1e6;
        std::printf("daemon fault %d: STATUS lost/recovering -> running in %.0f ms (50 ms STATUS cadence)\n",
                    fault, ms);
        from = *running + 1;
    }

    EXPECT_EQ(daemon.waitExit(kExitTimeoutNs), 0) << daemon.log();
    EXPECT_TRUE(notify.waitFor("STOPPING=1", kEventTimeoutNs, from));
}

}  // namespace
}  // namespace canopy::test
