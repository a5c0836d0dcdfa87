// canopy-replay: the offline runner. The same pipeline code as canopyd, frame
// by frame over a sequence, without DDS or pacing.
//
//   canopy-replay --input SEQ --output OUT [--config FILE] [--frames N] [--overlays]
//
// Writes OUT/labels/NNNNNN.png (8-bit class ids), OUT/disparity/NNNNNN.png
// (16-bit KITTI: d*256, left image, 0 = none) and OUT/timing.csv (per-stage
// milliseconds per frame) and OUT/trunks.csv (one row per detected trunk per
// frame: frame,u_min,u_max,depth_m,range_m,bearing_deg,diameter_m,confidence;
// depth_m is the camera depth f*B/d of the trunk's visible surface, which
// canopy-eval scores (tests/eval/README.md); range_m is the horizontal
// distance to the trunk's axis, as DDS Trunk.range_m). Accuracy is measured
// through this contract.
// --overlays also writes OUT/overlay/NNNNNN.png: the left image tinted by class.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "canopy/common/clock.h"
#include "canopy/drivers/replay_source.h"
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

struct Options {
    fs::path input;
    fs::path output;
    fs::path config;
    int frames = -1;
    bool overlays = false;
};

// Class colours (BGR) for overlays: ground green, trunk brown, water blue,
// obstacle red; unknown keeps the image.
void drawOverlay(const cv::Mat& leftBgr, const cv::Mat& labels, cv::Mat& out) {
    static const cv::Vec3b kColours[] = {
        {0, 0, 0}, {60, 200, 60}, {30, 80, 160}, {230, 120, 20}, {40, 40, 230}};
    constexpr int kClassCount = 5;
    constexpr float kTint = 0.45f;
    leftBgr.copyTo(out);
    for (int r = 0; r < out.rows; ++r) {
        const auto* l = labels.ptr<uint8_t>(r);
        auto* o = out.ptr<cv::Vec3b>(r);
        for (int c = 0; c < out.cols; ++c) {
            if (l[c] == 0 || l[c] >= kClassCount) continue;
            for (int k = 0; k < 3; ++k) {
                o[c][k] = cv::saturate_cast<uint8_t>((1.0f - kTint) * o[c][k] +
                                                     kTint * kColours[l[c]][k]);
            }
        }
    }
}

// One trunks.csv row per trunk object of frame `frame`.
void writeTrunks(int frame, const canopy::algo::FrameResult& result, std::ofstream& out) {
    for (int i = 0; i < result.trunkCount; ++i) {
        const canopy::algo::TrunkObject& t = result.trunks[static_cast<size_t>(i)];
        out << frame << ',' << t.uMinPx << ',' << t.uMaxPx << ',' << t.depthM << ',' << t.rangeM
            << ',' << t.bearingDeg << ',' << t.diameterM << ',' << t.confidence << '\n';
    }
}

constexpr const char* kSynopsis =
    "usage: canopy-replay --input SEQ --output OUT [--config FILE] [--frames N] [--overlays]\n";

