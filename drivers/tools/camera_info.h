// canopy-calibrate's bridge to ROS: a stereo calibration (OpenCV YAML,
// K1 D1 K2 D2 R T image_width image_height) to and from the two
// sensor_msgs/CameraInfo YAML files camera_calibration writes
// (left.yaml, right.yaml: image_width, image_height, camera_name,
// camera_matrix, distortion_model, distortion_coefficients,
// rectification_matrix, projection_matrix). Offline tool code; allocates.
//
// camera_info conventions (camera_calibration, image_geometry): the
// rectification matrix R_i rotates camera i's frame into the rectified
// frame; P_i = K' [I | t_i] in that frame, P_left's t = 0 and
// P_right(0,3) = Tx = -fx' * baseline. A point X_1 in the left camera frame
// is X_rect = R_1 X_1 and the right camera sees X_rect + t_2 - t_1, so
//   R_2 X_2 = R_1 X_1 + (t_2 - t_1)
//   R = R_2^T R_1,  T = R_2^T (t_2 - t_1),  t_i = K_i'^-1 P_i(:, 3)
// (OpenCV stereoCalibrate's X_2 = R X_1 + T; T in metres as P's Tx is).
// Export computes R_i, P_i with cv::stereoRectify exactly as the calibration
// tool does (CALIB_ZERO_DISPARITY, alpha 0). Import needs the left camera's
// P(:, 3) = 0 and the right camera's Tx < 0 (a horizontal rig, right camera
// on the right), so swapped files are refused instead of flipping T.
#pragma once

#include <filesystem>
#include <string>
#include <utility>

#include <opencv2/core.hpp>

#include "canopy/common/result.h"

namespace canopy::drivers {

// One camera's sensor_msgs/CameraInfo as camera_calibration writes it (doubles;
// D a 1xN row). Not drivers::CameraInfo (dc1394_api.h: a bus enumeration).
struct RosCameraInfo {
    int imageWidthPx = 0;
    int imageHeightPx = 0;
    std::string cameraName;
    std::string distortionModel;  // "plumb_bob" (5) or "rational_polynomial" (8)
    cv::Mat K, D, R, P;           // 3x3, 1xN, 3x3, 3x4
};

// The matrices canopyd loads (OpenCV stereoCalibrate conventions).
struct StereoPair {
    cv::Size imageSize;
    cv::Mat K1, D1, K2, D2, R, T;  // T 3x1, metres
};

// Reads a camera_info YAML file with cv::FileStorage (after checkOpenCvText);
// every number checked (finite, K a camera matrix, D as many coefficients as
// distortion_model takes, R a rotation, P 3x4 with K' in its left part and
// last row 0 0 1 0). Errors name the file and the key.
Result<RosCameraInfo> readCameraInfo(const std::filesystem::path& file);
Status writeCameraInfo(const RosCameraInfo& info, const std::filesystem::path& file);

// left + right -> the stereo pair (R, T recovered as above), validated with
// validateStereoCalibration; `leftFile`/`rightFile` name the sources. The
// two image sizes must agree.
Result<StereoPair> stereoFromCameraInfo(const RosCameraInfo& left, const RosCameraInfo& right,
                                        const std::filesystem::path& leftFile,
                                        const std::filesystem::path& rightFile);
// The stereo pair -> left and right RosCameraInfo (stereoRectify), named
// "left" and "right"; D must hold 5 (plumb_bob) or 8 (rational_polynomial)
// coefficients.
Result<std::pair<RosCameraInfo, RosCameraInfo>> cameraInfoFromStereo(const StereoPair& pair);

// The stereo pair's OpenCV YAML (K1 D1 K2 D2 R T image_width image_height),
// read with the checks canopyd applies (checkOpenCvText, checkMatrixNode,
// integer image size, validateStereoCalibration); written with the
// rectification R1 R2 P1 P2 Q too, as the chessboard calibration writes it.
Result<StereoPair> readStereoPair(const std::filesystem::path& file);
Status writeStereoPair(const StereoPair& pair, const std::filesystem::path& file);

}  // namespace canopy::drivers
