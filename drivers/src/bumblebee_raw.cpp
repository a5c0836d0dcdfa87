// Bumblebee2 RAW16 stereo layout and conversions. See bumblebee_raw.h.
#include "canopy/drivers/bumblebee_raw.h"

#include <cmath>
#include <cstdio>
#include <fstream>

#include <opencv2/core/persistence.hpp>
#include <opencv2/imgproc.hpp>

namespace canopy::drivers {
namespace {

// Colour channel index (BGR) at tile position (row parity, column parity).
struct Tile {
    int channel[2][2];
};

constexpr int kB = 0;
constexpr int kG = 1;
constexpr int kR = 2;

Tile tileOf(BayerPattern pattern) {
    switch (pattern) {
        case BayerPattern::kRggb:
            return {{{kR, kG}, {kG, kB}}};
        case BayerPattern::kGbrg:
            return {{{kG, kB}, {kR, kG}}};
        case BayerPattern::kGrbg:
            return {{{kG, kR}, {kB, kG}}};
        case BayerPattern::kBggr:
            return {{{kB, kG}, {kG, kR}}};
    }
    return {{{kR, kG}, {kG, kB}}};
}

// IEEE-1394 cycle timer: 8000 cycles/s, 3072 offset ticks per cycle, 7-bit seconds.
constexpr int64_t kCyclesPerS = 8000;
constexpr int64_t kTicksPerCycle = 3072;
constexpr int64_t kTicksPerS = kCyclesPerS * kTicksPerCycle;  // 24.576 MHz
constexpr int64_t kSecondsWrap = 128;
constexpr double kUsPerS = 1e6;
constexpr int kSecondsShift = 25;
constexpr int kCycleShift = 12;
constexpr uint32_t kCycleMask = 0x1FFFU;
constexpr uint32_t kOffsetMask = 0xFFFU;
constexpr uint32_t kSecondsMask = 0x7FU;

void writeBigEndian32(uint32_t value, uint8_t* out) {
    out[0] = static_cast<uint8_t>(value >> 24);
    out[1] = static_cast<uint8_t>(value >> 16);
    out[2] = static_cast<uint8_t>(value >> 8);
    out[3] = static_cast<uint8_t>(value);
}

uint32_t readBigEndian32(const uint8_t* in) {
    return (static_cast<uint32_t>(in[0]) << 24) | (static_cast<uint32_t>(in[1]) << 16) |
           (static_cast<uint32_t>(in[2]) << 8) | static_cast<uint32_t>(in[3]);
}

}  // namespace

Result<BayerPattern> parseBayerPattern(std::string_view name) {
    if (name == "RGGB") return BayerPattern::kRggb;
    if (name == "GBRG") return BayerPattern::kGbrg;
    if (name == "GRBG") return BayerPattern::kGrbg;
    if (name == "BGGR") return BayerPattern::kBggr;
    return Error{"bayer pattern '" + std::string(name) + "': expected RGGB, GBRG, GRBG or BGGR"};
}

const char* toString(BayerPattern pattern) {
    switch (pattern) {
        case BayerPattern::kRggb:
            return "RGGB";
        case BayerPattern::kGbrg:
            return "GBRG";
        case BayerPattern::kGrbg:
            return "GRBG";
        case BayerPattern::kBggr:
            return "BGGR";
    }
    return "RGGB";
}

Result<BayerPattern> bayerPatternFromRegister(uint32_t value) {
    const char ascii[5] = {static_cast<char>(value >> 24), static_cast<char>(value >> 16),
                           static_cast<char>(value >> 8), static_cast<char>(value), '\0'};
    auto parsed = parseBayerPattern(ascii);
    if (!parsed) return Error{"BAYER_TILE_MAPPING register: not a colour tile (mono camera?)"};
    return parsed;
}

Result<StereoOrder> parseStereoOrder(std::string_view name) {
    if (name == "left-first") return StereoOrder::kLeftFirst;
    if (name == "right-first") return StereoOrder::kRightFirst;
    return Error{"image order '" + std::string(name) + "': expected left-first or right-first"};
}

const char* toString(StereoOrder order) {
    return order == StereoOrder::kLeftFirst ? "left-first" : "right-first";
}

int openCvBayerToBgrCode(BayerPattern pattern) {
    switch (pattern) {
        case BayerPattern::kRggb:
            return cv::COLOR_BayerBG2BGR;
        case BayerPattern::kGbrg:
            return cv::COLOR_BayerGR2BGR;
        case BayerPattern::kGrbg:
            return cv::COLOR_BayerGB2BGR;
        case BayerPattern::kBggr:
            return cv::COLOR_BayerRG2BGR;
    }
    return cv::COLOR_BayerBG2BGR;
}

FrameStatus mosaic(const cv::Mat& bgr, BayerPattern pattern, cv::Mat& bayer8u) {
    if (bgr.empty() || bgr.type() != CV_8UC3) return FrameStatus::kBadInput;
    bayer8u.create(bgr.size(), CV_8UC1);
    const Tile tile = tileOf(pattern);
    for (int r = 0; r < bgr.rows; ++r) {
        const uint8_t* src = bgr.ptr<uint8_t>(r);
        uint8_t* dst = bayer8u.ptr<uint8_t>(r);
        const int* rowChannels = tile.channel[r & 1];
        for (int c = 0; c < bgr.cols; ++c) dst[c] = src[3 * c + rowChannels[c & 1]];
    }
    return FrameStatus::kOk;
}

FrameStatus interleaveStereo(const cv::Mat& leftBayer8u, const cv::Mat& rightBayer8u,
                             StereoOrder order, cv::Mat& raw16) {
    if (leftBayer8u.empty() || leftBayer8u.type() != CV_8UC1 || rightBayer8u.type() != CV_8UC1 ||
        leftBayer8u.size() != rightBayer8u.size()) {
        return FrameStatus::kBadInput;
    }
    raw16.create(leftBayer8u.size(), CV_8UC2);
    const cv::Mat& even = order == StereoOrder::kLeftFirst ? leftBayer8u : rightBayer8u;
    const cv::Mat& odd = order == StereoOrder::kLeftFirst ? rightBayer8u : leftBayer8u;
    for (int r = 0; r < raw16.rows; ++r) {
        const uint8_t* e = even.ptr<uint8_t>(r);
        const uint8_t* o = odd.ptr<uint8_t>(r);
        uint8_t* dst = raw16.ptr<uint8_t>(r);
        const auto cols = static_cast<size_t>(raw16.cols);
        for (size_t c = 0; c < cols; ++c) {
            dst[2 * c] = e[c];
            dst[2 * c + 1] = o[c];
        }
    }
    return FrameStatus::kOk;
}

FrameStatus deinterlaceStereo(const uint8_t* raw, int widthPx, int heightPx, StereoOrder order,
                              cv::Mat& leftBayer8u, cv::Mat& rightBayer8u) {
    if (raw == nullptr || widthPx <= 0 || heightPx <= 0) return FrameStatus::kBadInput;
    leftBayer8u.create(heightPx, widthPx, CV_8UC1);
    rightBayer8u.create(heightPx, widthPx, CV_8UC1);
    cv::Mat& even = order == StereoOrder::kLeftFirst ? leftBayer8u : rightBayer8u;
    cv::Mat& odd = order == StereoOrder::kLeftFirst ? rightBayer8u : leftBayer8u;
    const size_t rowBytes = static_cast<size_t>(widthPx) * 2U;
    for (int r = 0; r < heightPx; ++r) {
        const uint8_t* src = raw + static_cast<size_t>(r) * rowBytes;
        uint8_t* e = even.ptr<uint8_t>(r);
        uint8_t* o = odd.ptr<uint8_t>(r);
        for (size_t c = 0; c < static_cast<size_t>(widthPx); ++c) {
            e[c] = src[2 * c];
            o[c] = src[2 * c + 1];
        }
    }
    return FrameStatus::kOk;
}

FrameStatus debayer(const cv::Mat& bayer8u, BayerPattern pattern, cv::Mat& bgr) {
    if (bayer8u.empty() || bayer8u.type() != CV_8UC1) return FrameStatus::kBadInput;
    bgr.create(bayer8u.size(), CV_8UC3);
    cv::cvtColor(bayer8u, bgr, openCvBayerToBgrCode(pattern));
    return FrameStatus::kOk;
}

uint32_t cycleTimeFromUs(int64_t captureUs) {
    const auto usPerS = static_cast<int64_t>(kUsPerS);
    int64_t seconds = captureUs / usPerS;
    int64_t remUs = captureUs % usPerS;
    if (remUs < 0) {
        remUs += usPerS;
        seconds -= 1;
    }
    const int64_t ticks = remUs * kTicksPerS / usPerS;
    const auto cycle = static_cast<uint32_t>(ticks / kTicksPerCycle);
    const auto offset = static_cast<uint32_t>(ticks % kTicksPerCycle);
    const auto sec =
        static_cast<uint32_t>(((seconds % kSecondsWrap) + kSecondsWrap) % kSecondsWrap);
    return (sec << kSecondsShift) | ((cycle & kCycleMask) << kCycleShift) | (offset & kOffsetMask);
}

double cycleTimeToUs(uint32_t cycleTime) {
    const uint32_t sec = (cycleTime >> kSecondsShift) & kSecondsMask;
    const uint32_t cycle = (cycleTime >> kCycleShift) & kCycleMask;
    const uint32_t offset = cycleTime & kOffsetMask;
    const double ticks = static_cast<double>(cycle) * kTicksPerCycle + offset;
    return sec * kUsPerS + ticks * kUsPerS / static_cast<double>(kTicksPerS);
}

double cycleTimeDeltaUs(uint32_t later, uint32_t earlier) {
    const double wrapUs = static_cast<double>(kSecondsWrap) * kUsPerS;
    double delta = cycleTimeToUs(later) - cycleTimeToUs(earlier);
    if (delta < 0.0) delta += wrapUs;
    return delta;
}

FrameStatus embedFrameInfo(const EmbeddedFrameInfo& info, uint8_t* raw, size_t rawBytes) {
    if (raw == nullptr || rawBytes < kFrameInfoBytes) return FrameStatus::kBadInput;
    writeBigEndian32(info.cycleTime, raw);
    writeBigEndian32(info.frameCounter, raw + 4);
    return FrameStatus::kOk;
}

FrameStatus readFrameInfo(const uint8_t* raw, size_t rawBytes, EmbeddedFrameInfo& info) {
    if (raw == nullptr || rawBytes < kFrameInfoBytes) return FrameStatus::kBadInput;
    info.cycleTime = readBigEndian32(raw);
    info.frameCounter = readBigEndian32(raw + 4);
    return FrameStatus::kOk;
}

// ---- whole-frame conversion -------------------------------------------------

namespace {
// The header overwrites the first pixels of row 0 of each sensor: copy the
// next pixels of the same Bayer parity over them so the corner stays plausible.
void patchHeaderPixels(cv::Mat& bayer) {
    constexpr int kHeaderPixels = static_cast<int>(kFrameInfoBytes / 2);  // per sensor
    auto* row = bayer.ptr<uint8_t>(0);
    for (int c = 0; c < kHeaderPixels && c + kHeaderPixels < bayer.cols; ++c) {
        row[c] = row[c + kHeaderPixels];
    }
}
}  // namespace

FrameStatus convertStereoFrame(const uint8_t* raw, size_t rawBytes, const RawFrameFormat& format,
                               cv::Mat& leftBayer8u, cv::Mat& rightBayer8u, cv::Mat& leftBgr,
                               cv::Mat& rightBgr) {
    if (raw == nullptr || rawBytes < rawStereoFrameBytes(format.widthPx, format.heightPx)) {
        return FrameStatus::kBadInput;
    }
    const FrameStatus split = deinterlaceStereo(raw, format.widthPx, format.heightPx, format.order,
                                                leftBayer8u, rightBayer8u);
    if (split != FrameStatus::kOk) return split;
    if (format.frameInfo) {
        patchHeaderPixels(leftBayer8u);
        patchHeaderPixels(rightBayer8u);
    }
    if (format.mono) {
        cv::cvtColor(leftBayer8u, leftBgr, cv::COLOR_GRAY2BGR);
        cv::cvtColor(rightBayer8u, rightBgr, cv::COLOR_GRAY2BGR);
        return FrameStatus::kOk;
    }
    const FrameStatus left = debayer(leftBayer8u, format.pattern, leftBgr);
    return left != FrameStatus::kOk ? left : debayer(rightBayer8u, format.pattern, rightBgr);
}

// ---- raw-frame extension folder ----------------------------------------------

namespace {
constexpr const char* kRawFolder = "raw";
constexpr const char* kRawInfoFile = "raw.yaml";
constexpr const char* kRaw16 = "RAW16";
constexpr const char* kMono16 = "MONO16";
}  // namespace

std::filesystem::path rawFramesInfoPath(const std::filesystem::path& sequenceDir) {
    return sequenceDir / kRawFolder / kRawInfoFile;
}

std::filesystem::path rawFramePath(const std::filesystem::path& sequenceDir, int frameIndex) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.raw", frameIndex);
    return sequenceDir / kRawFolder / name;
}

