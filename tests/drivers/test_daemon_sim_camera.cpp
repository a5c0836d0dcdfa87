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

std::string daemonConfig(
    const std::filesystem::path& dir,
    const std::string& faults = "bus-reset@0.8,unplug@1.6,replug@2.0,stall:12@2.8,stuck:8@3.6",
    const std::string& extraCamera = "") {
    return R"([service]
lock_memory = false
run_duration_s = 4.5
status_interval_ms = 50
capture_timeout_ms = 50
state_dir = ")" +
           (dir / "state").string() + R"("
[camera]
image_width = )" +
           std::to_string(kWidthPx) + "\nimage_height = " + std::to_string(kHeightPx) + R"(
[source]
kind = "sim"
[source.camera]
sim_path = "seq"
fps = 30.0
lost_after_ms = 200
backoff_initial_ms = 10
backoff_max_ms = 100
sim_faults = ")" +
           faults + "\"\n" + extraCamera + R"(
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

// Index of the first message after `from` containing any of `needles`.
std::optional<size_t> waitForAny(NotifyListener& notify, const std::vector<std::string>& needles,
                                 size_t from) {
    const int64_t until = steadyNowNs() + kEventTimeoutNs;
    while (steadyNowNs() < until) {
        const auto& m = notify.messages();
        for (size_t i = from; i < m.size(); ++i) {
            for (const auto& n : needles) {
                if (m[i].text.find(n) != std::string::npos) return i;
            }
        }
        notify.pump(10);
    }
    return std::nullopt;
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
    // The unplug lasts 400 ms: STATUS (50 ms cadence) shows the camera
    // recovering, then running again. Bus reset, stall and stuck counter
    // recover faster than the STATUS cadence and show in the fault count.
    const auto down = waitForAny(notify, {"source=lost", "source=recovering"}, 0);
    ASSERT_TRUE(down) << "unplug not reported\n" << daemon.log();
    const auto running = notify.waitFor("source=running", kEventTimeoutNs, *down);
    ASSERT_TRUE(running) << "no recovery after replug\n" << daemon.log();
    std::printf(
        "daemon: STATUS camera down for %.0f ms around the 400 ms unplug\n",
        static_cast<double>(notify.messages()[*running].atNs - notify.messages()[*down].atNs) /
            1e6);
    // bus reset 1 + unplug 1 + stall 1 + stuck counter (5 bad frames + 1 loss).
    constexpr int kMinFaults = 9;
    const auto faulted = waitForAny(
        notify,
        {"faults=" + std::to_string(kMinFaults), "faults=" + std::to_string(kMinFaults + 1),
         "faults=" + std::to_string(kMinFaults + 2), "faults=" + std::to_string(kMinFaults + 3)},
        *running);
    EXPECT_TRUE(faulted) << daemon.log();
    const size_t from = faulted.value_or(*running);
    EXPECT_TRUE(notify.waitFor("source=running", kEventTimeoutNs, from));

    // Read the socket up to the end of the run: an unread datagram queue
    // would block the daemon's sd_notify.
    EXPECT_TRUE(notify.waitFor("STOPPING=1", kExitTimeoutNs, from));
    EXPECT_EQ(daemon.waitExit(kEventTimeoutNs), 0) << daemon.log();
}

// A camera that never comes back: the driver's recovery gives up after
// recovery_timeout_ms and canopyd exits 1, so systemd restarts it.
TEST(DaemonSimCamera, ExitsNonZeroWhenRecoveryTimesOut) {
    useLoopbackDds();
    TempDir tmp;
    writeRawSequence(tmp.path() / "seq");
    const auto configFile = tmp.path() / "canopyd.toml";
    writeFile(configFile, daemonConfig(tmp.path(), "unplug@0.5", "recovery_timeout_ms = 600\n"));
    NotifyListener notify(tmp.path() / "notify.sock");
    ASSERT_TRUE(notify.bound());
    ChildProcess daemon({binPath("canopyd"), "--config", configFile.string()},
                        {{"NOTIFY_SOCKET", notify.path().string()}}, tmp.path() / "canopyd.log");
    ASSERT_TRUE(daemon.spawned());
    ASSERT_TRUE(notify.waitFor("READY=1", kReadyTimeoutNs)) << daemon.log();
    ASSERT_TRUE(notify.waitFor("FATAL: camera lost", kEventTimeoutNs)) << daemon.log();
    EXPECT_TRUE(notify.waitFor("STOPPING=1", kEventTimeoutNs));
    EXPECT_EQ(daemon.waitExit(kEventTimeoutNs), 1) << daemon.log();
    EXPECT_NE(daemon.log().find("recovery failed for too long"), std::string::npos) << daemon.log();
}

}  // namespace
}  // namespace canopy::test
