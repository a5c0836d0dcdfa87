// canopy-record: records any frame source the daemon can open (replay, the
// simulated Bumblebee2, the real camera) to a terrain-sequence/1 folder.
//
//   canopy-record --config FILE --output SEQ [--frames N] [--timeout-ms T] [--keep-raw]
//   canopy-record --from-raw SEQ --output OUT
//
// The source comes from the config's [source] table, exactly as canopyd
// opens it. The written sequence.yaml carries the source's geometry and
// polarizer sides; timestamps.txt the capture times (us since the first
// frame). Frames that fail (timeouts, faults) are counted, not written; the
// recording is contiguous.
//
// --keep-raw (sim and dc1394 sources): also keeps each frame exactly as the
// camera delivered it (interleaved RAW16/MONO16, FRAME_INFO header
// included) in the extension folder SEQ/raw/ (raw.yaml + NNNNNN.raw, the
// layout of canopy-sim --raw, drivers/README.md), plus SEQ/raw/frame_info.txt
// ("<frame index> <FRAME_INFO counter> <cycle time> <gain dB> <shutter ms>").
// terrain-sequence/1 readers ignore the folder; the sim camera can serve it.
//
// --from-raw: converts SEQ/raw/ back to the left/right pair with the driver's
// own conversion (convertStereoFrame) into a new sequence OUT, with SEQ's
// sequence.yaml and timestamps: OUT's pair equals SEQ's pair bit for bit.
#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "canopy/common/clock.h"
#include "canopy/drivers/bumblebee2_source.h"
#include "canopy/drivers/bumblebee_raw.h"
#include "canopy/drivers/sequence.h"
#include "canopy/service/config.h"
#include "canopy/service/pipeline_factory.h"
#include "canopy/tools/cli.h"
#include "canopy/tools/progress.h"

