// Chessboard stereo calibration for canopy-calibrate (offline tool; allocates).
//
// Finds the inner corners of a chessboard in each left/right pair, calibrates
// each camera, then the pair (cv::stereoCalibrate, intrinsics refined), and
// measures the rectified epipolar error: after cv::stereoRectify, the mean
// |y_left - y_right| of matching corners in pixels (0 for a perfect rig).
//
// The written OpenCV YAML holds K1 D1 K2 D2 R T image_width image_height
// (what firmware_service's loadStereoCalibration reads; T in metres when
// squareM is), plus E F R1 R2 P1 P2 Q and the two error figures. Readers
// check what they load with validateStereoCalibration (sequence.h).
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/common/result.h"

namespace canopy::drivers {

struct ChessboardSpec {
    int innerCornersX = 9;   // corners per row
    int innerCornersY = 6;   // corners per column
    double squareM = 0.025;  // edge of one square
};

using ImagePair = std::pair<std::filesystem::path, std::filesystem::path>;  // left, right

struct StereoCalibrationResult {
    cv::Mat K1, D1, K2, D2, R, T, E, F;
    cv::Mat R1, R2, P1, P2, Q;
    cv::Size imageSize;
    double rmsPx = 0.0;            // stereoCalibrate RMS reprojection error
    double epipolarErrorPx = 0.0;  // mean |dy| of rectified corner pairs
    int pairsUsed = 0;
    std::vector<std::string> rejected;  // pairs without a full board on both sides
};

// Image pairs of an OpenCV image list (<imagelist> alternating left, right;
// paths relative to the list's folder), as used by OpenCV's stereo_calib.
Result<std::vector<ImagePair>> readImageList(const std::filesystem::path& listFile);
// The same from the list's text; `listFile` names it and anchors relative paths.
Result<std::vector<ImagePair>> parseImageList(const std::string& text,
                                              const std::filesystem::path& listFile);

// Needs at least kMinCalibrationPairs usable pairs. Errors name the file.
inline constexpr int kMinCalibrationPairs = 5;
Result<StereoCalibrationResult> calibrateStereo(const std::vector<ImagePair>& pairs,
                                                const ChessboardSpec& board);

Status writeStereoCalibration(const StereoCalibrationResult& result,
                              const std::filesystem::path& file);

}  // namespace canopy::drivers
