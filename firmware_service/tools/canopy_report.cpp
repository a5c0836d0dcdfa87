// canopy-report: turns canopyd deadline reports (canopy-deadline-report/1,
// docs/deadline-report.md) into a summary a person reads in a minute and
// PNG plots.
//
//   canopy-report [SOAK-LOG.jsonl] REPORT.json... [--output DIR]
//
// A canopy-soak log (canopy-soak-log/1, tests/soak/) among the inputs adds a
// soak section: maps, fps, planner-side latency percentiles, misses inside
// and outside fault windows, the daemon's counters (its `status` records),
// each fault with its time to recover, RSS and open fds at start and end,
// the soak's checks; and DIR/timeline-latency.png (latency of every map over
// the soak, misses, fault windows and restarts marked) and DIR/rss.png
// (canopyd's RSS over the soak).
//
// Prints the summary to stdout. With --output also writes DIR/summary.txt,
// DIR/hist-<stage>.png (latency histogram per stage, from the report's bins)
// and DIR/timeline-misses.png (end-to-end latency of each deadline miss over
// time, deadline marked). Several reports: one section each, then a combined
// section whose percentiles come from the merged histograms; the timeline
// puts the runs one after the other (argument order). Reports of one run
// (same start, sensor and config: a SIGUSR1 snapshot and the exit report)
// are not added up: the latest stands for the run.
// Exit 0 ok, 1 a report is missing or malformed (the message names the file
// and the key), 2 usage.
//
// This file only wires the parts: report_reader (JSON in), report_summary
// (text), report_plots (PNG, on report_canvas).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "canopy/tools/cli.h"
#include "report_plots.h"
#include "report_reader.h"
#include "report_summary.h"

namespace {

namespace fs = std::filesystem;
using namespace canopy::report;
using canopy::tools::kExitData;
using canopy::tools::kExitOk;

constexpr const char* kTool = "canopy-report";
constexpr const char* kSynopsis =
    "usage: canopy-report [SOAK-LOG.jsonl] REPORT.json... [--output DIR]\n";
constexpr const char* kDescription =
    "Summarizes canopyd deadline reports (docs/deadline-report.md) and canopy-soak\n"
    "logs (canopy-soak-log/1) on stdout; --output DIR also writes DIR/summary.txt,\n"
    "DIR/hist-<stage>.png, DIR/timeline-misses.png and, for a soak log,\n"
    "DIR/timeline-latency.png and DIR/rss.png.\n"
    "Exit 0 ok, 1 a report is missing or malformed, 2 usage.";

struct Options {
    std::vector<std::string> inputs;
    std::string output;
};

int fail(const std::string& why) {
    std::fprintf(stderr, "%s: %s\n", kTool, why.c_str());
    return kExitData;
}

// Soak logs and deadline reports, each read by its kind (the first line says).
struct Inputs {
    std::vector<SoakLogData> soaks;
    std::vector<Report> reports;
};
std::string loadInputs(const std::vector<std::string>& files, Inputs& in) {
    std::vector<fs::path> reportFiles;
    for (const fs::path file : files) {
        if (!isSoakLog(file)) {
            reportFiles.push_back(file);
            continue;
        }
        in.soaks.emplace_back();
        if (std::string why = loadSoakLog(file, in.soaks.back()); !why.empty()) return why;
    }
    in.reports.resize(reportFiles.size());
    for (size_t i = 0; i < reportFiles.size(); ++i) {
        if (std::string why = loadReport(reportFiles[i], in.reports[i]); !why.empty()) return why;
    }
    return {};
}

// DIR/summary.txt and the plots. Empty on success, else what failed.
std::string writeOutputs(const fs::path& dir, const std::string& summary, const Report* all,
                         const std::vector<SoakLogData>& soaks) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return dir.string() + ": " + ec.message();
    std::ofstream(dir / "summary.txt") << summary;
    return writePlots(dir, all, soaks);
}

int report(const Options& options) {
    Inputs in;
    if (std::string why = loadInputs(options.inputs, in); !why.empty()) return fail(why);
    std::string summary;
    for (const auto& soak : in.soaks) summary += summarizeSoak(soak) + "\n";
    for (const auto& r : in.reports) summary += summarize(r) + "\n";
    Report all;
    if (!in.reports.empty()) {
        const std::vector<Report> runs = latestPerRun(in.reports, summary);
        all = runs.size() == 1 ? runs.front() : combine(runs);
        if (runs.size() > 1) summary += summarize(all);
    }
    std::fputs(summary.c_str(), stdout);
    if (options.output.empty()) return kExitOk;
    const Report* plotted = in.reports.empty() ? nullptr : &all;
    if (std::string why = writeOutputs(options.output, summary, plotted, in.soaks); !why.empty())
        return fail(why);
    return kExitOk;
}

}  // namespace

// Exceptions (out of memory, an OpenCV error while drawing) end here as a
// message and exit 1; report problems are returned, not thrown.
int main(int argc, char** argv) {
    return canopy::tools::runMain(kTool, [&] {
        Options options;
        canopy::tools::CommandLine cli(kTool, kSynopsis, kDescription);
        cli.app()
            .add_option("inputs", options.inputs, "deadline reports and canopy-soak logs")
            ->required();
        cli.app().add_option("--output", options.output,
                             "also write summary.txt and the plots here");
        if (auto exit = cli.parse(argc, argv)) return *exit;
        return report(options);
    });
}
