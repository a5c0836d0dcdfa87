// Rectifier (see rectifier.h).
#include "canopy/algo/rectifier.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace canopy::algo {

namespace {

constexpr double kRectifyAlpha = 0.0;  // crop to valid pixels: no black border in the matcher input

bool isMatrix(const cv::Mat& m, int rows, int cols) { return m.rows == rows && m.cols == cols; }

Status validateCalibration(const StereoCalibration& c) {
    if (!isMatrix(c.K1, 3, 3)) return Error{"calibration.K1: must be 3x3"};
    if (!isMatrix(c.K2, 3, 3)) return Error{"calibration.K2: must be 3x3"};
    if (!isMatrix(c.R, 3, 3)) return Error{"calibration.R: must be 3x3"};
    if (c.T.total() != 3) return Error{"calibration.T: must have 3 elements"};
    if (c.D1.total() > 14) return Error{"calibration.D1: at most 14 coefficients"};
    if (c.D2.total() > 14) return Error{"calibration.D2: at most 14 coefficients"};
    return Status::success();
}

}  // namespace

Result<Rectifier> Rectifier::create(const StereoCalibration& calibration, cv::Size imageSizePx) {
    Rectifier rectifier;
    if (calibration.empty()) return rectifier;
    if (Status valid = validateCalibration(calibration); !valid) return valid.error();
    try {
        cv::Mat r1, r2, p1, p2, q;
        cv::stereoRectify(calibration.K1, calibration.D1, calibration.K2, calibration.D2, imageSizePx,
                          calibration.R, calibration.T, r1, r2, p1, p2, q, cv::CALIB_ZERO_DISPARITY,
                          kRectifyAlpha, imageSizePx);
        cv::initUndistortRectifyMap(calibration.K1, calibration.D1, r1, p1, imageSizePx, CV_16SC2,
                                    rectifier.leftMap1_, rectifier.leftMap2_);
        cv::initUndistortRectifyMap(calibration.K2, calibration.D2, r2, p2, imageSizePx, CV_16SC2,
                                    rectifier.rightMap1_, rectifier.rightMap2_);
        rectifier.leftProjection_ = p1;
    } catch (const cv::Exception& e) {
        return Error{std::string("calibration: stereoRectify failed: ") + e.what()};
    }
    rectifier.passthrough_ = false;
    return rectifier;
}

void Rectifier::convert(const cv::Mat& in, cv::Mat& gray) const {
    if (in.type() == CV_8UC1)
        in.copyTo(gray);
    else
        cv::cvtColor(in, gray, cv::COLOR_BGR2GRAY);
}

void Rectifier::toGray(const cv::Mat& leftIn, const cv::Mat& rightIn, cv::Mat& leftGray, cv::Mat& rightGray) {
    if (passthrough_) {
        convert(leftIn, leftGray);
        convert(rightIn, rightGray);
        return;
    }
    leftRect_.create(leftIn.size(), leftIn.type());  // no-op after the first frame
    rightRect_.create(rightIn.size(), rightIn.type());
    cv::remap(leftIn, leftRect_, leftMap1_, leftMap2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    cv::remap(rightIn, rightRect_, rightMap1_, rightMap2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    convert(leftRect_, leftGray);
    convert(rightRect_, rightGray);
}

}  // namespace canopy::algo