Status writeRawFramesInfo(const std::filesystem::path& sequenceDir, const RawFrameFormat& format) {
    const std::filesystem::path file = rawFramesInfoPath(sequenceDir);
    std::error_code ec;
    std::filesystem::create_directories(file.parent_path(), ec);
    if (ec) return Error{file.parent_path().string() + ": " + ec.message()};
    try {
        cv::FileStorage out(file.string(), cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
        if (!out.isOpened()) return Error{file.string() + ": cannot open for writing"};
        out << "format" << kRawFramesFormat;
        out << "width" << format.widthPx << "height" << format.heightPx;
        out << "bytes_per_frame"
            << static_cast<int>(rawStereoFrameBytes(format.widthPx, format.heightPx));
        out << "color_coding" << (format.mono ? kMono16 : kRaw16);
        out << "bayer_pattern" << toString(format.pattern);
        out << "image_order" << toString(format.order);
        out << "frame_info" << (format.frameInfo ? 1 : 0);
        out << "frame_info_layout"
            << "bytes 0-3 cycle time (BE u32: 7b sec, 13b cycle, 12b offset); bytes 4-7 frame "
               "counter (BE u32)";
    } catch (const cv::Exception& e) {
        return Error{file.string() + ": write failed: " + e.what()};
    }
    return {};
}

Result<RawFrameFormat> readRawFramesInfo(const std::filesystem::path& sequenceDir) {
    const std::filesystem::path file = rawFramesInfoPath(sequenceDir);
    cv::FileStorage in;
    try {
        if (!in.open(file.string(), cv::FileStorage::READ)) {
            return Error{file.string() + ": cannot open (no raw frames kept?)"};
        }
    } catch (const cv::Exception& e) {
        return Error{file.string() + ": not an OpenCV YAML file: " + e.what()};
    }
    if (static_cast<std::string>(in["format"]) != kRawFramesFormat) {
        return Error{file.string() + ": key 'format' must be " + kRawFramesFormat};
    }
    RawFrameFormat f;
    f.widthPx = static_cast<int>(in["width"]);
    f.heightPx = static_cast<int>(in["height"]);
    if (f.widthPx <= 0 || f.heightPx <= 0) return Error{file.string() + ": width/height missing"};
    const std::string coding =
        in["color_coding"].empty() ? kRaw16 : static_cast<std::string>(in["color_coding"]);
    if (coding != kRaw16 && coding != kMono16) {
        return Error{file.string() + ": key 'color_coding' must be RAW16 or MONO16"};
    }
    f.mono = coding == kMono16;
    auto pattern = parseBayerPattern(static_cast<std::string>(in["bayer_pattern"]));
    if (!pattern) return Error{file.string() + ": bayer_pattern: " + pattern.error().message};
    f.pattern = *pattern;
    auto order = parseStereoOrder(static_cast<std::string>(in["image_order"]));
    if (!order) return Error{file.string() + ": image_order: " + order.error().message};
    f.order = *order;
    f.frameInfo = static_cast<int>(in["frame_info"]) != 0;
    return f;
}

Status writeRawFrame(const std::filesystem::path& sequenceDir, int frameIndex, const uint8_t* raw,
                     size_t rawBytes) {
    const std::filesystem::path path = rawFramePath(sequenceDir, frameIndex);
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(raw), static_cast<std::streamsize>(rawBytes));
    if (!out) return Error{path.string() + ": cannot write raw frame"};
    return {};
}

Status readRawFrame(const std::filesystem::path& sequenceDir, int frameIndex,
                    const RawFrameFormat& format, std::vector<uint8_t>& raw) {
    const std::filesystem::path path = rawFramePath(sequenceDir, frameIndex);
    raw.resize(rawStereoFrameBytes(format.widthPx, format.heightPx));
    std::ifstream in(path, std::ios::binary);
    if (!in) return Error{path.string() + ": cannot open raw frame"};
    in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(raw.size()));
    if (static_cast<size_t>(in.gcount()) != raw.size() ||
        in.peek() != std::char_traits<char>::eof()) {
        return Error{path.string() + ": expected exactly " + std::to_string(raw.size()) +
                     " bytes (width x height x 2)"};
    }
    return {};
}

}  // namespace canopy::drivers