namespace {

namespace fs = std::filesystem;
using canopy::drivers::SequenceStream;

using canopy::tools::kExitData;
using canopy::tools::kExitOk;

constexpr int kMaxConsecutiveFailures = 50;

struct Options {
    fs::path config;
    fs::path output;
    int frames = 100;
    int timeoutMs = 1000;
    bool keepRaw = false;
    fs::path fromRaw;
};

constexpr const char* kSynopsis =
    "usage: canopy-record --config FILE --output SEQ [--frames N] [--timeout-ms T] [--keep-raw]\n"
    "       canopy-record --from-raw SEQ --output OUT\n";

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

// The raw frame of the last read, and its decoded FRAME_INFO line.
bool keepRawFrame(const fs::path& output, int index,
                  const canopy::drivers::Bumblebee2Source& camera,
                  const canopy::drivers::StereoFrame& frame, std::ofstream& frameInfoLog) {
    const std::vector<uint8_t>& raw = camera.lastRawFrame();
    if (auto st = canopy::drivers::writeRawFrame(output, index, raw.data(), raw.size()); !st) {
        std::fprintf(stderr, "canopy-record: %s\n", st.error().message.c_str());
        return false;
    }
    canopy::drivers::EmbeddedFrameInfo info;
    const bool haveInfo =
        camera.rawFormat().frameInfo &&
        canopy::drivers::readFrameInfo(raw.data(), raw.size(), info) == canopy::FrameStatus::kOk;
    char line[128];
    std::snprintf(line, sizeof(line), "%d %s %08" PRIx32 " %.3f %.4f\n", index,
                  haveInfo ? std::to_string(info.frameCounter).c_str() : "-",
                  haveInfo ? info.cycleTime : 0U, static_cast<double>(frame.gainDb),
                  static_cast<double>(frame.shutterMs));
    frameInfoLog << line;
    if (!frameInfoLog) {
        std::fprintf(stderr, "canopy-record: %s/raw/frame_info.txt: write failed\n",
                     output.c_str());
        return false;
    }
    return true;
}

// --from-raw: SEQ/raw/ -> OUT/left, OUT/right through the driver's conversion.
int fromRaw(const Options& opt) {
    auto info = canopy::drivers::readSequenceInfo(opt.fromRaw);
    if (!info) {
        std::fprintf(stderr, "canopy-record: %s\n", info.error().message.c_str());
        return kExitData;
    }
    auto format = canopy::drivers::readRawFramesInfo(opt.fromRaw);
    if (!format) {
        std::fprintf(stderr, "canopy-record: %s\n", format.error().message.c_str());
        return kExitData;
    }
    if (format->widthPx != info->imageWidthPx || format->heightPx != info->imageHeightPx) {
        std::fprintf(stderr, "canopy-record: %s: raw frames are %dx%d, sequence.yaml says %dx%d\n",
                     canopy::drivers::rawFramesInfoPath(opt.fromRaw).c_str(), format->widthPx,
                     format->heightPx, info->imageWidthPx, info->imageHeightPx);
        return kExitData;
    }
    auto stamps = canopy::drivers::readTimestamps(opt.fromRaw);
    if (!stamps) {
        std::fprintf(stderr, "canopy-record: %s\n", stamps.error().message.c_str());
        return kExitData;
    }
    if (auto s = canopy::drivers::writeSequenceInfo(opt.output, *info); !s) {
        std::fprintf(stderr, "canopy-record: %s\n", s.error().message.c_str());
        return kExitData;
    }
    std::vector<uint8_t> raw;
    cv::Mat leftBayer, rightBayer, left, right;
    auto progress = canopy::tools::ProgressMeter::forTerminal("frames", info->frameCount);
    for (int i = 0; i < info->frameCount; ++i) {
        progress.update(i);
        if (auto s = canopy::drivers::readRawFrame(opt.fromRaw, i, *format, raw); !s) {
            std::fprintf(stderr, "canopy-record: %s\n", s.error().message.c_str());
            return kExitData;
        }
        (void)canopy::drivers::convertStereoFrame(raw.data(), raw.size(), *format, leftBayer,
                                                  rightBayer, left, right);
        if (!cv::imwrite(canopy::drivers::framePath(opt.output, SequenceStream::kLeft, i).string(),
                         left) ||
            !cv::imwrite(canopy::drivers::framePath(opt.output, SequenceStream::kRight, i).string(),
                         right)) {
            std::fprintf(stderr, "canopy-record: %s: cannot write frame %d\n", opt.output.c_str(),
                         i);
            return kExitData;
        }
    }
    progress.update(info->frameCount);
    progress.finish();
    if (auto s = canopy::drivers::writeTimestamps(opt.output, *stamps); !s) {
        std::fprintf(stderr, "canopy-record: %s\n", s.error().message.c_str());
        return kExitData;
    }
    std::printf("canopy-record: %d raw frames from %s -> %s\n", info->frameCount,
                opt.fromRaw.c_str(), opt.output.c_str());
    return info->frameCount > 0 ? kExitOk : kExitData;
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
    auto* camera = dynamic_cast<canopy::drivers::Bumblebee2Source*>(&src);
    if (opt.keepRaw && camera == nullptr) {
        std::fprintf(stderr,
                     "canopy-record: --keep-raw: source kind '%s' delivers no raw camera frames "
                     "(use source.kind = \"sim\" or \"dc1394\")\n",
                     src.kind());
        return kExitData;
    }
    if (opt.keepRaw) camera->keepRawFrames();
    if (auto s = canopy::drivers::writeSequenceInfo(opt.output, infoFor(g, 0)); !s) {
        std::fprintf(stderr, "canopy-record: %s\n", s.error().message.c_str());
        return kExitData;
    }
    if (auto s = src.start(); !s) {
        std::fprintf(stderr, "canopy-record: %s\n", s.error().message.c_str());
        return kExitData;
    }
    std::ofstream frameInfoLog;
    if (opt.keepRaw) {
        if (auto st = canopy::drivers::writeRawFramesInfo(opt.output, camera->rawFormat()); !st) {
            std::fprintf(stderr, "canopy-record: %s\n", st.error().message.c_str());
            src.stop();
            return kExitData;
        }
        frameInfoLog.open(opt.output / "raw" / "frame_info.txt", std::ios::trunc);
        frameInfoLog << "# frame_index frame_info_counter cycle_time_hex gain_db shutter_ms\n";
    }
    canopy::drivers::StereoFrame frame;
    frame.allocate(g.widthPx, g.heightPx);
    std::vector<canopy::drivers::FrameTimestamp> stamps;
    int64_t firstNs = -1;
    int failures = 0;
    int consecutiveFailures = 0;
    auto progress = canopy::tools::ProgressMeter::forTerminal("frames", opt.frames);
    while (static_cast<int>(stamps.size()) < opt.frames) {
        progress.update(static_cast<int>(stamps.size()));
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
        if (opt.keepRaw && !keepRawFrame(opt.output, index, *camera, frame, frameInfoLog)) {
            src.stop();
            return kExitData;
        }
        stamps.push_back({index, (frame.captureMonoNs - firstNs) / canopy::kNsPerUs});
    }
    src.stop();
    const int recorded = static_cast<int>(stamps.size());
    progress.update(recorded);
    progress.finish();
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

int runCommandLine(int argc, char** argv) {
    Options opt;
    canopy::tools::CommandLine cli("canopy-record", kSynopsis,
                                   "Records the frame source of a canopyd config to a "
                                   "terrain-sequence/1 folder, or converts its raw/ frames back.");
    CLI::App& app = cli.app();
    app.add_option("--config", opt.config, "canopyd TOML config whose [source] is recorded");
    app.add_option("--output", opt.output, "the sequence folder to write")->required();
    app.add_option("--frames", opt.frames, "frames to record (default 100)")
        ->check(CLI::PositiveNumber);
    app.add_option("--timeout-ms", opt.timeoutMs, "wait per frame (default 1000)")
        ->check(CLI::PositiveNumber);
    app.add_flag("--keep-raw", opt.keepRaw, "also keep the camera's raw frames in SEQ/raw/");
    app.add_option("--from-raw", opt.fromRaw, "convert SEQ/raw/ to a new sequence OUT")
        ->excludes("--config", "--keep-raw");
    if (auto exit = cli.parse(argc, argv)) return *exit;
    if (!opt.fromRaw.empty()) return fromRaw(opt);
    if (opt.config.empty()) return cli.usageError("--config and --output are required");
    return record(opt);
}

}  // namespace

int main(int argc, char** argv) {
    return canopy::tools::runMain("canopy-record", [&] { return runCommandLine(argc, argv); });
}