int run(const Options& opt) {
    auto info = canopy::drivers::readSequenceInfo(opt.input);
    if (!info) {
        std::fprintf(stderr, "canopy-replay: %s\n", info.error().message.c_str());
        return kExitData;
    }
    canopy::service::ServiceConfig config;
    if (!opt.config.empty()) {
        auto loaded = canopy::service::loadConfig(opt.config);
        if (!loaded) {
            std::fprintf(stderr, "canopy-replay: %s\n", loaded.error().message.c_str());
            return kExitData;
        }
        config = std::move(loaded.value());
    }
    auto pc = canopy::service::makePipelineConfig(
        config, canopy::drivers::geometryFromSequence(info.value()));
    if (!pc) {
        std::fprintf(stderr, "canopy-replay: %s\n", pc.error().message.c_str());
        return kExitData;
    }
    cv::setNumThreads(0);  // same single-threaded execution as the daemon's perception thread
    auto pipeline = canopy::algo::Pipeline::create(pc.value());
    if (!pipeline) {
        std::fprintf(stderr, "canopy-replay: perception: %s\n", pipeline.error().message.c_str());
        return kExitData;
    }
    std::error_code ec;
    fs::create_directories(opt.output / "labels", ec);
    fs::create_directories(opt.output / "disparity", ec);
    if (opt.overlays) fs::create_directories(opt.output / "overlay", ec);
    if (ec) {
        std::fprintf(stderr, "canopy-replay: %s: %s\n", opt.output.c_str(), ec.message().c_str());
        return kExitData;
    }
    std::ofstream timing(opt.output / "timing.csv");
    timing << "frame";
    for (const canopy::Stage stage : canopy::algo::kPipelineStages) {
        timing << ',' << canopy::stageName(stage) << "_ms";
    }
    timing << ",total_ms,ground_valid,camera_height_m,camera_pitch_deg,horizon_row\n";
    std::ofstream trunks(opt.output / "trunks.csv");
    trunks << "frame,u_min,u_max,depth_m,range_m,bearing_deg,diameter_m,confidence\n";
    if (!timing || !trunks) {
        std::fprintf(stderr, "canopy-replay: %s: cannot write timing.csv/trunks.csv\n",
                     opt.output.c_str());
        return kExitData;
    }

    canopy::algo::FrameResult result;
    (*pipeline)->prepareResult(result);
    const int w = info->imageWidthPx;
    const int h = info->imageHeightPx;
    const int frames = opt.frames >= 0 ? std::min(opt.frames, info->frameCount) : info->frameCount;
    int faults = 0;
    cv::Mat disparity16;
    cv::Mat overlay;
    auto progress = canopy::tools::ProgressMeter::forTerminal("frames", frames);
    for (int f = 0; f < frames; ++f) {
        progress.update(f);
        auto left = canopy::drivers::readFrameImage(
            canopy::drivers::framePath(opt.input, SequenceStream::kLeft, f), w, h, CV_8UC3);
        auto right = canopy::drivers::readFrameImage(
            canopy::drivers::framePath(opt.input, SequenceStream::kRight, f), w, h, CV_8UC3);
        if (!left || !right) {
            std::fprintf(stderr, "canopy-replay: frame %d skipped: %s\n", f,
                         (!left ? left.error() : right.error()).message.c_str());
            ++faults;
            continue;
        }
        const int64_t t0 = canopy::monotonicNs();
        const canopy::FrameStatus st = (*pipeline)->process(*left, *right, result);
        const int64_t totalNs = canopy::monotonicNs() - t0;
        if (st != canopy::FrameStatus::kOk) {
            std::fprintf(stderr, "canopy-replay: frame %d: pipeline: %s\n", f,
                         canopy::toString(st));
            ++faults;
            continue;
        }
        cv::imwrite(
            (opt.output / canopy::drivers::framePath("", SequenceStream::kLabels, f)).string(),
            result.labels);
        if (opt.overlays) {
            drawOverlay(*left, result.labels, overlay);
            char name[32];
            std::snprintf(name, sizeof(name), "overlay/%06d.png", f);
            cv::imwrite((opt.output / name).string(), overlay);
        }
        canopy::drivers::encodeDisparityPng(result.disparityPx, disparity16);
        cv::imwrite(
            (opt.output / canopy::drivers::framePath("", SequenceStream::kDisparity, f)).string(),
            disparity16);
        writeTrunks(f, result, trunks);
        timing << f;
        for (const canopy::Stage stage : canopy::algo::kPipelineStages) {
            timing << ',' << static_cast<double>(result.stageNs[canopy::stageIndex(stage)]) * 1e-6;
        }
        timing << ',' << static_cast<double>(totalNs) * 1e-6 << ',' << (result.ground.valid ? 1 : 0)
               << ',' << result.ground.cameraHeightM << ',' << result.ground.cameraPitchDeg << ','
               << result.ground.horizonRow << '\n';
    }
    progress.update(frames);
    progress.finish();
    std::printf("canopy-replay: %d frames processed, %d skipped -> %s\n", frames - faults, faults,
                opt.output.c_str());
    return faults == frames && frames > 0 ? kExitData : kExitOk;
}

int runCommandLine(int argc, char** argv) {
    Options opt;
    canopy::tools::CommandLine cli("canopy-replay", kSynopsis,
                                   "Runs canopyd's pipeline frame by frame over a sequence and "
                                   "writes labels, disparity, timing.csv and trunks.csv.");
    CLI::App& app = cli.app();
    app.add_option("--input", opt.input, "the terrain-sequence/1 folder to replay")->required();
    app.add_option("--output", opt.output, "the folder to write")->required();
    app.add_option("--config", opt.config, "canopyd TOML config (default: built-in defaults)");
    app.add_option("--frames", opt.frames, "replay at most N frames")
        ->check(CLI::NonNegativeNumber);
    app.add_flag("--overlays", opt.overlays, "also write overlay/NNNNNN.png");
    if (auto exit = cli.parse(argc, argv)) return *exit;
    return run(opt);
}

}  // namespace

int main(int argc, char** argv) {
    return canopy::tools::runMain("canopy-replay", [&] { return runCommandLine(argc, argv); });
}
