// What an operator does to a running canopyd (issue 19): SIGTERM at once
// after start, SIGUSR2, a reload that adds service keys, a state dir whose
// report cannot be written. Real canopyd processes, a real NOTIFY_SOCKET,
// Cyclone DDS on loopback, the fixture's replay sequence.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "canopy/test/dds_domains.h"
#include "process_harness.h"

namespace canopy::test {
namespace {

constexpr int64_t kSecondNs = 1'000'000'000;
constexpr int64_t kReadyTimeoutNs = 30 * kSecondNs;
constexpr int64_t kExitTimeoutNs = 30 * kSecondNs;

class OperatorSignals : public ::testing::Test {
  protected:
    void SetUp() override { useLoopbackDds(); }

    void start(uint32_t domain, const std::string& extra = "") {
        configPath_ = dir_.path() / "canopyd.toml";
        writeFile(configPath_, replayDaemonConfig(stateDir(), domain, extra));
        notify_ = std::make_unique<NotifyListener>(dir_.path() / "notify.sock");
        ASSERT_TRUE(notify_->bound());
        daemon_ = std::make_unique<ChildProcess>(
            std::vector<std::string>{binPath("canopyd"), "--config", configPath_.string()},
            std::map<std::string, std::string>{{"NOTIFY_SOCKET", notify_->path().string()}},
            dir_.path() / "canopyd.log");
        ASSERT_TRUE(daemon_->spawned());
    }
    std::filesystem::path stateDir() const { return dir_.path() / "state"; }
    int reportsIn(const std::string& suffix) const {
        int n = 0;
        if (!std::filesystem::exists(stateDir())) return n;
        for (const auto& e : std::filesystem::directory_iterator(stateDir())) {
            const std::string name = e.path().filename().string();
            n += name.size() >= suffix.size() &&
                 name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
        }
        return n;
    }

