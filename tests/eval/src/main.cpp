// canopy-eval: scores canopy-replay output against ground-truth sequences, or
// disparity images against Middlebury v2 scenes. See tests/eval/README.md.
//
// Exit codes: 0 ok, 1 data error (missing/mis-sized frame, count mismatch),
// 2 usage error.
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "canopy/drivers/sequence.h"
#include "canopy/eval/middlebury.h"
#include "canopy/eval/plots.h"
#include "canopy/eval/report.h"
#include "canopy/eval/sequence_eval.h"
#include "canopy/eval/summary.h"
#include "canopy/tools/cli.h"
#include "canopy/tools/progress.h"

namespace {

namespace fs = std::filesystem;
using namespace canopy;
using namespace canopy::eval;

using tools::kExitOk;
constexpr int kExitDataError = tools::kExitData;

constexpr const char* kUsage =
    "usage: canopy-eval --truth SEQ... --result OUT... [--max-range M] [--json FILE] [--plots "
    "DIR]\n"
    "       canopy-eval --middlebury ROOT --result DIR [--json FILE]\n"
    "       canopy-eval --summary JSON... [--labels NAME...] [--pooled JSON] [--table CSV]\n"
    "  Sequence mode: truth and result folders pair up in order; scores are aggregated.\n"
    "  Middlebury mode: DIR/<scene>.png is a 16-bit KITTI disparity (d*256) of the scene's left "
    "image.\n"
    "  Summary mode: per-sequence canopy-eval JSON files to each figure's pooled value, median,\n"
    "  10th-percentile and worst sequence; --table writes one CSV row per sequence.\n";

struct Options {
    std::vector<fs::path> truth;
    std::vector<fs::path> results;
    fs::path middleburyRoot;
    fs::path jsonPath;
    fs::path plotsDir;
    std::vector<fs::path> summaryJson;
    std::vector<std::string> labels;
    fs::path pooledJson;
    fs::path tablePath;
    double maxRangeM = kDefaultMaxRangeM;
};

// The usage problem of a parsed command line, or "" when it is sound.
std::string checkSummary(const Options& options) {
    if (!options.truth.empty() || !options.results.empty() || !options.middleburyRoot.empty() ||
        !options.plotsDir.empty() || !options.jsonPath.empty())
        return "--summary excludes --truth, --result, --middlebury, --json and --plots";
    if (!options.labels.empty() && options.labels.size() != options.summaryJson.size())
        return "--labels lists " + std::to_string(options.labels.size()) +
               " name(s) but --summary lists " + std::to_string(options.summaryJson.size());
    return {};
}

std::string checkCombination(const Options& options) {
    if (!options.summaryJson.empty()) return checkSummary(options);
    if (!options.labels.empty() || !options.pooledJson.empty() || !options.tablePath.empty())
        return "--labels, --pooled and --table apply to --summary only";
    if (options.results.empty()) return "--result is required";
    if (!options.middleburyRoot.empty()) {
        if (!options.truth.empty()) return "--middlebury and --truth exclude each other";
        if (options.results.size() != 1) return "--middlebury takes exactly one --result DIR";
        if (!options.plotsDir.empty()) return "--plots applies to sequence mode only";
        return {};
    }
    if (options.truth.empty()) return "--truth or --middlebury is required";
    if (options.truth.size() != options.results.size()) {
        return "--truth lists " + std::to_string(options.truth.size()) +
               " folder(s) but --result lists " + std::to_string(options.results.size());
    }
    return {};
}

// Fills `options` from argv; nullopt to run, otherwise the exit code.
std::optional<int> parse(int argc, char** argv, Options& options) {
    tools::CommandLine cli("canopy-eval", kUsage);
    CLI::App& app = cli.app();
    app.add_option("--truth", options.truth, "ground-truth sequences, in order");
    app.add_option("--result", options.results, "canopy-replay outputs, paired with --truth");
    app.add_option("--middlebury", options.middleburyRoot, "Middlebury v2 root (scene folders)");
    app.add_option("--json", options.jsonPath, "also write the scores as JSON");
    app.add_option("--plots", options.plotsDir, "also write the plots (sequence mode)");
    app.add_option("--summary", options.summaryJson, "per-sequence canopy-eval JSON files");
    app.add_option("--labels", options.labels, "a name per --summary file (default: file stem)");
    app.add_option("--pooled", options.pooledJson, "canopy-eval JSON of all sequences together");
    app.add_option("--table", options.tablePath, "write the per-sequence figures as CSV");
    app.add_option("--max-range", options.maxRangeM, "score up to M metres (default 10)")
        ->check(CLI::PositiveNumber);
    if (auto exit = cli.parse(argc, argv)) return exit;
    if (const std::string problem = checkCombination(options); !problem.empty()) {
        return cli.usageError(problem);
    }
    return std::nullopt;
}

int fail(const Error& error) {
    std::cerr << "canopy-eval: error: " << error.message << '\n';
    return kExitDataError;
}

int runSequences(const Options& options) {
    EvalConfig config;
    config.maxRangeM = options.maxRangeM;
    SequenceEvaluator evaluator(config);
    for (size_t i = 0; i < options.truth.size(); ++i) {
        std::optional<tools::ProgressMeter> progress;  // one line per sequence
        const auto onFrame = [&](int done, int total) {
            if (!progress) progress.emplace("frames", total);
            progress->update(done);
        };
        auto status = evaluator.addSequence(options.truth[i], options.results[i], onFrame);
        progress.reset();
        if (!status) return fail(status.error());
    }
    printSequenceReport(std::cout, evaluator);
    if (!options.jsonPath.empty()) {
        if (auto status = writeSequenceJson(options.jsonPath, evaluator); !status)
            return fail(status.error());
    }
    if (!options.plotsDir.empty()) {
        if (auto status = writePlots(options.plotsDir, evaluator.labels()); !status)
            return fail(status.error());
    }
    return kExitOk;
}

Result<MiddleburyEntry> scoreScene(const Options& options, const std::string& name) {
    auto scene = loadMiddleburyScene(options.middleburyRoot, name);
    if (!scene) return scene.error();
    const fs::path resultPath = options.results.front() / (name + ".png");
    auto encoded =
        drivers::readFrameImage(resultPath, scene->truthPx.cols, scene->truthPx.rows, CV_16UC1);
    if (!encoded) return encoded.error();
    cv::Mat estimatePx;
    drivers::decodeDisparityPng(encoded.value(), estimatePx);
    auto score = scoreMiddlebury(scene.value(), estimatePx);
    if (!score) return score.error();
    return MiddleburyEntry{score.value(), scene->scale, scene->maxDisparityPx};
}

int runMiddlebury(const Options& options) {
    auto names = listMiddleburyScenes(options.middleburyRoot);
    if (!names) return fail(names.error());
    std::vector<MiddleburyEntry> entries;
    {
        const int sceneCount = static_cast<int>(names->size());
        auto progress = tools::ProgressMeter::forTerminal("scenes", sceneCount);
        for (const auto& name : names.value()) {
            auto entry = scoreScene(options, name);
            if (!entry) {
                progress.finish();
                return fail(entry.error());
            }
            entries.push_back(entry.value());
            progress.update(static_cast<int>(entries.size()));
        }
    }
    printMiddleburyReport(std::cout, entries);
    if (!options.jsonPath.empty()) {
        auto status = writeMiddleburyJson(options.jsonPath, options.middleburyRoot, entries);
        if (!status) return fail(status.error());
    }
    return kExitOk;
}

int runSummary(const Options& options) {
    std::vector<ScoredDocument> sequences;
    for (size_t i = 0; i < options.summaryJson.size(); ++i) {
        const fs::path& path = options.summaryJson[i];
        auto document = readScoredDocument(
            path, options.labels.empty() ? path.stem().string() : options.labels[i]);
        if (!document) return fail(document.error());
        sequences.push_back(std::move(document.value()));
    }
    std::optional<ScoredDocument> pooled;
    if (!options.pooledJson.empty()) {
        auto document = readScoredDocument(options.pooledJson, "pooled");
        if (!document) return fail(document.error());
        pooled = std::move(document.value());
    }
    printSummary(std::cout, summarize(sequences, pooled ? &*pooled : nullptr), sequences.size());
    if (!options.tablePath.empty()) {
        if (auto status = writeSequenceTable(options.tablePath, sequences); !status)
            return fail(status.error());
    }
    return kExitOk;
}

int run(int argc, char** argv) {
    Options options;
    if (auto exit = parse(argc, argv, options)) return *exit;
    if (!options.summaryJson.empty()) return runSummary(options);
    return options.middleburyRoot.empty() ? runSequences(options) : runMiddlebury(options);
}

}  // namespace

int main(int argc, char** argv) {
    // Offline tool edge: anything thrown below (OpenCV, allocation, filesystem)
    // becomes a data error with its message instead of an abort.
    try {
        return run(argc, argv);
    } catch (const std::exception& e) {
        std::cerr << "canopy-eval: error: " << e.what() << '\n';
        return kExitDataError;
    }
}
