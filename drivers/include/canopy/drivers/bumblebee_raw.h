// Bumblebee2 Format7 mode 3 (RAW16 stereo) frame layout and conversions.
//
// In mode 3 each 16-bit pixel carries one 8-bit Bayer sample of each sensor,
// pixel-interleaved: byte 2*i and byte 2*i+1 of the frame belong to the two
// sensors at pixel i (row-major). Which sensor owns the even bytes is set by
// PGR register 0x884 (platform-notes.md): StereoOrder names it. The real
// dc1394 driver and canopy-sim share this code, so the simulator writes
// exactly what the driver decodes.
//
// Frame path: every function here works into caller-owned cv::Mat outputs
// that are (re)allocated only when their size or type changes, and reports
// bad input through FrameStatus (no exceptions, no strings).
//
// Embedded frame info (FRAME_INFO, register 0x12F8, as emitted here): when
// enabled, the first 8 bytes of the interleaved frame are overwritten with
//   bytes 0..3: timestamp, big-endian uint32, IEEE-1394 cycle-time layout:
//               bits 31..25 seconds (mod 128), bits 24..12 cycle count
//               (0..7999, 125 us each), bits 11..0 cycle offset (0..3071,
//               1/24.576 MHz ticks);
//   bytes 4..7: frame counter, big-endian uint32.
// So the first 4 pixels of both sensors carry the header, not image data.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/common/result.h"

