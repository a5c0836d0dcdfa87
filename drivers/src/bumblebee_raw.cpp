// Bumblebee2 RAW16 stereo layout and conversions. See bumblebee_raw.h.
#include "canopy/drivers/bumblebee_raw.h"

#include <cmath>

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

}  // namespace canopy::drivers
