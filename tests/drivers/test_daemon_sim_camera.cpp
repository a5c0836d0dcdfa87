// canopyd on the simulated Bumblebee2 (source.kind = "sim") as a real child
// process with a real NOTIFY_SOCKET: a fault schedule (bus reset, unplug and
// replug, stall, stuck counter) runs while the daemon publishes; STATUS must
// report the camera lost and then running again, and the daemon must stay
// supervised and exit 0 at the end of its run. Recovery times seen through
// STATUS are printed.
#include <gtest/gtest.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <functional>

#include "../firmware_service/process_harness.h"
#include "canopy/sim/sim_sequence.h"
#include "canopy/test/dds_domains.h"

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
    const std::string& extraCamera = "", double runS = 4.5) {
    return R"([service]
lock_memory = false
run_duration_s = )" +
           std::to_string(runS) +
           R"(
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
domain_id = )" +
           std::to_string(canopy::test::domain::kDaemonSimCamera) +
           R"(
[threads.capture]
policy = "other"
[threads.perception]
policy = "other"
[threads.publish]
policy = "other"
)";
}

// The number after `key` in a STATUS line ("fps=12.5 ..."), -1 if absent.
double statusNumber(const std::string& text, const std::string& key) {
    const size_t at = text.find(key);
    return at == std::string::npos ? -1.0 : std::atof(text.c_str() + at + key.size());
}

// Index of the first message after `from` for which `accept` holds.
std::optional<size_t> waitForMessage(NotifyListener& notify,
                                     const std::function<bool(const std::string&)>& accept,
                                     size_t from) {
    const int64_t until = steadyNowNs() + kEventTimeoutNs;
    for (size_t i = from; steadyNowNs() < until;) {
        const auto& m = notify.messages();
        for (; i < m.size(); ++i) {
            if (accept(m[i].text)) return i;
        }
        notify.pump(10);
    }
    return std::nullopt;
}

