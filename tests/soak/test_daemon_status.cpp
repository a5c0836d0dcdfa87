// canopy-soak's reading of canopyd's STATUS= text (daemon_status.h): the
// lines canopyd sends (firmware_service/src/supervisor.cpp) become named
// fields; a line that is not a counters line carries no counters.
#include <gtest/gtest.h>

#include "daemon_status.h"

namespace canopy::soak {
namespace {

TEST(DaemonStatus, ReadsTheCountersLineByKey) {
    const auto sut = parseDaemonStatus(
        "fps=14.9 e2e_p99=81.3ms misses=7 drops=12 faults=3 source=running gain=2.00dB "
        "shutter=8.000ms last_reload=applied");

    ASSERT_TRUE(sut.counters);
    EXPECT_DOUBLE_EQ(sut.fps, 14.9);
    EXPECT_DOUBLE_EQ(sut.e2eP99Ms, 81.3);
    EXPECT_EQ(sut.misses, 7U);
    EXPECT_EQ(sut.drops, 12U);
    EXPECT_EQ(sut.faults, 3U);
    EXPECT_EQ(sut.source, "running");
    EXPECT_TRUE(sut.stalled.empty());
    EXPECT_FALSE(sut.reloadRejected);
}

TEST(DaemonStatus, StateDetailAndReloadTextDoNotBecomeCounters) {
    // The free text after the counters may hold '=' (a rejected key).
    const auto sut = parseDaemonStatus(
        "fps=0.0 e2e_p99=0.0ms misses=0 drops=0 faults=4 source=lost (no camera attached "
        "faults=99) last_reload=rejected: a.toml:2:1: drops=5");

    ASSERT_TRUE(sut.counters);
    EXPECT_EQ(sut.faults, 4U);
    EXPECT_EQ(sut.drops, 0U);
    EXPECT_EQ(sut.source, "lost");
}

TEST(DaemonStatus, StalledLineNamesTheStagesWithoutCounters) {
    const auto sut = parseDaemonStatus("STALLED stage=capture,perception (no progress for 500 ms)");

    EXPECT_FALSE(sut.counters);
    EXPECT_EQ(sut.stalled, "capture,perception");
    EXPECT_TRUE(sut.stalledIn("perception"));
    EXPECT_FALSE(sut.stalledIn("publish"));
    EXPECT_TRUE(sut.source.empty());
}

TEST(DaemonStatus, ReloadRejectedIsAnEventNotCounters) {
    const auto sut = parseDaemonStatus("reload rejected: /tmp/c.toml:3:9: expected '='");

    EXPECT_TRUE(sut.reloadRejected);
    EXPECT_FALSE(sut.counters);
}

TEST(DaemonStatus, MalformedCounterLeavesNoHalfReadCounters) {
    const auto sut =
        parseDaemonStatus("fps=15.0 e2e_p99=40.0ms misses=x drops=1 faults=2 source=running");

    EXPECT_FALSE(sut.counters);
    EXPECT_EQ(sut.drops, 0U);
    EXPECT_TRUE(sut.source.empty());
}

TEST(DaemonStatus, CountersLineMissingAKeyIsNotCounters) {
    const auto sut = parseDaemonStatus("fps=15.0 e2e_p99=40.0ms misses=1 faults=2 source=running");

    EXPECT_FALSE(sut.counters);
}

}  // namespace
}  // namespace canopy::soak
