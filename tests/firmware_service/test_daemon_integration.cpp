// canopyd end to end as systemd would run it: a real NOTIFY_SOCKET with
// WATCHDOG_USEC, a real Cyclone DDS subscriber on loopback, signals.
// The replay sequence is rendered by canopy-sim in a CTest fixture
// (CANOPY_TEST_SEQ).
#include <gtest/gtest.h>

#include "canopy/dds/publisher.h"
#include "canopy/dds/subscriber.h"
#include "canopy/test/dds_domains.h"
#include "process_harness.h"

namespace canopy::test {
namespace {

constexpr int64_t kSecondNs = 1'000'000'000;
constexpr int64_t kWatchdogUs = 1'000'000;  // WatchdogSec=1s -> check and ping every 0.25 s
// canopyd checks progress (and pings) 4 times per WatchdogSec (kChecksPerWatchdog,
// systemd_notifier.cpp; docs/daemon.md).
constexpr int64_t kChecksPerWatchdog = 4;
constexpr int64_t kPingNs = kWatchdogUs * 1000 / kChecksPerWatchdog;
constexpr int64_t kReadyTimeoutNs = 30 * kSecondNs;
constexpr int64_t kExitTimeoutNs = 30 * kSecondNs;

class DaemonTest : public ::testing::Test {
  protected:
    void SetUp() override { useLoopbackDds(); }

    // `extraArgs` follow --config on canopyd's command line.
    void startDaemon(uint32_t domain, const std::string& extraConfig = "",
                     const std::vector<std::string>& extraArgs = {}) {
        domain_ = domain;
        configPath_ = dir_.path() / "canopyd.toml";
        writeFile(configPath_, replayDaemonConfig(dir_.path() / "state", domain, extraConfig));
        std::vector<std::string> argv{binPath("canopyd"), "--config", configPath_.string()};
        argv.insert(argv.end(), extraArgs.begin(), extraArgs.end());
        notify_ = std::make_unique<NotifyListener>(dir_.path() / "notify.sock");
        ASSERT_TRUE(notify_->bound());
        daemon_ = std::make_unique<ChildProcess>(
            argv,
            std::map<std::string, std::string>{{"NOTIFY_SOCKET", notify_->path().string()},
                                               {"WATCHDOG_USEC", std::to_string(kWatchdogUs)}},
            dir_.path() / "canopyd.log");
        ASSERT_TRUE(daemon_->spawned());
    }

    std::unique_ptr<dds::Subscriber> subscribe(uint32_t domain) {
        dds::SubscriberConfig cfg;
        cfg.domainId = domain;
        auto sub = dds::Subscriber::create(cfg);
        EXPECT_TRUE(sub.ok()) << (sub.ok() ? "" : sub.error().message);
        return sub.ok() ? std::move(sub.value()) : nullptr;
    }

    // Takes maps for `durationNs`; returns their sequence numbers.
    static std::vector<uint64_t> collectMaps(dds::Subscriber& sub, int64_t durationNs) {
        std::vector<uint64_t> seqs;
        dds::ReceivedMap map;
        const int64_t until = steadyNowNs() + durationNs;
        while (steadyNowNs() < until) {
            if (!sub.waitForData(until - steadyNowNs(), dds::WaitFor::kMap)) continue;
            while (sub.takeMap(map)) seqs.push_back(map.header.sequence);
        }
        return seqs;
    }