// A STATUS line after `from` showing published frames (fps > 0; a 50 ms
// status period on a loaded machine may see none in one interval).
std::optional<size_t> waitForFrames(NotifyListener& notify, size_t from,
                                    const std::string& alsoNeeded = "") {
    return waitForMessage(
        notify,
        [&](const std::string& text) {
            return statusNumber(text, "STATUS=fps=") > 0.0 &&
                   text.find(alsoNeeded) != std::string::npos;
        },
        from);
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
    // The supervisor logs each loss and recovery: bus reset, unplug, stall
    // and stuck counter each reopened the camera once.
    const std::string log = daemon.log();
    const std::string marker = "lost -> running in ";
    int recoveries = 0;
    for (size_t at = log.find(marker); at != std::string::npos; at = log.find(marker, at + 1)) {
        std::printf("daemon: recovery %d: lost -> running %d ms\n", ++recoveries,
                    std::atoi(log.c_str() + at + marker.size()));
    }
    EXPECT_GE(recoveries, 4) << log;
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

// SIGHUP with a new manual gain: applied to the running camera (no reopen),
// frames keep flowing, STATUS and health report the new gain. A change to a
// restart-only camera key is still refused, naming it.
TEST(DaemonSimCamera, ReloadAppliesANewGainWithoutRestartingCapture) {
    useLoopbackDds();
    TempDir tmp;
    writeRawSequence(tmp.path() / "seq");
    const auto configFile = tmp.path() / "canopyd.toml";
    constexpr double kRunS = 20.0;  // ended by SIGTERM once the checks are done
    writeFile(configFile, daemonConfig(tmp.path(), "", "gain_db = 1.0\n", kRunS));
    NotifyListener notify(tmp.path() / "notify.sock");
    ASSERT_TRUE(notify.bound());
    ChildProcess daemon({binPath("canopyd"), "--config", configFile.string()},
                        {{"NOTIFY_SOCKET", notify.path().string()}}, tmp.path() / "canopyd.log");
    ASSERT_TRUE(daemon.spawned());
    ASSERT_TRUE(notify.waitFor("READY=1", kReadyTimeoutNs)) << daemon.log();
    const auto before = notify.waitFor("gain=1.00dB", kEventTimeoutNs);
    ASSERT_TRUE(before) << daemon.log();

    writeFile(configFile, daemonConfig(tmp.path(), "", "gain_db = 7.5\n", kRunS));
    daemon.signal(SIGHUP);
    const auto after = notify.waitFor("gain=7.50dB", kEventTimeoutNs, *before);
    ASSERT_TRUE(after) << daemon.log();
    // Frames keep flowing at the new gain: later STATUS lines still count
    // published frames, no fault, the camera never left "running".
    const auto later = waitForFrames(notify, *after + 1, "gain=7.50dB");
    ASSERT_TRUE(later) << daemon.log();
    const std::string& line = notify.messages()[*later].text;
    EXPECT_NE(line.find("faults=0 source=running"), std::string::npos) << line;
    for (size_t i = *before; i <= *later; ++i) {
        EXPECT_EQ(notify.messages()[i].text.find("source=recovering"), std::string::npos);
    }
    EXPECT_NE(daemon.log().find("reload: camera exposure handed to the capture thread"),
              std::string::npos)
        << daemon.log();

    writeFile(configFile, daemonConfig(tmp.path(), "", "gain_db = 7.5\ndma_buffers = 6\n", kRunS));
    daemon.signal(SIGHUP);
    const auto refused = notify.waitFor("reload rejected", kEventTimeoutNs, *later);
    ASSERT_TRUE(refused) << daemon.log();
    EXPECT_NE(notify.messages()[*refused].text.find("source.camera"), std::string::npos)
        << notify.messages()[*refused].text;
    EXPECT_TRUE(notify.waitFor("gain=7.50dB", kEventTimeoutNs, *refused));

    daemon.signal(SIGTERM);
    EXPECT_TRUE(notify.waitFor("STOPPING=1", kExitTimeoutNs, *refused));
    EXPECT_EQ(daemon.waitExit(kEventTimeoutNs), 0) << daemon.log();
}

// The faults the first test does not inject: corrupt and short frames
// (counted, dropped, no reopen) and iso bandwidth allocation failures during
// a recovery (iso release and retry). The daemon keeps publishing, keeps
// pinging the watchdog and exits 0.
TEST(DaemonSimCamera, SurvivesCorruptShortFramesAndBandwidthFailures) {
    useLoopbackDds();
    TempDir tmp;
    writeRawSequence(tmp.path() / "seq");
    const auto configFile = tmp.path() / "canopyd.toml";
    writeFile(configFile,
              daemonConfig(tmp.path(), "corrupt:3@0.5,short:3@1.0,bandwidth:2@1.5,bus-reset@1.5",
                           "", 4.0));
    NotifyListener notify(tmp.path() / "notify.sock");
    ASSERT_TRUE(notify.bound());
    constexpr const char* kWatchdogUs = "400000";  // pings every 200 ms
    ChildProcess daemon({binPath("canopyd"), "--config", configFile.string()},
                        {{"NOTIFY_SOCKET", notify.path().string()}, {"WATCHDOG_USEC", kWatchdogUs}},
                        tmp.path() / "canopyd.log");
    ASSERT_TRUE(daemon.spawned());
    ASSERT_TRUE(notify.waitFor("READY=1", kReadyTimeoutNs)) << daemon.log();

    // 3 corrupt + 3 short frames + 1 bus reset at least.
    constexpr int kMinFaults = 7;
    std::optional<size_t> faulted;
    const int64_t until = steadyNowNs() + kEventTimeoutNs;
    while (!faulted && steadyNowNs() < until) {
        const auto& m = notify.messages();
        for (size_t i = 0; i < m.size() && !faulted; ++i) {
            if (statusNumber(m[i].text, "faults=") >= kMinFaults) faulted = i;
        }
        notify.pump(10);
    }
    ASSERT_TRUE(faulted) << daemon.log();
    const auto running = notify.waitFor("source=running", kEventTimeoutNs, *faulted);
    ASSERT_TRUE(running) << daemon.log();
    EXPECT_TRUE(waitForFrames(notify, *running, "source=running")) << daemon.log();
    EXPECT_TRUE(notify.waitFor("WATCHDOG=1", kEventTimeoutNs, *running)) << "watchdog stopped";

    EXPECT_TRUE(notify.waitFor("STOPPING=1", kExitTimeoutNs, *running));
    EXPECT_EQ(daemon.waitExit(kEventTimeoutNs), 0) << daemon.log();
}

}  // namespace
}  // namespace canopy::test
