// Writes the binary and OpenCV-generated seed corpora of the fuzz targets
// at test time (no blobs in git): fuzz_seed_gen OUT_DIR makes
// OUT_DIR/<target>/ for calibration, sequence_yaml, frame_png, bumblebee_raw.
// The text seeds in tests/fuzz/seeds/ are passed to the fuzzers as well.
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "canopy/drivers/bumblebee_raw.h"
#include "canopy/drivers/sequence.h"
#include "canopy/drivers/stereo_calibration.h"
#include "canopy/tools/cli.h"

namespace {

namespace fs = std::filesystem;
using namespace canopy::drivers;

constexpr int kCalibWidthPx = 640;  // fuzz_calibration expects this size
constexpr int kCalibHeightPx = 480;
constexpr int kFrameWidthPx = 32;  // fuzz_frame_png expects this size
constexpr int kFrameHeightPx = 24;
constexpr double kFocalPx = 400.0;
constexpr double kBaselineM = 0.12;

bool writeBytes(const fs::path& file, const std::vector<uint8_t>& bytes) {
    std::ofstream out(file, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    return static_cast<bool>(out);
}

cv::Mat cameraMatrix() {
    return (cv::Mat_<double>(3, 3) << kFocalPx, 0, kCalibWidthPx / 2.0, 0, kFocalPx,
            kCalibHeightPx / 2.0, 0, 0, 1);
}

bool calibrationSeeds(const fs::path& dir) {
    StereoCalibrationResult r;
    r.imageSize = cv::Size(kCalibWidthPx, kCalibHeightPx);
    r.K1 = cameraMatrix();
    r.K2 = cameraMatrix();
    r.D1 = cv::Mat::zeros(1, 5, CV_64F);
    r.D2 = (cv::Mat_<double>(1, 5) << -0.1, 0.01, 0, 0, 0);
    r.R = cv::Mat::eye(3, 3, CV_64F);
    r.T = (cv::Mat_<double>(3, 1) << -kBaselineM, 0, 0);
    r.E = cv::Mat::eye(3, 3, CV_64F);
    r.F = cv::Mat::eye(3, 3, CV_64F);
    for (cv::Mat* m : {&r.R1, &r.R2}) *m = cv::Mat::eye(3, 3, CV_64F);
    for (cv::Mat* m : {&r.P1, &r.P2}) *m = cv::Mat::eye(3, 4, CV_64F);
    r.Q = cv::Mat::eye(4, 4, CV_64F);
    return writeStereoCalibration(r, dir / "calibration.yaml").ok() &&
           writeStereoCalibration(r, dir / "calibration.xml").ok();
}

bool sequenceSeeds(const fs::path& dir, const fs::path& scratch) {
    SequenceInfo info;
    info.imageWidthPx = kFrameWidthPx;
    info.imageHeightPx = kFrameHeightPx;
    info.fps = 15.0;
    info.focalPx = kFocalPx;
    info.cxPx = kFrameWidthPx / 2.0;
    info.cyPx = kFrameHeightPx / 2.0;
    info.baselineM = kBaselineM;
    info.mountHeightM = 1.2;
    info.mountPitchDeg = -10.0;
    info.frameCount = 3;
    if (!writeSequenceInfo(scratch / "rectified", info).ok()) return false;
    info.rectified = false;
    info.K1 = cameraMatrix();
    info.K2 = cameraMatrix();
    info.D1 = cv::Mat::zeros(1, 5, CV_64F);
    info.D2 = cv::Mat::zeros(1, 5, CV_64F);
    info.R = cv::Mat::eye(3, 3, CV_64F);
    info.T = (cv::Mat_<double>(3, 1) << -kBaselineM, 0, 0);
    if (!writeSequenceInfo(scratch / "raw", info).ok()) return false;
    fs::copy_file(scratch / "rectified" / "sequence.yaml", dir / "rectified.yaml",
                  fs::copy_options::overwrite_existing);
    fs::copy_file(scratch / "raw" / "sequence.yaml", dir / "raw.yaml",
                  fs::copy_options::overwrite_existing);
    return true;
}

uint32_t crc32(const uint8_t* data, size_t size) {
    constexpr uint32_t kPolynomial = 0xEDB88320U;  // PNG's CRC-32 (ISO 3309)
    uint32_t crc = 0xFFFFFFFFU;
    for (size_t i = 0; i < size; ++i) {
        crc ^= data[i];
        for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1U) ^ (kPolynomial & (0U - (crc & 1U)));
    }
    return ~crc;
}

void putBigEndian32(uint32_t value, uint8_t* out) {
    for (int i = 0; i < 4; ++i) out[i] = static_cast<uint8_t>(value >> (24 - 8 * i));
}

// A valid PNG whose IHDR (CRC fixed up) claims `sidePx` x `sidePx`: OpenCV
// would allocate that much before it finds the data short.
std::vector<uint8_t> pngClaiming(std::vector<uint8_t> png, uint32_t sidePx) {
    constexpr size_t kIhdrTypeAt = 12;
    constexpr size_t kIhdrDataBytes = 13;
    putBigEndian32(sidePx, png.data() + 16);
    putBigEndian32(sidePx, png.data() + 20);
    const uint32_t crc = crc32(png.data() + kIhdrTypeAt, 4 + kIhdrDataBytes);
    putBigEndian32(crc, png.data() + kIhdrTypeAt + 4 + kIhdrDataBytes);
    return png;
}

bool pngSeeds(const fs::path& dir) {
    cv::Mat bgr(kFrameHeightPx, kFrameWidthPx, CV_8UC3);
    cv::randu(bgr, 0, 255);
    cv::Mat labels(kFrameHeightPx, kFrameWidthPx, CV_8UC1);
    cv::randu(labels, 0, 5);
    cv::Mat disparity(kFrameHeightPx, kFrameWidthPx, CV_16UC1);
    cv::randu(disparity, 0, 64 * 256);
    std::vector<uint8_t> bytes;
    bool ok = true;
    for (const auto& [name, img] : {std::pair<const char*, cv::Mat>{"left.png", bgr},
                                    {"labels.png", labels},
                                    {"disparity.png", disparity}}) {
        ok = ok && cv::imencode(".png", img, bytes) && writeBytes(dir / name, bytes);
    }
    constexpr uint32_t kBombSidePx = 30000;  // 2.7 GB as BGR
    return ok &&
           writeBytes(dir / "regression_ihdr_30000x30000.png", pngClaiming(bytes, kBombSidePx));
}

// Header of fuzz_bumblebee_raw, then one RAW16 frame with FRAME_INFO.
std::vector<uint8_t> rawSeed(int widthPx, int heightPx, uint8_t flags, int64_t captureUs) {
    std::vector<uint8_t> out = {static_cast<uint8_t>(widthPx - 1),
                                static_cast<uint8_t>(heightPx - 1), flags};
    out.resize(3 + sizeof(captureUs));
    std::memcpy(out.data() + 3, &captureUs, sizeof(captureUs));
    std::vector<uint8_t> frame(rawStereoFrameBytes(widthPx, heightPx));
    for (size_t i = 0; i < frame.size(); ++i) frame[i] = static_cast<uint8_t>(i * 7U);
    (void)embedFrameInfo({cycleTimeFromUs(captureUs), 42U}, frame.data(), frame.size());
    out.insert(out.end(), frame.begin(), frame.end());
    return out;
}

bool rawSeeds(const fs::path& dir) {
    constexpr int64_t kCaptureUs = 1'700'000'123'456;
    return writeBytes(dir / "8x6_left_rggb", rawSeed(8, 6, 0x0, kCaptureUs)) &&
           writeBytes(dir / "32x24_right_gbrg", rawSeed(32, 24, 0x3, kCaptureUs)) &&
           writeBytes(dir / "2x2_left_bggr", rawSeed(2, 2, 0x6, -1));
}

}  // namespace

int main(int argc, char** argv) {
    canopy::tools::CommandLine cli(
        "fuzz_seed_gen", "usage: fuzz_seed_gen OUT_DIR\n",
        "Writes the seed corpus of every libFuzzer target under OUT_DIR.");
    std::string outDir;
    cli.app().add_option("OUT_DIR", outDir, "the corpus root")->required();
    if (auto exit = cli.parse(argc, argv)) return *exit;
    const fs::path out = outDir;
    for (const char* target :
         {"config", "calibration", "sequence_yaml", "timestamps", "frame_png", "bumblebee_raw"})
        fs::create_directories(out / target);
    const fs::path scratch = out / "scratch";
    const bool ok = calibrationSeeds(out / "calibration") &&
                    sequenceSeeds(out / "sequence_yaml", scratch) && pngSeeds(out / "frame_png") &&
                    rawSeeds(out / "bumblebee_raw");
    fs::remove_all(scratch);
    if (!ok) {
        std::fprintf(stderr, "fuzz_seed_gen: writing seeds under %s failed\n", out.c_str());
        return 1;
    }
    std::printf("fuzz_seed_gen: seeds written under %s\n", out.c_str());
    return 0;
}
