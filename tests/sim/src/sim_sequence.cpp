// Writes canopy-sim output as terrain-sequence/1 (+ optional raw frames).
#include "canopy/sim/sim_sequence.h"

#include <cstdio>
#include <fstream>
#include <system_error>
#include <vector>

#include <opencv2/imgcodecs.hpp>

namespace canopy::sim {
namespace fs = std::filesystem;

namespace {

constexpr const char* kRawFolder = "raw";
constexpr const char* kRawInfoFile = "raw.yaml";
constexpr const char* kRawFormat = "bumblebee2-format7-mode3-raw16";

Status writePng(const fs::path& path, const cv::Mat& image) {
    try {
        if (!cv::imwrite(path.string(), image)) return Error{path.string() + ": write failed"};
    } catch (const cv::Exception& e) {
        return Error{path.string() + ": write failed: " + e.what()};
    }
    return {};
}

Status writeRawInfo(const fs::path& sequenceDir, const drivers::SequenceInfo& info,
                    const RawOutputOptions& raw) {
    const fs::path file = sequenceDir / kRawFolder / kRawInfoFile;
    try {
        cv::FileStorage out(file.string(), cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
        if (!out.isOpened()) return Error{file.string() + ": cannot open for writing"};
        out << "format" << kRawFormat;
        out << "width" << info.imageWidthPx << "height" << info.imageHeightPx;
        out << "bytes_per_frame"
            << static_cast<int>(
                   drivers::rawStereoFrameBytes(info.imageWidthPx, info.imageHeightPx));
        out << "bayer_pattern" << drivers::toString(raw.pattern);
        out << "image_order" << drivers::toString(raw.order);
        out << "frame_info" << (raw.frameInfo ? 1 : 0);
        out << "frame_info_layout"
            << "bytes 0-3 cycle time (BE u32: 7b sec, 13b cycle, 12b offset); bytes 4-7 frame "
               "counter (BE u32)";
    } catch (const cv::Exception& e) {
        return Error{file.string() + ": write failed: " + e.what()};
    }
    return {};
}

// Mosaics and interleaves one rendered pair into a raw frame file.
class RawWriter {
  public:
    RawWriter(const fs::path& dir, const RawOutputOptions& options)
        : dir_(dir), options_(options) {}

    Status write(const RenderedFrame& frame) {
        drivers::mosaic(frame.left, options_.pattern, leftBayer_);
        drivers::mosaic(frame.right, options_.pattern, rightBayer_);
        drivers::interleaveStereo(leftBayer_, rightBayer_, options_.order, raw_);
        const size_t bytes = raw_.total() * raw_.elemSize();
        if (options_.frameInfo) {
            const drivers::EmbeddedFrameInfo info{drivers::cycleTimeFromUs(frame.captureUs),
                                                  static_cast<uint32_t>(frame.frameIndex)};
            drivers::embedFrameInfo(info, raw_.ptr<uint8_t>(0), bytes);
        }
        const fs::path path = rawFramePath(dir_, frame.frameIndex);
        std::ofstream out(path, std::ios::binary);
        out.write(reinterpret_cast<const char*>(raw_.ptr<uint8_t>(0)),
                  static_cast<std::streamsize>(bytes));
        if (!out) return Error{path.string() + ": write failed"};
        return {};
    }

  private:
    fs::path dir_;
    RawOutputOptions options_;
    cv::Mat leftBayer_, rightBayer_, raw_;
};

}  // namespace

fs::path rawFramePath(const fs::path& sequenceDir, int frameIndex) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.raw", frameIndex);
    return sequenceDir / kRawFolder / name;
}

Status writeSimSequence(Renderer& renderer, int frameCount, const fs::path& sequenceDir,
                        const RawOutputOptions& raw, const FramesWritten& onFrameWritten) {
    if (frameCount < 1) return Error{"frames: must be >= 1"};
    const drivers::SequenceInfo info = renderer.sequenceInfo(frameCount);
    if (Status s = drivers::writeSequenceInfo(sequenceDir, info); !s) return s;
    if (raw.enabled) {
        std::error_code ec;
        fs::create_directories(sequenceDir / kRawFolder, ec);
        if (ec) return Error{(sequenceDir / kRawFolder).string() + ": " + ec.message()};
        if (Status s = writeRawInfo(sequenceDir, info, raw); !s) return s;
    }
    RawWriter rawWriter(sequenceDir, raw);
    RenderedFrame frame;
    cv::Mat disparity16;
    std::vector<drivers::FrameTimestamp> stamps;
    stamps.reserve(static_cast<size_t>(frameCount));
    using drivers::SequenceStream;
    for (int i = 0; i < frameCount; ++i) {
        renderer.render(i, frame);
        drivers::encodeDisparityPng(frame.disparityPx, disparity16);
        const std::pair<SequenceStream, const cv::Mat*> outputs[] = {
            {SequenceStream::kLeft, &frame.left},
            {SequenceStream::kRight, &frame.right},
            {SequenceStream::kLabels, &frame.labels},
            {SequenceStream::kDisparity, &disparity16}};
        for (const auto& [stream, image] : outputs) {
            if (Status s = writePng(drivers::framePath(sequenceDir, stream, i), *image); !s) {
                return s;
            }
        }
        if (raw.enabled) {
            if (Status s = rawWriter.write(frame); !s) return s;
        }
        stamps.push_back({i, frame.captureUs});
        if (onFrameWritten) onFrameWritten(i + 1);
    }
    return drivers::writeTimestamps(sequenceDir, stamps);
}

}  // namespace canopy::sim