    TempDir dir_;
    std::filesystem::path configPath_;
    std::unique_ptr<NotifyListener> notify_;
    std::unique_ptr<ChildProcess> daemon_;
};

// True once the process blocks SIGTERM (/proc/<pid>/status SigBlk).
bool blocksSigterm(pid_t pid) {
    std::ifstream status("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(status, line)) {
        if (line.rfind("SigBlk:", 0) != 0) continue;
        const unsigned long long mask = std::stoull(line.substr(7), nullptr, 16);
        return (mask >> (SIGTERM - 1)) & 1ULL;
    }
    return false;
}

TEST_F(OperatorSignals, SigtermAtOnceAfterStartDrainsAndWritesTheReport) {
    start(canopy::test::domain::kOperatorSigterm);
    // The launcher blocks the signals within microseconds of exec, long
    // before the daemon's ~160 libraries are loaded (~100 ms): SIGTERM then.
    // (Before the process's first instruction no program can catch it.)
    const int64_t until = steadyNowNs() + kReadyTimeoutNs;
    while (!blocksSigterm(daemon_->pid()) && steadyNowNs() < until) usleep(50);
    const std::string exe =
        std::filesystem::read_symlink("/proc/" + std::to_string(daemon_->pid()) + "/exe")
            .filename()
            .string();
    daemon_->signal(SIGTERM);
    std::printf("SIGTERM sent while %s was running\n", exe.c_str());
    EXPECT_FALSE(notify_->waitFor("READY=1", 0).has_value()) << "sent too late to test start-up";
    EXPECT_EQ(daemon_->waitExit(kExitTimeoutNs), 0) << daemon_->log();
    EXPECT_TRUE(std::filesystem::exists(stateDir() / "deadline-report-latest.json"))
        << daemon_->log();
    EXPECT_NE(daemon_->log().find("stopping: draining"), std::string::npos) << daemon_->log();
}

TEST_F(OperatorSignals, SigusrTwoIsLoggedAndIgnored) {
    start(canopy::test::domain::kOperatorSigusr2);
    const auto ready = notify_->waitFor("READY=1", kReadyTimeoutNs);
    ASSERT_TRUE(ready) << daemon_->log();
    daemon_->signal(SIGUSR2);
    // Still supervising afterwards: a later status line arrives.
    ASSERT_TRUE(notify_->waitFor("STATUS=fps=", 10 * kSecondNs, *ready + 1)) << daemon_->log();
    const auto status = notify_->messages().size();
    EXPECT_TRUE(notify_->waitFor("STATUS=fps=", 10 * kSecondNs, status)) << daemon_->log();
    EXPECT_TRUE(daemon_->running());
    daemon_->signal(SIGTERM);
    EXPECT_EQ(daemon_->waitExit(kExitTimeoutNs), 0) << daemon_->log();
    EXPECT_NE(daemon_->log().find("signal 12 (User defined signal 2) has no use in canopyd"),
              std::string::npos)
        << daemon_->log();
}

TEST_F(OperatorSignals, AReloadAddingRunDurationAppliesIt) {
    start(canopy::test::domain::kOperatorReloadRunDuration);
    ASSERT_TRUE(notify_->waitFor("READY=1", kReadyTimeoutNs)) << daemon_->log();
    // The same file with run_duration_s added to [service]: a live key.
    std::string config = replayDaemonConfig(stateDir(), 83);
    config.insert(config.find("[service]\n") + std::string("[service]\n").size(),
                  "run_duration_s = 1.0\n");
    writeFile(configPath_, config);
    daemon_->signal(SIGHUP);
    // Measured from start, 1 s has long passed: the daemon stops by itself.
    EXPECT_EQ(daemon_->waitExit(10 * kSecondNs), 0) << daemon_->log();
    EXPECT_NE(daemon_->log().find("reload: applied"), std::string::npos) << daemon_->log();
}

TEST_F(OperatorSignals, AReloadChangingARestartKeyIsRejectedAndStaysInStatus) {
    start(canopy::test::domain::kOperatorReloadRestartKey);
    const auto ready = notify_->waitFor("READY=1", kReadyTimeoutNs);
    ASSERT_TRUE(ready) << daemon_->log();
    std::string config = replayDaemonConfig(stateDir(), 84);
    config.insert(config.find("[service]\n") + std::string("[service]\n").size(),
                  "capture_timeout_ms = 300\n");
    writeFile(configPath_, config);
    daemon_->signal(SIGHUP);
    const auto rejected = notify_->waitFor("reload rejected", 10 * kSecondNs, *ready);
    ASSERT_TRUE(rejected) << daemon_->log();
    // Later status lines keep saying so.
    const auto later = notify_->waitFor("STATUS=fps=", 10 * kSecondNs, *rejected + 1);
    ASSERT_TRUE(later) << daemon_->log();
    EXPECT_NE(notify_->messages()[*later].text.find(
                  "last_reload=rejected: these keys changed and need a restart: "
                  "service.capture_timeout_ms"),
              std::string::npos)
        << notify_->messages()[*later].text;
    daemon_->signal(SIGTERM);
    EXPECT_EQ(daemon_->waitExit(kExitTimeoutNs), 0) << daemon_->log();
}

TEST_F(OperatorSignals, AReportThatCannotBeWrittenShowsWithErrnoAndLeavesNoTempFile) {
    start(canopy::test::domain::kOperatorReportUnwritable);
    const auto ready = notify_->waitFor("READY=1", kReadyTimeoutNs);
    ASSERT_TRUE(ready) << daemon_->log();
    // `latest` cannot be replaced: a directory stands in its place.
    std::filesystem::create_directories(stateDir() / "deadline-report-latest.json");
    daemon_->signal(SIGUSR1);
    const auto failed = notify_->waitFor("REPORT_WRITE_FAILED=1", 10 * kSecondNs, *ready);
    ASSERT_TRUE(failed) << daemon_->log();
    EXPECT_NE(notify_->messages()[*failed].text.find("Is a directory"), std::string::npos)
        << notify_->messages()[*failed].text;
    EXPECT_EQ(reportsIn(".tmp"), 0);
    daemon_->signal(SIGTERM);
    // The exit report is lost too: a failure, not a clean stop.
    EXPECT_EQ(daemon_->waitExit(kExitTimeoutNs), 1) << daemon_->log();
    EXPECT_EQ(reportsIn(".tmp"), 0);
}

}  // namespace
}  // namespace canopy::test
