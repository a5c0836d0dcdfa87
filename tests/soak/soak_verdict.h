// canopy-soak's checks at the end of a run: the fault_result records, the
// pass/fail checks over what was recorded (soak_checks.h's runChecks), the
// summary on stdout, the end record, and canopy-report over the output.
#pragma once

#include <filesystem>
#include <string>

#include "soak_checks.h"
#include "soak_log.h"
#include "soak_options.h"

namespace canopy::soak {

// How the run ended, beside the records.
struct RunEnd {
    bool interrupted = false;  // SIGINT / SIGTERM
    bool unitFailed = false;   // the unit ended in state failed
    std::string unitState;
    int starts = 0;
};

// One fault_result record per fault (rec.faults).
void logFaultResults(const SoakRecords& rec, SoakLog& log);

// Runs the checks, prints the summary and logs a check record each and the
// end record. True when the run passed.
bool judge(const SoakRecords& rec, const Options& o, const RunEnd& end, SoakLog& log);

// canopy-report on the soak log and every deadline report of `reportsDir`
// into OUT/report (its output in OUT/canopy-report.log). True when it
// exited 0.
bool runReport(const Options& o, const std::filesystem::path& reportsDir);

}  // namespace canopy::soak
