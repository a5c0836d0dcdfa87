// The watchdog margin as systemd enforces it (issue 19). canopyd runs with a
// real NOTIFY_SOCKET and WATCHDOG_USEC; the test plays systemd's watchdog:
// armed at READY=1, re-armed at each WATCHDOG=1, it fires once the time
// since the last arming exceeds WatchdogSec. The verdict comes from the
// datagrams' arrival times, up to the moment the test stops watching.
// A perception stall ([test] stall_ms) just inside the promised margin must
// not be killed, and one past WatchdogSec must be (docs/daemon.md).
// The replay sequence is rendered by canopy-sim in a CTest fixture.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "canopy/test/dds_domains.h"
#include "process_harness.h"

namespace canopy::test {
namespace {

constexpr int64_t kNsPerMs = 1'000'000;
constexpr int64_t kSecondNs = 1000 * kNsPerMs;
constexpr int64_t kWatchdogNs = 2 * kSecondNs;  // WatchdogSec=2s, as the shipped unit
// The promise under test (docs/daemon.md): progress is checked, and pinged,
// every WatchdogSec / 4.
constexpr int64_t kCheckNs = kWatchdogNs / 4;
// The longest a healthy thread goes between beats: an idle wait, at most
// 100 ms (engineConfigFrom), or one frame's work.
constexpr int64_t kBeatGranularityNs = 100 * kNsPerMs;
constexpr int64_t kMarginNs = 200 * kNsPerMs;
// W - I - g - margin = 1.2 s: must recover (pings at most W - I apart).
constexpr int64_t kShortStallNs = kWatchdogNs - kCheckNs - kBeatGranularityNs - kMarginNs;
// W + I + margin = 2.7 s: must be killed with a whole interval to spare
// (pings at least W + I apart). Between W and W + I the gap can be W plus
// only the supervisor's microseconds of lateness, too close to judge.
constexpr int64_t kLongStallNs = kWatchdogNs + kCheckNs + kMarginNs;
constexpr int kStallFrame = 20;
constexpr int64_t kReadyTimeoutNs = 30 * kSecondNs;
// Frame 20 comes late on a loaded machine under the sanitizers.
constexpr int64_t kStallSeenTimeoutNs = 60 * kSecondNs;
constexpr int64_t kExitTimeoutNs = 30 * kSecondNs;

// systemd's watchdog over one watch: armed at `armedNs` (READY=1), re-armed
// by each ping; `endNs` (when the watch stopped) closes the last interval.
struct WatchdogVerdict {
    int64_t longestGapNs = 0;
    bool killed = false;
};

WatchdogVerdict judgeAsSystemd(int64_t armedNs, const std::vector<int64_t>& pingsNs,
                               int64_t endNs) {
    WatchdogVerdict verdict;
    int64_t armedAtNs = armedNs;
    for (const int64_t pingNs : pingsNs) {
        verdict.longestGapNs = std::max(verdict.longestGapNs, pingNs - armedAtNs);
        armedAtNs = pingNs;
    }
    verdict.longestGapNs = std::max(verdict.longestGapNs, endNs - armedAtNs);
    verdict.killed = verdict.longestGapNs > kWatchdogNs;
    return verdict;
}

class WatchdogTest : public ::testing::Test {
  protected:
    void SetUp() override { useLoopbackDds(); }

    // Runs canopyd with one perception stall of `stallNs` and watches it as
    // systemd would: from READY=1 until one watchdog period after the pings
    // came back (nobody kills it here, so they do). Then stops it.
    void watchStall(uint32_t domain, int64_t stallNs, WatchdogVerdict& verdict) {
        const auto configPath = dir_.path() / "canopyd.toml";
        writeFile(configPath, replayDaemonConfig(
                                  dir_.path() / "state", domain,
                                  "[test]\nstall_frame = " + std::to_string(kStallFrame) +
                                      "\nstall_ms = " + std::to_string(stallNs / kNsPerMs) + "\n"));
        NotifyListener notify(dir_.path() / "notify.sock");
        ASSERT_TRUE(notify.bound());
        ChildProcess sut({binPath("canopyd"), "--config", configPath.string(), kAllowTestKeysFlag},
                         {{"NOTIFY_SOCKET", notify.path().string()},
                          {"WATCHDOG_USEC", std::to_string(kWatchdogNs / 1000)}},
                         dir_.path() / "canopyd.log");
        ASSERT_TRUE(sut.spawned());

        const auto ready = notify.waitFor("READY=1", kReadyTimeoutNs);
        ASSERT_TRUE(ready) << sut.log();
        const auto stalled =
            notify.waitFor("STALLED stage=perception", kStallSeenTimeoutNs, *ready);
        ASSERT_TRUE(stalled) << "the stall withheld no ping\n" << sut.log();
        const auto resumed = notify.waitFor("WATCHDOG=1", stallNs + kWatchdogNs, *stalled);
        ASSERT_TRUE(resumed) << "pings did not come back\n" << sut.log();
        notify.pumpUntil(steadyNowNs() + kWatchdogNs);
        const int64_t endNs = steadyNowNs();

        verdict = judgeAsSystemd(notify.messages()[*ready].atNs,
                                 notify.timesOf("WATCHDOG=1", *ready), endNs);
        std::printf("stall %lld ms, WatchdogSec %lld ms: longest ping gap %.3f ms -> %s\n",
                    static_cast<long long>(stallNs / kNsPerMs),
                    static_cast<long long>(kWatchdogNs / kNsPerMs),
                    static_cast<double>(verdict.longestGapNs) / static_cast<double>(kNsPerMs),
                    verdict.killed ? "killed" : "not killed");
        RecordProperty("longest_ping_gap_us", std::to_string(verdict.longestGapNs / 1000));

        sut.signal(SIGTERM);
        EXPECT_EQ(sut.waitExit(kExitTimeoutNs), 0) << sut.log();
    }

    TempDir dir_;
};

TEST_F(WatchdogTest, StallShorterThanWatchdogLessOneCheckIsNotKilled) {
    constexpr uint32_t kDomain = canopy::test::domain::kWatchdogShortStall;
    WatchdogVerdict verdict;
    ASSERT_NO_FATAL_FAILURE(watchStall(kDomain, kShortStallNs, verdict));

    EXPECT_FALSE(verdict.killed) << "longest ping gap " << verdict.longestGapNs << " ns";
    // The stall did withhold pings: the last one before it came at most one
    // interval after it began.
    EXPECT_GT(verdict.longestGapNs, kShortStallNs - kCheckNs);
}

TEST_F(WatchdogTest, StallLongerThanWatchdogIsKilled) {
    constexpr uint32_t kDomain = canopy::test::domain::kWatchdogLongStall;
    WatchdogVerdict verdict;
    ASSERT_NO_FATAL_FAILURE(watchStall(kDomain, kLongStallNs, verdict));

    EXPECT_TRUE(verdict.killed) << "longest ping gap " << verdict.longestGapNs << " ns";
}

}  // namespace
}  // namespace canopy::test
