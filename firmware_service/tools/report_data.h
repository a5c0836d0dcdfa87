// canopy-report's data: what it reads from canopyd deadline reports
// (canopy-deadline-report/1, docs/deadline-report.md) and canopy-soak logs
// (canopy-soak-log/1, tests/soak/), and the statistics over it that the
// summary and the plots share. Read by report_reader, written to text by
// report_summary and to PNG by report_plots.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace canopy::report {

inline constexpr const char* kEndToEnd = "end_to_end";

// ---- deadline reports ---------------------------------------------------------

struct StageStats {
    std::string name;
    double count = 0;
    double p50Ms = 0, p99Ms = 0, p999Ms = 0, maxMs = 0;
    std::map<double, double> histogram;  // bin upper edge ms -> count
};

struct MissEvent {
    double frame = 0, tS = 0, endToEndMs = 0, latenessMs = 0, stageMs = 0;
    std::string stage;
};

struct Report {
    std::filesystem::path file;
    std::string reason, startedUtc, configFile;
    double sensorId = 0;
    double durationS = 0, periodMs = 0, fps = 0;
    double deadlineMs = 0;  // deadline_ms, else frame_period_ms (reports before issue 19)
    double captured = 0, processed = 0, published = 0, badInput = 0, publishFailures = 0;
    double dropsNoFrameSlot = 0, dropsNoMapSlot = 0, dropsStale = 0, misses = 0;
    std::string sourceKind, sourceState;
    double sourceFaults = 0, sourceTimeouts = 0, sourceSkipped = 0;
    std::vector<StageStats> stages;  // in stageRank() order
    std::vector<MissEvent> missEvents;
    std::vector<double> runStartsS;  // combined: where each later run starts on the timeline
};

// ---- soak logs ------------------------------------------------------------------

struct SoakMap {
    double tS = 0, latMs = 0;
    int run = 0;
    double seq = 0;
};
struct SoakMiss {
    double tS = 0, lateMs = 0;
};
struct SoakFault {
    std::string kind, result, detectedBy, note;
    double atS = 0, startS = -1, endS = -1, recoveredS = -1, recoveryS = -1, boundS = 0;
    // The fault's window: injection to recovery, or to the bound after the
    // injection ended when it never recovered.
    double windowEndS() const;
};
struct SoakProc {
    double tS = 0, rssKb = 0, fds = 0;
};
// The daemon's own counters, from the soak's `status` records.
struct DaemonCounters {
    double misses = 0, drops = 0;
};
struct SoakLogData {
    std::filesystem::path file;
    std::string source, result = "unfinished (no end record)", utc;
    double durationS = 0, fps = 0, deadlineMs = 0, endS = 0, starts = 0;
    std::vector<SoakMap> maps;
    std::vector<SoakMiss> misses;
    std::vector<SoakFault> faults;
    std::vector<SoakProc> procs;
    std::vector<double> startsS;  // each daemon start
    std::vector<std::string> checks;
    std::string platform;                        // the platform probe's summary line (canopy-soak)
    std::map<int, DaemonCounters> lastCounters;  // run -> its last status record
};

// ---- shared statistics ------------------------------------------------------------

// The stage table's order (canopy/common/stages.h) for the table and plots;
// stages a newer canopyd adds sort just before end_to_end, in file order.
int stageRank(const std::string& name);

// Percentile from histogram bins: the upper edge of the bin holding the
// q-th sample (same convention as canopyd), capped at the maximum.
double percentileMs(const std::map<double, double>& bins, double q, double maxMs);

// The q-th value of `v` (nearest rank); 0 when empty.
double sortedPercentile(std::vector<double> v, double q);

// Every map's planner-side latency, in log order.
std::vector<double> mapLatenciesMs(const SoakLogData& d);

}  // namespace canopy::report
