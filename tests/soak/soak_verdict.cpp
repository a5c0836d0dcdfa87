// canopy-soak's checks at the end of a run (soak_verdict.h).
#include "soak_verdict.h"

#include <sys/wait.h>

#include <algorithm>
#include <cstdio>

#include "soak_process.h"

namespace canopy::soak {
namespace {

namespace fs = std::filesystem;

const char* resultOf(const FaultOutcome& f) {
    return f.skipped ? "SKIPPED" : f.passed() ? "PASS" : "FAIL";
}

}  // namespace

void logFaultResults(const SoakRecords& rec, SoakLog& log) {
    for (const FaultOutcome& x : rec.faults) {
        Json j{{"type", "fault_result"},
               {"kind", toString(x.plan.kind)},
               {"at_s", round3(x.plan.atS)},
               {"duration_s", x.plan.durationS},
               {"start_s", round3(x.startS)},
               {"end_s", round3(x.endS)},
               {"detected_s", round3(x.detectedS)},
               {"recovered_s", round3(x.recoveredS)},
               {"recovery_s", round3(x.recoveryS())},
               {"bound_s", x.boundS},
               {"detected_by", x.detectedBy},
               {"skipped", x.skipped},
               {"result", resultOf(x)}};
        if (!x.note.empty()) j["note"] = x.note;
        if (!x.disturbed.empty()) j["disturbed"] = x.disturbed;
        log.write(j);
    }
}

bool judge(const SoakRecords& rec, const Options& o, const RunEnd& end, SoakLog& log) {
    CheckLimits limits;
    limits.tolerancePct = o.tolerancePct;
    limits.deadlineMs = o.deadlineMs;
    limits.framePeriodMs = 1e3 / o.fps;
    const auto checks = runChecks(rec, limits);
    bool all = !end.interrupted && !end.unitFailed;
    std::printf("\ncanopy-soak: %.1f s, %d daemon starts, %zu maps, unit %s\n", rec.endS,
                end.starts, rec.maps.size(), end.unitState.c_str());
    for (const auto& f : rec.faults) {
        std::printf("  fault %-18s @%7.1f s  %-7s recovery %6.2f s (bound %.1f s)  %s\n",
                    toString(f.plan.kind), f.plan.atS, resultOf(f), f.recoveryS(), f.boundS,
                    f.skipped ? f.note.c_str() : f.disturbed.c_str());
    }
    for (const auto& c : checks) {
        all = all && c.passed;
        log.write(Json{{"type", "check"},
                       {"name", c.name},
                       {"result", c.passed ? "PASS" : "FAIL"},
                       {"detail", c.detail}});
        std::printf("  %s %s: %s\n", c.passed ? "PASS" : "FAIL", c.name.c_str(), c.detail.c_str());
    }
    if (end.unitFailed) std::printf("  FAIL the unit ended in state failed\n");
    if (end.interrupted) std::printf("  FAIL interrupted\n");
    log.write(Json{{"type", "end"},
                   {"t", round3(rec.endS)},
                   {"utc", utcNow()},
                   {"starts", end.starts},
                   {"maps", rec.maps.size()},
                   {"interrupted", end.interrupted},
                   {"result", all ? "PASS" : "FAIL"}});
    std::printf("canopy-soak: %s; log %s\n", all ? "PASS" : "FAIL",
                (o.output / "soak-log.jsonl").c_str());
    std::fflush(stdout);
    return all;
}

bool runReport(const Options& o, const fs::path& reportsDir) {
    std::error_code ec;
    // Our own canopy-report (it reads soak logs), else the one in --bin-dir.
    fs::path report = fs::read_symlink("/proc/self/exe", ec).parent_path() / "canopy-report";
    if (ec || !fs::exists(report)) report = o.binDir + "/canopy-report";
    std::vector<std::string> argv{report.string(), (o.output / "soak-log.jsonl").string()};
    for (const auto& e : fs::directory_iterator(reportsDir, ec)) {
        const std::string name = e.path().filename().string();
        if (name.rfind("deadline-report-", 0) == 0 && name != "deadline-report-latest.json")
            argv.push_back(e.path().string());
    }
    std::sort(argv.begin() + 2, argv.end());
    argv.push_back("--output");
    argv.push_back((o.output / "report").string());
    const pid_t pid = spawnLogged(argv, {}, o.output / "canopy-report.log");
    int status = 0;
    if (pid > 0) waitpid(pid, &status, 0);
    std::printf("canopy-report: %s -> %s\n", describeWaitStatus(status).c_str(),
                (o.output / "report" / "summary.txt").c_str());
    return pid > 0 && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

}  // namespace canopy::soak
