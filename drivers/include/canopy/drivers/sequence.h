// Reading and writing `terrain-sequence/1` (shared/spec/sequence-format.md).
//
// The one implementation of the on-disk sequence layout: the replay source,
// canopy-sim, canopy-record and canopy-eval all go through this file, so a
// sequence written by one tool plays in every other. Start-up/offline code:
// these functions allocate and may throw nothing; errors name the path.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/common/result.h"

namespace canopy::drivers {

inline constexpr const char* kSequenceFormat = "terrain-sequence/1";

// Contents of sequence.yaml. Units in the names.
struct SequenceInfo {
    int imageWidthPx = 0;
    int imageHeightPx = 0;
    double fps = 0.0;
    bool rectified = true;
    double focalPx = 0.0;  // rectified focal length
    double cxPx = 0.0;     // rectified principal point, left image
    double cyPx = 0.0;
    double baselineM = 0.0;
    double mountHeightM = 0.0;   // prior, not ground truth
    double mountPitchDeg = 0.0;  // prior; negative = looking down
    double polarizerLeftDeg = 0.0;
    double polarizerRightDeg = 90.0;
    int frameCount = 0;
    // Present only when rectified == false (OpenCV stereoCalibrate conventions).
    cv::Mat K1, D1, K2, D2, R, T;

    // False for a camera without polarizers (both angles kNoPolarizerDeg).
    bool hasPolarizers() const;
    // The side whose polarizer is at 0 deg is the reference (brighter on water);
    // the left side without polarizers.
    bool referenceIsLeft() const;
};

// An inclusive range of plausible values, in the unit its name states.
struct ValueRange {
    double min;
    double max;
};

// What readSequenceInfo accepts (sequence-format.md); anything else is
// refused with the file, key and value. fps bounds the replay period.
inline constexpr ValueRange kSequenceFpsRangeHz{0.1, 1000.0};
inline constexpr ValueRange kImageSideRangePx{1.0, 16384.0};
inline constexpr ValueRange kFocalRangePx{1.0, 100000.0};
inline constexpr ValueRange kSequenceBaselineRangeM{0.001, 10.0};
inline constexpr ValueRange kMountHeightRangeM{0.0, 10.0};
inline constexpr ValueRange kMountPitchRangeDeg{-90.0, 90.0};
inline constexpr ValueRange kPolarizerRangeDeg{-180.0, 180.0};
// Both polarizer angles at this value: no polarizers (sequence-format.md).
inline constexpr double kNoPolarizerDeg = -1.0;

// Streams inside a sequence folder.
enum class SequenceStream { kLeft, kRight, kLabels, kDisparity };

const char* streamFolder(SequenceStream stream);

// SEQ/<stream>/NNNNNN.png
std::filesystem::path framePath(const std::filesystem::path& sequenceDir, SequenceStream stream,
                                int frameIndex);

// Reads and validates SEQ/sequence.yaml (format string, every number finite
// and in the ranges above, a valid calibration when not rectified). Errors
// name the file, key and value.
Result<SequenceInfo> readSequenceInfo(const std::filesystem::path& sequenceDir);

// Writes SEQ/sequence.yaml (creating SEQ and its stream folders).
Status writeSequenceInfo(const std::filesystem::path& sequenceDir, const SequenceInfo& info);

// One line of timestamps.txt.
struct FrameTimestamp {
    int frameIndex = 0;
    int64_t captureUs = 0;
};

// Reads SEQ/timestamps.txt if present (empty vector if absent). Errors name
// the file and line.
Result<std::vector<FrameTimestamp>> readTimestamps(const std::filesystem::path& sequenceDir);
Status writeTimestamps(const std::filesystem::path& sequenceDir,
                       const std::vector<FrameTimestamp>& stamps);

// 16-bit KITTI disparity encoding: value = d * 256, 0 = no value.
inline constexpr double kDisparityPngScale = 256.0;

// Converts float disparity (px; <= 0 or non-finite = none) to KITTI uint16.
void encodeDisparityPng(const cv::Mat& disparityPx32f, cv::Mat& encoded16u);
// Converts KITTI uint16 to float disparity (px), 0 stays 0 (= none).
void decodeDisparityPng(const cv::Mat& encoded16u, cv::Mat& disparityPx32f);

// Reads one image with checks: exists, decodes, expected size and type.
// `expectedType` is e.g. CV_8UC3, CV_8UC1, CV_16UC1.
Result<cv::Mat> readFrameImage(const std::filesystem::path& path, int expectedWidthPx,
                               int expectedHeightPx, int expectedType);

// In-memory forms of the readers above (the file readers call them; fuzz
// targets and tests use them directly). `file` / `path` only names the
// source in messages.
Result<SequenceInfo> parseSequenceInfo(const std::string& yamlText,
                                       const std::filesystem::path& file);
Result<std::vector<FrameTimestamp>> parseTimestamps(const std::string& text,
                                                    const std::filesystem::path& file);
Result<cv::Mat> decodeFrameImage(const std::vector<uint8_t>& encoded,
                                 const std::filesystem::path& path, int expectedWidthPx,
                                 int expectedHeightPx, int expectedType);

// A raw-to-rectified stereo calibration's matrices (OpenCV stereoCalibrate
// conventions, T in metres), as sequence.yaml and calibration files hold them.
struct StereoMatrices {
    const cv::Mat& K1;
    const cv::Mat& D1;
    const cv::Mat& K2;
    const cv::Mat& D2;
    const cv::Mat& R;
    const cv::Mat& T;
};

// What a loaded calibration must satisfy (else every cell maps unknown).
inline constexpr ValueRange kCalibrationBaselineRangeM{0.01, 2.0};  // |T|
inline constexpr double kRotationTolerance = 1e-3;                  // |R*R^T - I|, |det R - 1|
inline constexpr double kCameraMatrixTolerance = 1e-6;              // K's zeros and K[2][2] = 1

// The one check of a calibration, wherever one is loaded: every element
// finite; K1, K2 upper-triangular camera matrices with fx, fy in
// kFocalRangePx and K[2][2] = 1; D1, D2 an OpenCV distortion model (4, 5, 8,
// 12 or 14 coefficients); R a rotation; |T| in kCalibrationBaselineRangeM.
// Errors name `file`, the key and what is wrong.
Status validateStereoMatrices(const StereoMatrices& m, const std::filesystem::path& file);

// The same for any calibration type with members K1 D1 K2 D2 R T
// (algo::StereoCalibration, SequenceInfo, StereoCalibrationResult).
template <typename Calibration>
Status validateStereoCalibration(const Calibration& c, const std::filesystem::path& file) {
    return validateStereoMatrices({c.K1, c.D1, c.K2, c.D2, c.R, c.T}, file);
}

}  // namespace canopy::drivers
