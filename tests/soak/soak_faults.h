// canopy-soak's fault plan: the fault kinds, the fault schedule (parsed or
// spread over the run) and what happened to each fault. No process,
// socket or DDS code here: unit-tested (test_soak_checks.cpp); the running
// schedule is soak_schedule.h.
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

}  // namespace canopy::soak
