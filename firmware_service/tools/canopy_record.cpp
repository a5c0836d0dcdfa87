// canopy-record: records any frame source the daemon can open (replay, the
// simulated Bumblebee2, the real camera) to a terrain-sequence/1 folder.
//
//   canopy-record --config FILE --output SEQ [--frames N] [--timeout-ms T]
//
// The source comes from the config's [source] table, exactly as canopyd
// opens it. The written sequence.yaml carries the source's rectified
// geometry and polarizer sides; timestamps.txt the capture times (us since
// the first frame). Frames that fail (timeouts, faults) are counted, not
// written; the recording is contiguous. Raw Bumblebee2 frames are not kept
// (the source does not expose its DMA buffers yet).
#include <cstdio>
#include <filesystem>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "canopy/common/clock.h"
#include "canopy/drivers/sequence.h"
#include "canopy/service/config.h"
#include "canopy/service/pipeline_factory.h"

namespace {

namespace fs = std::filesystem;
using canopy::drivers::SequenceStream;

constexpr int kExitOk = 0;
constexpr int kExitData = 1;
constexpr int kExitUsage = 2;
constexpr int kMaxConsecutiveFailures = 50;

struct Options {
    fs::path config;
    fs::path output;
    int frames = 100;
    int timeoutMs = 1000;
};

int usage(const std::string& why) {
    if (!why.empty()) std::fprintf(stderr, "canopy-record: %s\n", why.c_str());
    std::fputs("usage: canopy-record --config FILE --output SEQ [--frames N] [--timeout-ms T]\n",
               stderr);
    return kExitUsage;
}

canopy::drivers::SequenceInfo infoFor(const canopy::drivers::SourceGeometry& g, int frames) {
    canopy::drivers::SequenceInfo info;
    info.imageWidthPx = g.widthPx;
    info.imageHeightPx = g.heightPx;
    info.fps = g.fps;
    info.rectified = g.rectified;
    info.focalPx = g.focalPx;
    info.cxPx = g.cxPx;
    info.cyPx = g.cyPx;
    info.baselineM = g.baselineM;
    info.mountHeightM = g.mountHeightM;
    info.mountPitchDeg = g.mountPitchDeg;
    constexpr double kCrossedDeg = 90.0;
    info.polarizerLeftDeg = g.referenceIsLeft ? 0.0 : kCrossedDeg;
    info.polarizerRightDeg = g.referenceIsLeft ? kCrossedDeg : 0.0;
    info.frameCount = frames;
    info.K1 = g.K1;
    info.D1 = g.D1;
    info.K2 = g.K2;
    info.D2 = g.D2;
    info.R = g.R;
    info.T = g.T;
    return info;
}

int record(const Options& opt) {
    auto config = canopy::service::loadConfig(opt.config);
    if (!config) {
        std::fprintf(stderr, "canopy-record: %s\n", config.error().message.c_str());
        return kExitData;
    }
    auto source = canopy::service::makeSource(config.value());
    if (!source) {
        std::fprintf(stderr, "canopy-record: %s\n", source.error().message.c_str());
        return kExitData;
    }
    auto& src = *source.value();
    const auto& g = src.geometry();
    if (auto s = canopy::drivers::writeSequenceInfo(opt.output, infoFor(g, 0)); !s) {
        std::fprintf(stderr, "canopy-record: %s\n", s.error().message.c_str());
        return kExitData;
    }
    if (auto s = src.start(); !s) {
        std::fprintf(stderr, "canopy-record: %s\n", s.error().message.c_str());
        return kExitData;
    }
    canopy::drivers::StereoFrame frame;
    frame.allocate(g.widthPx, g.heightPx);
    std::vector<canopy::drivers::FrameTimestamp> stamps;
    int64_t firstNs = -1;
    int failures = 0;
    int consecutiveFailures = 0;
    while (static_cast<int>(stamps.size()) < opt.frames) {
        const auto st = src.read(frame, static_cast<int64_t>(opt.timeoutMs) * canopy::kNsPerMs);
        if (st == canopy::FrameStatus::kEndOfStream) break;
        if (st != canopy::FrameStatus::kOk) {
            ++failures;
            if (++consecutiveFailures >= kMaxConsecutiveFailures || src.fatal()) {
                std::fprintf(stderr, "canopy-record: source %s: %d reads failed in a row (%s)\n",
                             src.kind(), consecutiveFailures, canopy::toString(st));
                break;
            }
            continue;
        }
        consecutiveFailures = 0;
        const int index = static_cast<int>(stamps.size());
        if (firstNs < 0) firstNs = frame.captureMonoNs;
        const bool ok =
            cv::imwrite(
                canopy::drivers::framePath(opt.output, SequenceStream::kLeft, index).string(),
                frame.left) &&
            cv::imwrite(
                canopy::drivers::framePath(opt.output, SequenceStream::kRight, index).string(),
                frame.right);
        if (!ok) {
            std::fprintf(stderr, "canopy-record: %s: cannot write frame %d\n", opt.output.c_str(),
                         index);
            src.stop();
            return kExitData;
        }
        stamps.push_back({index, (frame.captureMonoNs - firstNs) / canopy::kNsPerUs});
    }
    src.stop();
    const int recorded = static_cast<int>(stamps.size());
    if (auto s = canopy::drivers::writeSequenceInfo(opt.output, infoFor(g, recorded)); !s) {
        std::fprintf(stderr, "canopy-record: %s\n", s.error().message.c_str());
        return kExitData;
    }
    if (auto s = canopy::drivers::writeTimestamps(opt.output, stamps); !s) {
        std::fprintf(stderr, "canopy-record: %s\n", s.error().message.c_str());
        return kExitData;
    }
    std::printf("canopy-record: %d frames from %s -> %s (%d failed reads, %llu source faults)\n",
                recorded, src.kind(), opt.output.c_str(), failures,
                static_cast<unsigned long long>(src.counters().faults.load()));
    return recorded > 0 ? kExitOk : kExitData;
}

}  // namespace

int main(int argc, char** argv) try {
    Options opt;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const bool hasValue = i + 1 < argc;
        if (a == "--config" && hasValue) {
            opt.config = argv[++i];
        } else if (a == "--output" && hasValue) {
            opt.output = argv[++i];
        } else if ((a == "--frames" || a == "--timeout-ms") && hasValue) {
            int v = 0;
            try {
                v = std::stoi(argv[++i]);
            } catch (...) {
                return usage(a + " needs a whole number");
            }
            if (v <= 0) return usage(a + " must be > 0");
            (a == "--frames" ? opt.frames : opt.timeoutMs) = v;
        } else if (a == "--help") {
            usage("");
            return kExitOk;
        } else {
            return usage("unknown or incomplete argument '" + a + "'");
        }
    }
    if (opt.config.empty() || opt.output.empty())
        return usage("--config and --output are required");
    return record(opt);
} catch (const std::exception& e) {
    std::fprintf(stderr, "canopy-record: %s\n", e.what());
    return kExitData;
}
