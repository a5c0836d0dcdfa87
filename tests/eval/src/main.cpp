// canopy-eval: scores canopy-replay output against ground-truth sequences, or
// disparity images against Middlebury v2 scenes. See tests/eval/README.md.
//
// Exit codes: 0 ok, 1 data error (missing/mis-sized frame, count mismatch),
// 2 usage error.
#include <cstdlib>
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
#include "canopy/tools/progress.h"

namespace {

namespace fs = std::filesystem;
using namespace canopy;
using namespace canopy::eval;

constexpr int kExitOk = 0;
constexpr int kExitDataError = 1;
constexpr int kExitUsage = 2;

constexpr const char* kUsage =
    "usage: canopy-eval --truth SEQ... --result OUT... [--max-range M] [--json FILE] [--plots "
    "DIR]\n"
    "       canopy-eval --middlebury ROOT --result DIR [--json FILE]\n"
    "  Sequence mode: truth and result folders pair up in order; scores are aggregated.\n"
    "  Middlebury mode: DIR/<scene>.png is a 16-bit KITTI disparity (d*256) of the scene's left "
    "image.\n";

struct Options {
    std::vector<fs::path> truth;
    std::vector<fs::path> results;
    fs::path middleburyRoot;
    fs::path jsonPath;
    fs::path plotsDir;
    double maxRangeM = kDefaultMaxRangeM;
};

bool isFlag(const std::string& arg) {
    return arg.rfind("--", 0) == 0;
}

// Collects the values after a list flag up to the next flag.
size_t takeList(const std::vector<std::string>& args, size_t i, std::vector<fs::path>& out) {
    while (i + 1 < args.size() && !isFlag(args[i + 1])) out.emplace_back(args[++i]);
    return i;
}

// Returns an empty string on success, else the usage problem.
std::string parse(const std::vector<std::string>& args, Options& options) {
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& arg = args[i];
        const bool hasValue = i + 1 < args.size() && !isFlag(args[i + 1]);
        if (arg == "--truth") {
            i = takeList(args, i, options.truth);
        } else if (arg == "--result") {
            i = takeList(args, i, options.results);
        } else if (arg == "--middlebury" || arg == "--json" || arg == "--plots" ||
                   arg == "--max-range") {
            if (!hasValue) return arg + " needs a value";
            const std::string& value = args[++i];
            if (arg == "--middlebury") options.middleburyRoot = value;
            if (arg == "--json") options.jsonPath = value;
            if (arg == "--plots") options.plotsDir = value;
            if (arg == "--max-range") {
                char* end = nullptr;
                options.maxRangeM = std::strtod(value.c_str(), &end);
                if (end == value.c_str() || *end != '\0' || !(options.maxRangeM > 0.0)) {
                    return "--max-range needs a positive number of metres, got '" + value + "'";
                }
            }
        } else if (arg == "--help" || arg == "-h") {
            return "help";
        } else {
            return "unknown argument '" + arg + "'";
        }
    }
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

int run(const std::vector<std::string>& args) {
    Options options;
    if (const std::string problem = parse(args, options); !problem.empty()) {
        if (problem == "help") {
            std::cout << kUsage;
            return kExitOk;
        }
        std::cerr << "canopy-eval: " << problem << '\n' << kUsage;
        return kExitUsage;
    }
    return options.middleburyRoot.empty() ? runSequences(options) : runMiddlebury(options);
}

}  // namespace

int main(int argc, char** argv) {
    // Offline tool edge: anything thrown below (OpenCV, allocation, filesystem)
    // becomes a data error with its message instead of an abort.
    try {
        return run(std::vector<std::string>(argv + 1, argv + argc));
    } catch (const std::exception& e) {
        std::cerr << "canopy-eval: error: " << e.what() << '\n';
        return kExitDataError;
    }
}
