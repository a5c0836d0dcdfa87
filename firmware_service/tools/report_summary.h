// canopy-report's summary: the text a person reads in a minute, per
// deadline report, for several runs combined, and per soak log
// (docs/operations.md, "Deadline reports" and "Soak runs").
#pragma once

#include <string>
#include <vector>

#include "report_data.h"

namespace canopy::report {

// Counters in a report are totals since its run started, so a SIGUSR1
// snapshot and the exit report of one run overlap: keeps each run's latest
// (same start, sensor and config) and appends a note per dropped one.
std::vector<Report> latestPerRun(const std::vector<Report>& reports, std::string& notes);

// All reports as one run: counters summed, histograms merged, percentiles
// recomputed, the runs one after the other on the time axis.
Report combine(const std::vector<Report>& reports);

// One report's section: counters, the stage table, the worst misses.
std::string summarize(const Report& r);

// One soak log's section: maps and fps, planner-side latency, misses
// inside and outside fault windows, daemon counters, RSS and fds, faults
// and the soak's checks.
std::string summarizeSoak(const SoakLogData& d);

}  // namespace canopy::report
