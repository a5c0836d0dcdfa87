// canopy-soak's checks: the records the soak keeps while it runs and the
// pass/fail checks over them at the end. No process, socket or DDS code
// here, so the checks are unit-tested on hand-made records
// (test_soak_checks.cpp); soak_verdict.h runs them.
//
// All times are seconds since the soak started (the harness's monotonic
// clock), unless a name says otherwise.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "soak_faults.h"

namespace canopy::soak {

// ---- recorded data the checks read -----------------------------------------

struct MapRecord {
    double tS = 0;  // received
    int run = 0;    // daemon start counter when it arrived
    uint64_t sequence = 0;
    double latencyMs = 0;  // capture -> publish call (header)
};
struct MissRecord {
    double tS = 0;  // capture time of the late frame
    double lateMs = 0;
};
struct ProcRecord {
    double tS = 0;
    int run = 0;
    double runAgeS = 0;  // since that run was READY
    int64_t rssKb = 0;
    int fds = 0;
};
// One run of the platform probe's workload (platform_probe.h).
inline constexpr double kProbePeriodS = 0.05;  // one run per CPU every 50 ms
struct PlatformSample {
    double tS = 0;  // the run started
    int cpu = 0;
    double durationS = 0;  // wall time of the run
    double slowdown = 1;   // wall time over the CPU's fastest run: 1 = the CPU was all ours
};
struct Kill {
    double tS = 0;
    bool watchdog = false;  // SIGABRT for a missed ping (else: a stop timeout)
};

struct CheckLimits {
    double gapS = 0.5;           // a map-to-map gap longer than this is a gap
    double graceS = 2.0;         // misses excused this long after a fault window
    double startGraceS = 3.0;    // ... and after each READY (warm-up)
    double rssGrowthKb = 16384;  // allowed RSS growth, start to end of a run
    double rssGrowthFraction = 0.10;
    int fdGrowth = 4;           // allowed open-fd growth
    double procWarmUpS = 10.0;  // RSS/fd samples this young (after READY) are not compared
    // Stray misses and missing frames outside fault windows allowed, in %
    // of maps received (0: none; a loaded shared CI box needs a little).
    double tolerancePct = 0.0;
    double deadlineMs = 133.333;  // a miss's frame lived deadline + lateness
    double framePeriodMs = 66.667;
};

struct CheckResult {
    std::string name;
    bool passed = false;
    std::string detail;
};

struct SoakRecords {
    std::vector<MapRecord> maps;
    std::vector<MissRecord> misses;
    std::vector<ProcRecord> procs;
    std::vector<Kill> kills;
    std::vector<double> readyS;  // every READY=1 of a start (not of a reload)
    std::vector<FaultOutcome> faults;
    // The platform probe: samples (in the order drained), and whether it ran
    // above canopyd (SCHED_FIFO); without that its samples excuse nothing.
    std::vector<PlatformSample> platform;
    bool platformRealtime = false;
    int unexpectedExits = 0;
    std::string unexpectedExitDetail;
    double endS = 0;
};

// CPU time the platform took from us during [fromS, toS], in ms, estimated
// from the probe's runs there (the window widened by one probe period, so a
// frame-long window holds runs of every CPU): per CPU, the window's length
// times (1 - 1 / its mean slowdown); then the mean over the CPUs, since a
// frame's work spreads over them. 0 when the probe was not real-time or has
// no run there.
double platformLostMs(const SoakRecords& r, double fromS, double toS);
// One line for the report: probe runs, slowdown p50 / p99 / max and the
// share of runs at 2x or slower.
std::string platformSummary(const SoakRecords& r);

CheckResult checkMapsInOrder(const SoakRecords& r, const CheckLimits& limits);
CheckResult checkFaultsRecovered(const SoakRecords& r);
CheckResult checkWatchdog(const SoakRecords& r);
CheckResult checkRssFdFlat(const SoakRecords& r, const CheckLimits& limits);
CheckResult checkMisses(const SoakRecords& r, const CheckLimits& limits);
CheckResult checkNoUnexpectedExit(const SoakRecords& r);
std::vector<CheckResult> runChecks(const SoakRecords& r, const CheckLimits& limits);

}  // namespace canopy::soak