    TempDir dir_;
    uint32_t domain_ = 0;
    std::filesystem::path configPath_;
    std::unique_ptr<NotifyListener> notify_;
    std::unique_ptr<ChildProcess> daemon_;
};

TEST_F(DaemonTest, LifecycleReadyStatusWatchdogReloadAndDrain) {
    constexpr uint32_t kDomain = canopy::test::domain::kDaemonLifecycle;
    auto sub = subscribe(kDomain);
    ASSERT_TRUE(sub);
    startDaemon(kDomain);
    const auto ready = notify_->waitFor("READY=1", kReadyTimeoutNs);
    ASSERT_TRUE(ready.has_value()) << daemon_->log();

    // Maps arrive, in order.
    const auto seqs = collectMaps(*sub, 3 * kSecondNs);
    ASSERT_GE(seqs.size(), 5u) << daemon_->log();
    EXPECT_TRUE(std::is_sorted(seqs.begin(), seqs.end()));
    EXPECT_EQ(std::adjacent_find(seqs.begin(), seqs.end()), seqs.end());  // no duplicates

    // STATUS= carries fps, p99, misses and drops; pings are regular.
    ASSERT_TRUE(notify_->waitFor("STATUS=fps=", 2 * kSecondNs, *ready));
    notify_->pump(0);
    const auto pings = notify_->timesOf("WATCHDOG=1", *ready);
    ASSERT_GE(pings.size(), 4u) << daemon_->log();
    for (size_t i = 1; i < pings.size(); ++i) {
        EXPECT_LT(pings[i] - pings[i - 1], 2 * kPingNs) << "ping gap at " << i;
    }
    const std::string status = notify_->messages()[*notify_->waitFor("STATUS=fps=", 0)].text;
    EXPECT_NE(status.find("e2e_p99="), std::string::npos) << status;
    EXPECT_NE(status.find("misses="), std::string::npos) << status;
    EXPECT_NE(status.find("drops="), std::string::npos) << status;

    // SIGHUP with a bad config: rejected, the old one keeps running.
    const std::string good = readFile(configPath_);
    writeFile(configPath_, good + "[perception.disparity]\nnum_disparities = 33\n");
    size_t mark = notify_->messages().size();
    daemon_->signal(SIGHUP);
    const auto reloading = notify_->waitFor("RELOADING=1", 5 * kSecondNs, mark);
    ASSERT_TRUE(reloading) << daemon_->log();
    ASSERT_TRUE(notify_->waitFor("reload rejected", 5 * kSecondNs, *reloading)) << daemon_->log();
    ASSERT_TRUE(notify_->waitFor("READY=1", 5 * kSecondNs, *reloading));
    EXPECT_TRUE(daemon_->running());
    EXPECT_NE(daemon_->log().find("canopyd.toml:"), std::string::npos);  // names file and line
    EXPECT_GE(collectMaps(*sub, kSecondNs).size(), 3u) << "maps stopped after a rejected reload";

    // SIGHUP with a good (changed) config: applied.
    writeFile(configPath_, good + "[perception.ground]\nmax_height_above_ground_m = 0.2\n");
    mark = notify_->messages().size();
    daemon_->signal(SIGHUP);
    const auto reloading2 = notify_->waitFor("RELOADING=1", 5 * kSecondNs, mark);
    ASSERT_TRUE(reloading2);
    ASSERT_TRUE(notify_->waitFor("READY=1", 5 * kSecondNs, *reloading2));
    EXPECT_NE(daemon_->log().find("reload: applied"), std::string::npos) << daemon_->log();
    EXPECT_GE(collectMaps(*sub, kSecondNs).size(), 3u) << "maps stopped after a reload";

    // SIGUSR1: a report now, while running.
    const auto stateDir = dir_.path() / "state";
    daemon_->signal(SIGUSR1);
    const int64_t reportBy = steadyNowNs() + 10 * kSecondNs;
    while (!std::filesystem::exists(stateDir / "deadline-report-latest.json") &&
           steadyNowNs() < reportBy) {
        notify_->pump(20);
    }
    ASSERT_TRUE(std::filesystem::exists(stateDir / "deadline-report-latest.json"));
    EXPECT_NE(readFile(stateDir / "deadline-report-latest.json").find("\"reason\": \"sigusr1\""),
              std::string::npos);
    EXPECT_TRUE(daemon_->running());

    // SIGTERM: STOPPING=1, clean exit, report written.
    mark = notify_->messages().size();
    daemon_->signal(SIGTERM);
    ASSERT_TRUE(notify_->waitFor("STOPPING=1", 10 * kSecondNs, mark));
    EXPECT_EQ(daemon_->waitExit(kExitTimeoutNs), 0) << daemon_->log();
    const auto report = dir_.path() / "state" / "deadline-report-latest.json";
    ASSERT_TRUE(std::filesystem::exists(report)) << daemon_->log();
    const std::string json = readFile(report);
    EXPECT_NE(json.find("\"schema\": \"canopy-deadline-report/1\""), std::string::npos);
    EXPECT_NE(json.find("\"reason\": \"exit\""), std::string::npos);
    EXPECT_NE(json.find("\"applied\": 1"), std::string::npos) << json.substr(0, 2000);
    EXPECT_NE(json.find("\"rejected\": 1"), std::string::npos);
}

TEST_F(DaemonTest, StalledPerceptionWithholdsWatchdogUntilItRecovers) {
    constexpr uint32_t kDomain = canopy::test::domain::kDaemonStall;
    constexpr int kStallFrame = 20;
    constexpr int64_t kStallMs = 2500;
    auto sub = subscribe(kDomain);
    ASSERT_TRUE(sub);
    startDaemon(kDomain,
                "[test]\nstall_frame = " + std::to_string(kStallFrame) +
                    "\nstall_ms = " + std::to_string(kStallMs) + "\n",
                {kAllowTestKeysFlag});
    const auto ready = notify_->waitFor("READY=1", kReadyTimeoutNs);
    ASSERT_TRUE(ready) << daemon_->log();
    // Frame 20 comes late on a loaded machine under the sanitizers: allow a minute.
    // (The stall hits the first frame perception processes at or after it.)
    const auto stalled = notify_->waitFor("STALLED stage=perception", 60 * kSecondNs, *ready);
    ASSERT_TRUE(stalled) << daemon_->log();
    // After the stall the pings come back.
    const auto resumed = notify_->waitFor("WATCHDOG=1", 10 * kSecondNs, *stalled);
    ASSERT_TRUE(resumed) << daemon_->log();
    notify_->pump(0);
    const auto pings = notify_->timesOf("WATCHDOG=1", *ready);
    // Find the longest ping gap: it must cover the stall, and the last ping
    // before it came no later than one ping interval after the stall began
    // (gap > stall - one interval). Pings resume at the first check after
    // the stall: within one interval, plus the stalled frame's own work and
    // a loaded machine's scheduling (allowed: one watchdog period in all).
    int64_t longestGap = 0;
    for (size_t i = 1; i < pings.size(); ++i)
        longestGap = std::max(longestGap, pings[i] - pings[i - 1]);
    const int64_t stallNs = kStallMs * 1'000'000;
    EXPECT_GE(longestGap, stallNs - kPingNs) << "pings continued during the stall";
    EXPECT_LE(longestGap, stallNs + kWatchdogUs * 1000) << "pings resumed late";
    // Before the stall, pings were regular (none withheld for no reason).
    ASSERT_GE(pings.size(), 3u);
    EXPECT_LT(pings[1] - pings[0], 2 * kPingNs);
    // The stalled frame (the first one processed at or after frame 20: a
    // loaded machine may drop frame 20 itself) is reported on the
    // deadline-miss topic, with the stall in its lateness.
    dds::ReceivedDeadlineMiss miss;
    bool sawStall = false;
    const int64_t missBy = steadyNowNs() + 10 * kSecondNs;
    while (!sawStall && steadyNowNs() < missBy) {
        if (!sub->waitForData(missBy - steadyNowNs(), dds::WaitFor::kDeadlineMiss)) continue;
        while (!sawStall && sub->takeDeadlineMiss(miss)) {
            sawStall = miss.frameSequence >= static_cast<uint64_t>(kStallFrame) &&
                       miss.latenessNs >= stallNs - kSecondNs;
        }
    }
    ASSERT_TRUE(sawStall) << daemon_->log();
    EXPECT_LE(miss.frameSequence, static_cast<uint64_t>(kStallFrame) + 15)
        << "stalled far too late";
    EXPECT_GE(miss.endToEndNs, stallNs);
    // The stall stands for a stalled first perception stage: blamed there,
    // with its time in that part of the breakdown.
    EXPECT_EQ(miss.stage, "rectify");
    EXPECT_GE(miss.stageNs[canopy::stageIndex(canopy::Stage::kRectify)], stallNs);
    EXPECT_GT(miss.deadlineNs, 0);
    daemon_->signal(SIGTERM);
    EXPECT_EQ(daemon_->waitExit(kExitTimeoutNs), 0) << daemon_->log();
}

// A writer standing in for a second canopyd with the default sensor_id
// (0, as the test daemon's): its health stays in its cache (TRANSIENT_LOCAL).
std::unique_ptr<dds::Publisher> otherDaemonWithSensorZero(uint32_t domain) {
    dds::DdsConfig config;
    config.domainId = domain;
    auto created = dds::Publisher::create(config);
    EXPECT_TRUE(created.ok()) << (created.ok() ? "" : created.error().message);
    if (!created.ok()) return nullptr;
    EXPECT_TRUE(created.value()->publishHealth(Health{}));
    return std::move(created.value());
}

TEST_F(DaemonTest, AnotherWriterWithItsSensorIdIsLoggedAndReportedInStatusAndHealth) {
    constexpr uint32_t kDomain = canopy::test::domain::kDuplicateSensor;
    auto other = otherDaemonWithSensorZero(kDomain);
    ASSERT_TRUE(other);
    startDaemon(kDomain);
    const auto ready = notify_->waitFor("READY=1", kReadyTimeoutNs);
    ASSERT_TRUE(ready) << daemon_->log();
    EXPECT_TRUE(notify_->waitFor("DUPLICATE_SENSOR_ID=0 writers=1", 10 * kSecondNs, *ready))
        << daemon_->log();
    EXPECT_NE(daemon_->log().find("sensor_id 0 is also published on domain"), std::string::npos)
        << daemon_->log();
    // The daemon's own health says so (the stand-in's says 0).
    auto sub = subscribe(kDomain);
    ASSERT_TRUE(sub);
    bool reported = false;
    dds::ReceivedHealth health;
    const int64_t until = steadyNowNs() + 10 * kSecondNs;
    while (!reported && steadyNowNs() < until) {
        if (!sub->waitForData(until - steadyNowNs(), dds::WaitFor::kHealth)) continue;
        while (sub->takeHealth(health)) reported |= health.health.duplicateWriters == 1;
    }
    EXPECT_TRUE(reported);
    daemon_->signal(SIGTERM);
    EXPECT_EQ(daemon_->waitExit(kExitTimeoutNs), 0) << daemon_->log();
}

TEST_F(DaemonTest, RefuseDuplicateSensorExitsAtStartNamingTheOtherWriter) {
    constexpr uint32_t kDomain = canopy::test::domain::kDuplicateSensorRefused;
    auto other = otherDaemonWithSensorZero(kDomain);
    ASSERT_TRUE(other);
    configPath_ = dir_.path() / "refuse.toml";
    std::string config = replayDaemonConfig(dir_.path() / "state", kDomain);
    const std::string table = "[dds]\n";
    config.replace(config.find(table), table.size(), table + "refuse_duplicate_sensor = true\n");
    writeFile(configPath_, config);
    ChildProcess sut({binPath("canopyd"), "--config", configPath_.string()}, {},
                     dir_.path() / "refuse.log");
    EXPECT_EQ(sut.waitExit(kExitTimeoutNs), 1) << sut.log();
    EXPECT_NE(sut.log().find("refusing to start (dds.refuse_duplicate_sensor)"), std::string::npos)
        << sut.log();
    EXPECT_NE(sut.log().find("GUID "), std::string::npos) << sut.log();
}

TEST_F(DaemonTest, BadConfigAtStartExitsNonZeroNamingTheKey) {
    constexpr uint32_t kDomain = canopy::test::domain::kDaemonBadConfig;
    startDaemon(kDomain, "[servce]\nbogus_key = 1\n");
    EXPECT_EQ(daemon_->waitExit(kExitTimeoutNs), 1);
    EXPECT_NE(daemon_->log().find("unknown key"), std::string::npos) << daemon_->log();
    EXPECT_EQ(notify_->waitFor("READY=1", kSecondNs / 10), std::nullopt);
}

TEST_F(DaemonTest, MissingSequenceFailsStartUpWithItsPath) {
    configPath_ = dir_.path() / "missing.toml";
    writeFile(configPath_,
              "[source.replay]\npath = \"/nonexistent/seq\"\n[service]\nlock_memory = false\n");
    ChildProcess sut({binPath("canopyd"), "--config", configPath_.string()}, {},
                     dir_.path() / "missing.log");
    EXPECT_EQ(sut.waitExit(kExitTimeoutNs), 1);
    EXPECT_NE(sut.log().find("/nonexistent/seq/sequence.yaml"), std::string::npos) << sut.log();
}

}  // namespace
}  // namespace canopy::test
