// canopy-sim: renders a polarized-stereo forest sequence with exact ground
// truth and writes it as terrain-sequence/1 (optionally with raw Bumblebee2
// frames). Usage: canopy-sim --help.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <exception>
#include <string>
#include <string_view>

#include "canopy/sim/renderer.h"
#include "canopy/sim/sim_sequence.h"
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
    "                  [--frame-info] [--threads N] [--bench] [--list-presets] [--help]\n"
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
    bool help = false;
};

Status parseInt(std::string_view name, const char* text, long lo, long hi, long& out) {
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(text, &end, 10);
    if (errno != 0 || end == text || *end != '\0' || v < lo || v > hi) {
        return Error{std::string(name) + ": expected an integer in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "], got '" + text + "'"};
    }
    out = v;
    return {};
}

Status parseDouble(std::string_view name, const char* text, double& out) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(text, &end);
    if (errno != 0 || end == text || *end != '\0' || !std::isfinite(v)) {
        return Error{std::string(name) + ": expected a number, got '" + text + "'"};
    }
    out = v;
    return {};
}

Status parseArgs(int argc, char** argv, Options& o) {
    for (int i = 1; i < argc; ++i) {
        const std::string_view a = argv[i];
        auto value = [&](const char*& v) -> Status {
            if (i + 1 >= argc) return Error{std::string(a) + ": missing value"};
            v = argv[++i];
            return {};
        };
        const char* v = nullptr;
        long n = 0;
        Status s;
        if (a == "--help" || a == "-h") {
            o.help = true;
        } else if (a == "--list-presets") {
            o.listPresets = true;
        } else if (a == "--raw") {
            o.raw.enabled = true;
        } else if (a == "--frame-info") {
            o.raw.frameInfo = true;
        } else if (a == "--bench") {
            o.bench = true;
        } else if (a == "--preset") {
            if (!(s = value(v))) return s;
            o.config.preset = v;
        } else if (a == "--output") {
            if (!(s = value(v))) return s;
            o.output = v;
        } else if (a == "--ground") {
            if (!(s = value(v))) return s;
            o.ground = v;
        } else if (a == "--seed") {
            if (!(s = value(v)) || !(s = parseInt(a, v, 0, 4294967295L, n))) return s;
            o.config.seed = static_cast<uint32_t>(n);
            o.haveSeed = true;
        } else if (a == "--frames") {
            if (!(s = value(v)) || !(s = parseInt(a, v, 1, 999999, n))) return s;
            o.frames = static_cast<int>(n);
        } else if (a == "--width") {
            if (!(s = value(v)) || !(s = parseInt(a, v, 16, 4096, n))) return s;
            o.config.widthPx = static_cast<int>(n);
        } else if (a == "--height") {
            if (!(s = value(v)) || !(s = parseInt(a, v, 16, 4096, n))) return s;
            o.config.heightPx = static_cast<int>(n);
        } else if (a == "--threads") {
            if (!(s = value(v)) || !(s = parseInt(a, v, 1, 64, n))) return s;
            o.config.threads = static_cast<int>(n);
        } else if (a == "--focal-px") {
            if (!(s = value(v)) || !(s = parseDouble(a, v, o.config.focalPx))) return s;
            if (!(o.config.focalPx > 0.0)) return Error{"--focal-px: must be > 0"};
        } else if (a == "--baseline-m") {
            if (!(s = value(v)) || !(s = parseDouble(a, v, o.config.baselineM))) return s;
        } else if (a == "--fps") {
            if (!(s = value(v)) || !(s = parseDouble(a, v, o.config.fps))) return s;
        } else if (a == "--speed-mps") {
            if (!(s = value(v)) || !(s = parseDouble(a, v, o.config.speedMps))) return s;
        } else if (a == "--mount-height-m") {
            if (!(s = value(v)) || !(s = parseDouble(a, v, o.config.mountHeightM))) return s;
        } else if (a == "--mount-pitch-deg") {
            if (!(s = value(v)) || !(s = parseDouble(a, v, o.config.mountPitchDeg))) return s;
        } else if (a == "--polarizer-left-deg") {
            if (!(s = value(v)) || !(s = parseDouble(a, v, o.config.polarizerLeftDeg))) return s;
        } else if (a == "--polarizer-right-deg") {
            if (!(s = value(v)) || !(s = parseDouble(a, v, o.config.polarizerRightDeg))) return s;
        } else if (a == "--bayer") {
            if (!(s = value(v))) return s;
            auto p = canopy::drivers::parseBayerPattern(v);
            if (!p) return Error{"--bayer: " + p.error().message};
            o.raw.pattern = p.value();
        } else if (a == "--image-order") {
            if (!(s = value(v))) return s;
            auto p = canopy::drivers::parseStereoOrder(v);
            if (!p) return Error{"--image-order: " + p.error().message};
            o.raw.order = p.value();
        } else {
            return Error{std::string(a) + ": unknown argument (see --help)"};
        }
    }
    return {};
}

Status checkRequired(const Options& o) {
    if (!o.haveSeed) return Error{"--seed: required"};
    if (o.frames <= 0) return Error{"--frames: required (>= 1)"};
    if (!o.bench && o.output.empty()) return Error{"--output: required"};
    return {};
}

int run(const Options& o) {
    auto scene = canopy::sim::findPreset(o.config.preset);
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
    if (Status s = parseArgs(argc, argv, o); !s) {
        std::fprintf(stderr, "canopy-sim: %s\n%s", s.error().message.c_str(), kUsage);
        return 2;
    }
    if (o.help) {
        std::printf("%s", kUsage);
        return 0;
    }
    if (o.listPresets) {
        for (const auto& name : canopy::sim::presetNames()) std::printf("%s\n", name.c_str());
        return 0;
    }
    if (Status s = checkRequired(o); !s) {
        std::fprintf(stderr, "canopy-sim: %s\n%s", s.error().message.c_str(), kUsage);
        return 2;
    }
    return run(o);
}

}  // namespace

int main(int argc, char** argv) {
    try {
        return mainImpl(argc, argv);
    } catch (const std::exception& e) {  // start-up edge: turn into a message
        std::fprintf(stderr, "canopy-sim: %s\n", e.what());
        return 1;
    }
}
