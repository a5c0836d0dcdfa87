// canopy-sim: renders a polarized-stereo forest sequence with exact ground
// truth and writes it as terrain-sequence/1 (optionally with raw Bumblebee2
// frames). Usage: canopy-sim --help.
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <optional>
#include <string>

#include "canopy/sim/renderer.h"
#include "canopy/sim/sim_sequence.h"
#include "canopy/tools/cli.h"
#include "canopy/tools/progress.h"

namespace {

using canopy::Error;
using canopy::Status;

constexpr const char* kUsage =
    "usage: canopy-sim --preset NAME --seed N --frames N --output DIR\n"
    "                  [--width W --height H] [--focal-px F] [--baseline-m B] [--fps F]\n"
    "                  [--speed-mps V] [--mount-height-m H] [--mount-pitch-deg P]\n"
    "                  [--ground flat|sloped|downhill|bumpy]\n"
    "                  [--polarizer-left-deg A --polarizer-right-deg A]\n"
    "                  [--raw] [--bayer RGGB|GBRG|GRBG|BGGR] [--image-order "
    "left-first|right-first]\n"
    "                  [--frame-info] [--threads N] [--bench] [--list-presets] [--help] "
    "[--version]\n"
    "  --bench renders without writing and prints the frame rate (no --output needed).\n";

struct Options {
    canopy::sim::SimConfig config;
    canopy::sim::RawOutputOptions raw;
    std::string output;
    std::string ground;
    int frames = 0;
    bool haveSeed = false;
    bool bench = false;
    bool listPresets = false;
};

// The value must be a whole number in [lo, hi]: "<option>: expected an integer in [lo, hi], got
// 'x'".
CLI::Validator integerIn(long lo, long hi) {
    const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    return CLI::Validator(
        [lo, hi, range](const std::string& text) -> std::string {
            char* end = nullptr;
            errno = 0;
            const long v = std::strtol(text.c_str(), &end, 10);
            if (errno != 0 || end == text.c_str() || *end != '\0' || v < lo || v > hi) {
                return "expected an integer in " + range + ", got '" + text + "'";
            }
            return {};
        },
        "INT in " + range);
}

// The value must be a finite number: "<option>: expected a number, got 'x'".
const CLI::Validator kFiniteNumber(
    [](const std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(text.c_str(), &end);
        if (errno != 0 || end == text.c_str() || *end != '\0' || !std::isfinite(v)) {
            return "expected a number, got '" + text + "'";
        }
        return {};
    },
    "NUMBER");

// Converts a named choice (--bayer, --image-order) with the drivers' parser.
template <typename T, typename Parse>
void addChoice(CLI::App& app, const char* name, T& out, Parse parse, const char* help) {
    app.add_option_function<std::string>(
        name,
        [&out, parse, name](const std::string& text) {
            auto parsed = parse(text);
            if (!parsed) {
                throw CLI::ValidationError(name, parsed.error().message);
            }
            out = parsed.value();
        },
        help);
}

Status checkRequired(const Options& o) {
    if (!o.haveSeed) return Error{"--seed: required"};
    if (o.frames <= 0) return Error{"--frames: required (>= 1)"};
    if (!o.bench && o.output.empty()) return Error{"--output: required"};
    return {};
}

// Fills `o` from argv; nullopt to run, otherwise the exit code.
std::optional<int> parseArgs(int argc, char** argv, Options& o) {
    canopy::tools::CommandLine cli("canopy-sim", kUsage,
                                   "Renders a polarized-stereo forest sequence with exact ground "
                                   "truth as terrain-sequence/1.");
    CLI::App& app = cli.app();
    canopy::sim::SimConfig& c = o.config;
    app.add_option("--preset", c.preset, "scene preset (--list-presets)");
    app.add_option("--seed", c.seed, "scene seed")->check(integerIn(0, 4294967295L));
    app.add_option("--frames", o.frames, "frames to render")->check(integerIn(1, 999999));
    app.add_option("--output", o.output, "the sequence folder to write");
    app.add_option("--width", c.widthPx, "image width, px")->check(integerIn(16, 4096));
    app.add_option("--height", c.heightPx, "image height, px")->check(integerIn(16, 4096));
    app.add_option("--focal-px", c.focalPx, "focal length, px")->check(kFiniteNumber);
    app.add_option("--baseline-m", c.baselineM, "stereo baseline, m")->check(kFiniteNumber);
    app.add_option("--fps", c.fps, "frame rate")->check(kFiniteNumber);
    app.add_option("--speed-mps", c.speedMps, "forward speed, m/s")->check(kFiniteNumber);
    app.add_option("--mount-height-m", c.mountHeightM, "camera height, m")->check(kFiniteNumber);
    app.add_option("--mount-pitch-deg", c.mountPitchDeg, "camera pitch, degrees")
        ->check(kFiniteNumber);
    app.add_option("--ground", o.ground, "flat|sloped|downhill|bumpy");
    app.add_option("--polarizer-left-deg", c.polarizerLeftDeg, "left polarizer angle, degrees")
        ->check(kFiniteNumber);
    app.add_option("--polarizer-right-deg", c.polarizerRightDeg, "right polarizer angle, degrees")
        ->check(kFiniteNumber);
    app.add_flag("--raw", o.raw.enabled, "also write raw Bumblebee2 frames");
    addChoice(app, "--bayer", o.raw.pattern, canopy::drivers::parseBayerPattern,
              "RGGB|GBRG|GRBG|BGGR");
    addChoice(app, "--image-order", o.raw.order, canopy::drivers::parseStereoOrder,
              "left-first|right-first");
    app.add_flag("--frame-info", o.raw.frameInfo, "raw frames carry a FRAME_INFO header");
    app.add_option("--threads", c.threads, "render threads")->check(integerIn(1, 64));
    app.add_flag("--bench", o.bench, "render without writing and print the frame rate");
    app.add_flag("--list-presets", o.listPresets, "print the preset names and exit");
    if (auto exit = cli.parse(argc, argv)) return exit;
    if (app.count("--focal-px") > 0 && !(c.focalPx > 0.0)) {
        return cli.usageError("--focal-px: must be > 0");
    }
    if (o.listPresets) {
        for (const auto& name : canopy::sim::presetNames()) std::printf("%s\n", name.c_str());
        return 0;
    }
    o.haveSeed = app.count("--seed") > 0;
    if (Status s = checkRequired(o); !s) return cli.usageError(s.error().message);
    return std::nullopt;
}

int run(const Options& o) {
    auto scene = canopy::sim::findPreset(o.config.preset, o.config.seed);
    if (!scene) {
        std::fprintf(stderr, "canopy-sim: --preset: %s\n", scene.error().message.c_str());
        return 2;
    }
    if (!o.ground.empty()) {
        auto g = canopy::sim::parseGroundKind(o.ground);
        if (!g) {
            std::fprintf(stderr, "canopy-sim: --ground: %s\n", g.error().message.c_str());
            return 2;
        }
        scene->ground = g.value();
    }
    auto renderer = canopy::sim::Renderer::create(o.config, scene.value());
    if (!renderer) {
        std::fprintf(stderr, "canopy-sim: --%s\n", renderer.error().message.c_str());
        return 2;
    }
    const auto start = std::chrono::steady_clock::now();
    const std::clock_t cpuStart = std::clock();
    auto progress = canopy::tools::ProgressMeter::forTerminal("frames", o.frames);
    if (o.bench) {
        canopy::sim::RenderedFrame frame;
        for (int i = 0; i < o.frames; ++i) {
            renderer->render(i, frame);
            progress.update(i + 1);
        }
    } else if (Status s = canopy::sim::writeSimSequence(renderer.value(), o.frames, o.output, o.raw,
                                                        [&](int n) { progress.update(n); });
               !s) {
        progress.finish();
        std::fprintf(stderr, "canopy-sim: %s\n", s.error().message.c_str());
        return 1;
    }
    progress.finish();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double cpuSeconds = static_cast<double>(std::clock() - cpuStart) / CLOCKS_PER_SEC;
    std::printf(
        "canopy-sim: %d frames %dx%d preset %s seed %u: %.2f s wall (%.2f frames/s, "
        "%d thread%s), %.2f s CPU (%.2f frames/CPU-s)%s\n",
        o.frames, o.config.widthPx, o.config.heightPx, o.config.preset.c_str(), o.config.seed,
        seconds, o.frames / seconds, o.config.threads, o.config.threads == 1 ? "" : "s", cpuSeconds,
        o.frames / cpuSeconds, o.bench ? " [bench: nothing written]" : "");
    return 0;
}

int mainImpl(int argc, char** argv) {
    Options o;
    if (auto exit = parseArgs(argc, argv, o)) return *exit;
    return run(o);
}

}  // namespace

int main(int argc, char** argv) {
    // Start-up edge: an exception becomes a message and exit 1.
    return canopy::tools::runMain("canopy-sim", [&] { return mainImpl(argc, argv); });
}
