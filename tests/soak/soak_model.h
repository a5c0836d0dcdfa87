// canopy-soak's model: the fault kinds, the fault schedule (parsed or
// spread over the run) and the checks over what the soak recorded. No
// process, socket or DDS code here, so the checks are unit-tested on
// hand-made records (test_soak_checks.cpp).
//
// All times are seconds since the soak started (the harness's monotonic
// clock), unless a name says otherwise.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "canopy/common/result.h"

namespace canopy::soak {

enum class FaultKind : uint8_t {
    kBusReset,          // sim: IEEE-1394 bus reset (capture lost, device stays)
    kUnplug,            // sim: unplug, replug after the duration; camera: prompted
    kTimeout,           // sim: camera sends nothing for the duration (dequeue timeouts)
    kCorrupt,           // sim: a burst of corrupt frames
    kSighupBad,         // SIGHUP with an invalid config: rejected, old one keeps running
    kSighupGood,        // SIGHUP with a valid changed config: applied
    kCpuHog,            // one busy process per core for the duration
    kMemory,            // a process that touches --memory-mb MiB for the duration
    kSubscriberStall,   // SIGSTOP a second subscriber (canopy-view) for the duration
    kSubscriberVanish,  // SIGKILL the second subscriber
    kPerceptionStall,   // [test] stall longer than the watchdog: expect a kill + restart
    kSigterm,           // SIGTERM, clean exit, restart
    kCorruptConfig,     // restart with a corrupt config: start fails, restored, restarted
};
inline constexpr int kFaultKindCount = 13;

const char* toString(FaultKind kind);
std::optional<FaultKind> faultKindFromString(const std::string& name);

// Per kind: the default injection length and the recovery bound the soak
// checks (s after the injection ends).
double defaultDurationS(FaultKind kind);
double recoveryBoundS(FaultKind kind, double watchdogS);
// Faults the daemon is expected to ride through without reporting anything
// (load and subscriber faults): "detected" means the harness saw them land,
// the check is that the service was not disturbed.
bool isRideThrough(FaultKind kind);
// Faults that end the daemon process (expected restart).
bool expectsRestart(FaultKind kind);
// Faults injected inside the sim camera (via source.camera.sim_faults).
bool isCameraFault(FaultKind kind);

struct FaultPlan {
    FaultKind kind = FaultKind::kBusReset;
    double atS = 0.0;
    double durationS = 0.0;
};

// "unplug:3@20,timeout@35,cpu-hog:8@50": KIND[:DURATION_S]@AT_S, sorted by
// time. Errors name the item.
Result<std::vector<FaultPlan>> parseSchedule(const std::string& text);
// Every kind once, spread evenly over [warmUpS, durationS - tailS]; for runs
// long enough the list repeats every `cycleS` (0: once).
std::vector<FaultPlan> defaultSchedule(double durationS, double cycleS);
std::string toString(const std::vector<FaultPlan>& schedule);

// What happened to one fault, filled in by the harness while it runs.
struct FaultOutcome {
    FaultPlan plan;
    double startS = -1;      // injected (-1: never)
    double endS = -1;        // injection ended (replug, hog stopped, ...)
    double detectedS = -1;   // seen in STATUS / health / exit (-1: not seen)
    double recoveredS = -1;  // service back to normal (-1: not within the bound)
    double boundS = 0;       // recovery bound (s after endS)
    std::string detectedBy;  // what showed it
    std::string note;        // why skipped / failed, what was seen
    std::string disturbed;   // ride-through faults: how the service was disturbed ("" = not)
    bool skipped = false;
    bool passed() const;
    double recoveryS() const { return recoveredS >= 0 && endS >= 0 ? recoveredS - endS : -1; }
    // The window in which gaps and misses are excused: from the injection to
    // recovery (or the bound when it never recovered).
    double windowStartS() const { return startS; }
    double windowEndS() const;
};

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
