// canopy-soak's schedule parser and checks on hand-made records: each
// check must pass on a clean record and fail on the defect it looks for.
#include <gtest/gtest.h>

#include "soak_checks.h"

namespace canopy::soak {
namespace {

constexpr double kPeriodS = 1.0 / 15;
constexpr int kMaps = 300;  // 20 s at 15 fps
constexpr double kWatchdogS = 2.0;

SoakRecords cleanRun() {
    SoakRecords r;
    r.readyS.push_back(0.0);
    for (int i = 0; i < kMaps; ++i) {
        r.maps.push_back({1.0 + i * kPeriodS, 1, static_cast<uint64_t>(i), 5.0});
    }
    constexpr int kProcSamples = 20;
    constexpr int64_t kRssKb = 60000;
    constexpr int kFds = 16;
    for (int i = 0; i < kProcSamples; ++i) r.procs.push_back({1.0 + i, 1, 1.0 + i, kRssKb, kFds});
    r.endS = 1.0 + kMaps * kPeriodS;
    return r;
}

FaultOutcome fault(FaultKind kind, double startS, double endS, double recoveredS) {
    FaultOutcome f;
    f.plan = {kind, startS, endS - startS};
    f.startS = startS;
    f.endS = endS;
    f.detectedS = startS + 0.1;
    f.recoveredS = recoveredS;
    f.boundS = recoveryBoundS(kind, kWatchdogS);
    return f;
}

TEST(SoakSchedule, ParsesKindsDurationsAndTimesSorted) {
    const auto sut = parseSchedule("cpu-hog:5@30,unplug@10");

    ASSERT_TRUE(sut.ok()) << sut.error().message;
    ASSERT_EQ(sut->size(), 2U);
    EXPECT_EQ((*sut)[0].kind, FaultKind::kUnplug);
    EXPECT_DOUBLE_EQ((*sut)[0].durationS, defaultDurationS(FaultKind::kUnplug));
    EXPECT_EQ((*sut)[1].kind, FaultKind::kCpuHog);
    EXPECT_DOUBLE_EQ((*sut)[1].durationS, 5.0);
    EXPECT_DOUBLE_EQ((*sut)[1].atS, 30.0);
}

TEST(SoakSchedule, RejectsUnknownKindNamingIt) {
    const auto sut = parseSchedule("unplug@1,explode@2");

    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find("explode"), std::string::npos) << sut.error().message;
}

TEST(SoakSchedule, DefaultHasEveryKindInsideTheRun) {
    constexpr double kDurationS = 150;

    const auto sut = defaultSchedule(kDurationS, 0);

    ASSERT_EQ(sut.size(), static_cast<size_t>(kFaultKindCount));
    for (const auto& f : sut) {
        EXPECT_GT(f.atS, 0);
        EXPECT_LT(f.atS + f.durationS, kDurationS);
    }
}

TEST(SoakSchedule, DefaultRepeatsPerCycleOnLongRuns) {
    constexpr double kHourS = 3600, kCycleS = 600;

    const auto sut = defaultSchedule(kHourS, kCycleS);

    EXPECT_GE(sut.size(), static_cast<size_t>(5 * kFaultKindCount));
    EXPECT_LT(sut.back().atS, kHourS);
}

TEST(SoakChecks, CleanRunPassesEveryCheck) {
    const SoakRecords r = cleanRun();

    for (const auto& sut : runChecks(r, CheckLimits{})) {
        if (sut.name == "faults_detected_and_recovered") continue;  // no faults: nothing recovered
        EXPECT_TRUE(sut.passed) << sut.name << ": " << sut.detail;
    }
}

TEST(SoakChecks, GapOutsideAFaultFailsInsideItPasses) {
    SoakRecords r = cleanRun();
    r.maps.erase(r.maps.begin() + 100, r.maps.begin() + 130);  // 2 s hole at ~7.7 s
    const double holeS = r.maps[99].tS;

    const bool outside = checkMapsInOrder(r, CheckLimits{}).passed;
    r.faults.push_back(fault(FaultKind::kUnplug, holeS - 0.1, holeS + 1.5, holeS + 2.1));
    const bool inside = checkMapsInOrder(r, CheckLimits{}).passed;

    EXPECT_FALSE(outside);
    EXPECT_TRUE(inside);
}

TEST(SoakChecks, SequenceGoingBackWithoutRestartFails) {
    SoakRecords r = cleanRun();
    r.maps[50].sequence = 10;

    EXPECT_FALSE(checkMapsInOrder(r, CheckLimits{}).passed);
}

TEST(SoakChecks, WatchdogKillOutsideAStallFails) {
    SoakRecords r = cleanRun();
    r.faults.push_back(fault(FaultKind::kPerceptionStall, 5.0, 5.0, 10.0));
    r.kills.push_back({7.0, true});

    const bool expected = checkWatchdog(r).passed;
    r.kills.push_back({15.0, true});
    const bool extra = checkWatchdog(r).passed;

    EXPECT_TRUE(expected);
    EXPECT_FALSE(extra);
}

TEST(SoakChecks, StallWithoutWatchdogKillFails) {
    SoakRecords r = cleanRun();
    r.faults.push_back(fault(FaultKind::kPerceptionStall, 5.0, 5.0, 10.0));

    EXPECT_FALSE(checkWatchdog(r).passed);
}

TEST(SoakChecks, RssGrowthFails) {
    SoakRecords r = cleanRun();
    constexpr int64_t kLeakKb = 64 * 1024;
    r.procs.back().rssKb += kLeakKb;

    EXPECT_FALSE(checkRssFdFlat(r, CheckLimits{}).passed);
}

TEST(SoakChecks, FdGrowthFails) {
    SoakRecords r = cleanRun();
    constexpr int kLeakedFds = 10;
    r.procs.back().fds += kLeakedFds;

    EXPECT_FALSE(checkRssFdFlat(r, CheckLimits{}).passed);
}

TEST(SoakChecks, MissOutsideFaultWindowAndGraceFails) {
    SoakRecords r = cleanRun();
    r.faults.push_back(fault(FaultKind::kCpuHog, 5.0, 10.0, 10.5));
    const CheckLimits limits;
    r.misses.push_back({10.5 + limits.graceS / 2, 3.0});  // inside the grace

    const bool inGrace = checkMisses(r, limits).passed;
    r.misses.push_back({10.5 + limits.graceS * 2, 3.0});
    const bool outside = checkMisses(r, limits).passed;

    EXPECT_TRUE(inGrace);
    EXPECT_FALSE(outside);
}

// Probe runs on two CPUs every probe period over [fromS, toS) at `slowdown`.
void addProbeRuns(SoakRecords& r, double fromS, double toS, double slowdown) {
    constexpr int kCpus = 2;
    for (double t = fromS; t < toS; t += kProbePeriodS) {
        for (int cpu = 0; cpu < kCpus; ++cpu)
            r.platform.push_back({t, cpu, 0.0005 * slowdown, slowdown});
    }
}

TEST(SoakChecks, PlatformLostTimeFollowsTheProbeSlowdown) {
    SoakRecords r = cleanRun();
    r.platformRealtime = true;
    constexpr double kSlowdown = 4.0;  // the CPUs gave us a quarter of the time
    addProbeRuns(r, 0.0, 5.0, 1.0);
    addProbeRuns(r, 5.0, 6.0, kSlowdown);
    addProbeRuns(r, 6.0, 10.0, 1.0);

    EXPECT_NEAR(platformLostMs(r, 5.2, 5.4), 200.0 * (1.0 - 1.0 / kSlowdown), 1e-6);
    EXPECT_DOUBLE_EQ(platformLostMs(r, 2.0, 2.2), 0.0);  // runs at 1x: nothing taken
    r.platformRealtime = false;  // the probe competed with canopyd: its runs prove nothing
    EXPECT_DOUBLE_EQ(platformLostMs(r, 5.2, 5.4), 0.0);
}

TEST(SoakChecks, MissOnlyExcusedWhenThePlatformTookAtLeastItsLateness) {
    SoakRecords r = cleanRun();
    r.platformRealtime = true;
    addProbeRuns(r, 0.0, 10.0, 1.0);
    addProbeRuns(r, 10.0, 10.5, 2.0);  // half the CPU gone for 0.5 s
    addProbeRuns(r, 10.5, 30.0, 1.0);
    const CheckLimits limits;
    // Lives 133 + 10 ms from 10.1 s, all in the slow stretch: ~72 ms taken.
    r.misses.push_back({10.1, 10.0});
    const bool smallLate = checkMisses(r, limits).passed;
    r.misses.back().lateMs = 200.0;  // more than the platform took (~167 ms): ours
    const bool largeLate = checkMisses(r, limits).passed;
    r.misses.back() = {15.0, 10.0};  // at full speed: ours
    const bool fullSpeed = checkMisses(r, limits).passed;

    EXPECT_TRUE(smallLate);
    EXPECT_FALSE(largeLate);
    EXPECT_FALSE(fullSpeed);
}

TEST(SoakChecks, DroppedFrameOnlyExcusedWhileThePlatformHeldTheCpus) {
    SoakRecords r = cleanRun();
    r.platformRealtime = true;
    addProbeRuns(r, 0.0, 30.0, 1.0);
    r.maps.erase(r.maps.begin() + kMaps / 2);  // one frame missing, no fault
    const bool atFullSpeed = checkMapsInOrder(r, CheckLimits{}).passed;
    SoakRecords slow = r;
    slow.platform.clear();
    const double gapS = r.maps[kMaps / 2].tS;
    addProbeRuns(slow, 0.0, gapS - 1.0, 1.0);
    addProbeRuns(slow, gapS - 1.0, gapS + 1.0, 3.0);
    addProbeRuns(slow, gapS + 1.0, 30.0, 1.0);
    const bool whileHeld = checkMapsInOrder(slow, CheckLimits{}).passed;

    EXPECT_FALSE(atFullSpeed);
    EXPECT_TRUE(whileHeld);
}

TEST(SoakChecks, FaultRecoveredLateFails) {
    SoakRecords r = cleanRun();
    FaultOutcome f = fault(FaultKind::kUnplug, 5.0, 8.0, 0.0);
    f.recoveredS = f.endS + f.boundS + 1.0;
    r.faults.push_back(f);

    EXPECT_FALSE(checkFaultsRecovered(r).passed);
}

TEST(SoakChecks, FaultNeverDetectedFails) {
    SoakRecords r = cleanRun();
    FaultOutcome f = fault(FaultKind::kCorrupt, 5.0, 5.0, 5.5);
    f.detectedS = -1;
    r.faults.push_back(f);

    EXPECT_FALSE(checkFaultsRecovered(r).passed);
}

}  // namespace
}  // namespace canopy::soak
