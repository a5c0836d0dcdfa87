// libFuzzer target: Bumblebee2 RAW16 frame conversion as the driver runs it
// (convertStereoFrame: size check, deinterlace, FRAME_INFO pixels, debayer or
// mono), plus the FRAME_INFO header and cycle-time helpers. Input layout:
//   byte 0: width - 1 (px), byte 1: height - 1 (px),
//   byte 2: bit 0 image order, bits 1..2 Bayer tile, bit 3 mono, bit 4 FRAME_INFO,
//   bytes 3..10: a capture time (us, little-endian int64) for the cycle-time
//   round trip, then the frame bytes (too short = rejected like a short frame).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/drivers/bumblebee_raw.h"
#include "fuzz_support.h"

namespace {

using namespace canopy::drivers;
using canopy::FrameStatus;
using canopy::fuzz::check;

constexpr size_t kHeaderBytes = 11;
constexpr int64_t kUsPerWrap = 128'000'000;    // the cycle timer wraps at 128 s
constexpr double kMaxRoundTripErrorUs = 0.05;  // one 1/24.576 MHz tick, plus rounding
constexpr BayerPattern kPatterns[] = {BayerPattern::kRggb, BayerPattern::kGbrg, BayerPattern::kGrbg,
                                      BayerPattern::kBggr};

void checkCycleTime(int64_t captureUs) {
    const double back = cycleTimeToUs(cycleTimeFromUs(captureUs));
    int64_t expectedUs = captureUs % kUsPerWrap;  // exact, unlike a double fmod
    if (expectedUs < 0) expectedUs += kUsPerWrap;
    const double error = static_cast<double>(expectedUs) - back;
    check(error >= -kMaxRoundTripErrorUs && error <= kMaxRoundTripErrorUs);
    const double delta = cycleTimeDeltaUs(cycleTimeFromUs(captureUs), 0);
    check(delta >= 0.0 && delta < static_cast<double>(kUsPerWrap));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < kHeaderBytes) return 0;
    const int widthPx = 1 + data[0];
    const int heightPx = 1 + data[1];
    const StereoOrder order =
        (data[2] & 1U) != 0 ? StereoOrder::kRightFirst : StereoOrder::kLeftFirst;
    const BayerPattern pattern = kPatterns[(data[2] >> 1U) & 3U];
    int64_t captureUs = 0;
    std::memcpy(&captureUs, data + 3, sizeof(captureUs));
    checkCycleTime(captureUs);

    // An exactly sized copy, so ASan sees any read past the frame.
    const std::vector<uint8_t> frame(data + kHeaderBytes, data + size);
    EmbeddedFrameInfo info;
    const FrameStatus infoStatus = readFrameInfo(frame.data(), frame.size(), info);
    check((infoStatus == FrameStatus::kOk) == (frame.size() >= kFrameInfoBytes));
    RawFrameFormat format;
    format.widthPx = widthPx;
    format.heightPx = heightPx;
    format.order = order;
    format.pattern = pattern;
    format.mono = (data[2] & 8U) != 0;
    format.frameInfo = (data[2] & 16U) != 0;
    cv::Mat left;
    cv::Mat right;
    cv::Mat leftBgr;
    cv::Mat rightBgr;
    const FrameStatus converted =
        convertStereoFrame(frame.data(), frame.size(), format, left, right, leftBgr, rightBgr);
    const size_t frameBytes = rawStereoFrameBytes(widthPx, heightPx);
    if (frame.size() < frameBytes) {  // a short frame is rejected, never read past
        check(converted == FrameStatus::kBadInput);
        return 0;
    }
    if (converted == FrameStatus::kOk) {
        for (const cv::Mat* bgr : {&leftBgr, &rightBgr}) {
            check(bgr->type() == CV_8UC3 && bgr->cols == widthPx && bgr->rows == heightPx);
        }
    }
    // Deinterlacing loses nothing: interleaving the halves gives the frame back.
    check(deinterlaceStereo(frame.data(), widthPx, heightPx, order, left, right) ==
          FrameStatus::kOk);
    cv::Mat raw16;
    check(interleaveStereo(left, right, order, raw16) == FrameStatus::kOk);
    check(std::memcmp(raw16.data, frame.data(), frameBytes) == 0);
    cv::Mat bgr;
    if (debayer(left, pattern, bgr) == FrameStatus::kOk) {
        cv::Mat again;
        check(mosaic(bgr, pattern, again) == FrameStatus::kOk && again.size() == bgr.size());
    }
    return 0;
}