namespace canopy::drivers {

// Sensor colour-filter tile, named by the top-left 2x2 block read row by
// row (register 0x1040 BAYER_TILE_MAPPING: "RGGB", "GBRG", "GRBG", "BGGR").
enum class BayerPattern { kRggb, kGbrg, kGrbg, kBggr };

// Which sensor's sample is in the even bytes of the RAW16 stream.
enum class StereoOrder {
    kLeftFirst,   // even bytes = left image  (PGR 0x884 = 1)
    kRightFirst,  // even bytes = right image (PGR 0x884 = 0)
};

Result<BayerPattern> parseBayerPattern(std::string_view name);  // "RGGB" ...
const char* toString(BayerPattern pattern);
// Maps the BAYER_TILE_MAPPING register value (ASCII, e.g. 0x52474742).
Result<BayerPattern> bayerPatternFromRegister(uint32_t value);

Result<StereoOrder> parseStereoOrder(std::string_view name);  // "left-first" | "right-first"
const char* toString(StereoOrder order);

// The OpenCV cv::COLOR_Bayer*2BGR code that debayers `pattern` correctly.
// OpenCV names the pattern by the second row's 2nd/3rd pixels, so sensor
// RGGB is COLOR_BayerBG2BGR, and so on (checked in test_bumblebee_raw).
int openCvBayerToBgrCode(BayerPattern pattern);

// Bytes of one RAW16 stereo frame.
inline constexpr size_t rawStereoFrameBytes(int widthPx, int heightPx) {
    return static_cast<size_t>(widthPx) * static_cast<size_t>(heightPx) * 2U;
}

// Sim side: samples a BGR image (CV_8UC3) through the colour filter into a
// CV_8UC1 Bayer image of the same size.
FrameStatus mosaic(const cv::Mat& bgr, BayerPattern pattern, cv::Mat& bayer8u);

// Sim side: interleaves two CV_8UC1 Bayer images (same size) into one RAW16
// frame, stored as CV_8UC2 (row-major bytes, channel 0 = even byte).
FrameStatus interleaveStereo(const cv::Mat& leftBayer8u, const cv::Mat& rightBayer8u,
                             StereoOrder order, cv::Mat& raw16);

// Driver side: splits a RAW16 frame (`raw` holds rawStereoFrameBytes(w, h)
// bytes) into the left and right CV_8UC1 Bayer images.
FrameStatus deinterlaceStereo(const uint8_t* raw, int widthPx, int heightPx, StereoOrder order,
                              cv::Mat& leftBayer8u, cv::Mat& rightBayer8u);

// Driver side: debayers ONE sensor's Bayer image (never the stacked pair:
// that bleeds colour across the seam) into CV_8UC3 BGR.
FrameStatus debayer(const cv::Mat& bayer8u, BayerPattern pattern, cv::Mat& bgr);

// Embedded header, see the file comment.
inline constexpr size_t kFrameInfoBytes = 8;

struct EmbeddedFrameInfo {
    uint32_t cycleTime = 0;  // IEEE-1394 cycle-time layout
    uint32_t frameCounter = 0;
};

// Capture time (us, any epoch) to the 1394 cycle-time layout (wraps at 128 s).
uint32_t cycleTimeFromUs(int64_t captureUs);
// Cycle time back to microseconds within the 128 s cycle (exact to 1/24.576 us).
double cycleTimeToUs(uint32_t cycleTime);
// Difference later - earlier in microseconds, handling the 128 s wrap.
double cycleTimeDeltaUs(uint32_t later, uint32_t earlier);

// Writes / reads the header in the first kFrameInfoBytes of a RAW16 frame.
FrameStatus embedFrameInfo(const EmbeddedFrameInfo& info, uint8_t* raw, size_t rawBytes);
FrameStatus readFrameInfo(const uint8_t* raw, size_t rawBytes, EmbeddedFrameInfo& info);

// How to decode one raw stereo frame as the camera delivered it.
struct RawFrameFormat {
    int widthPx = 0;
    int heightPx = 0;
    StereoOrder order = StereoOrder::kLeftFirst;  // effective: 0x884 and 0x1048 combined
    BayerPattern pattern = BayerPattern::kRggb;
    bool mono = false;       // MONO16: grey samples, no colour filter
    bool frameInfo = false;  // the first kFrameInfoBytes carry FRAME_INFO
};

// Driver side, the whole conversion the Bumblebee2 source does per frame:
// deinterlace into the two Bayer planes, overwrite the FRAME_INFO header
// pixels with their same-parity neighbours, debayer each half separately
// (mono: grey to BGR). Outputs are reused when already sized. canopy-record
// --from-raw runs this same function, so a kept raw frame reconverts to the
// recorded pair bit for bit.
FrameStatus convertStereoFrame(const uint8_t* raw, size_t rawBytes, const RawFrameFormat& format,
                               cv::Mat& leftBayer8u, cv::Mat& rightBayer8u, cv::Mat& leftBgr,
                               cv::Mat& rightBgr);

// The raw-frame extension folder of a sequence (drivers/README.md):
// SEQ/raw/raw.yaml (format "bumblebee2-format7-mode3-raw16", width, height,
// bytes_per_frame, color_coding, bayer_pattern, image_order, frame_info) and
// SEQ/raw/NNNNNN.raw (the frame bytes exactly as delivered, FRAME_INFO
// included). terrain-sequence/1 readers ignore the folder; canopy-sim --raw
// writes the same layout and the sim camera serves it. Offline code: these
// allocate; errors name the file.
inline constexpr const char* kRawFramesFormat = "bumblebee2-format7-mode3-raw16";
std::filesystem::path rawFramesInfoPath(const std::filesystem::path& sequenceDir);
std::filesystem::path rawFramePath(const std::filesystem::path& sequenceDir, int frameIndex);
Status writeRawFramesInfo(const std::filesystem::path& sequenceDir, const RawFrameFormat& format);
Result<RawFrameFormat> readRawFramesInfo(const std::filesystem::path& sequenceDir);
Status writeRawFrame(const std::filesystem::path& sequenceDir, int frameIndex, const uint8_t* raw,
                     size_t rawBytes);
// Reads frame `frameIndex` into `raw` (resized to the frame size of `format`).
Status readRawFrame(const std::filesystem::path& sequenceDir, int frameIndex,
                    const RawFrameFormat& format, std::vector<uint8_t>& raw);

}  // namespace canopy::drivers
