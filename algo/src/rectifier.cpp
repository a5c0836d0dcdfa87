// Rectifier (see rectifier.h).
#include "canopy/algo/rectifier.h"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace canopy::algo {

namespace {

constexpr double kRectifyAlpha = 0.0;  // crop to valid pixels: no black border in the matcher input
constexpr int kWeightBits = 10;
constexpr int kWeightOne = 1 << kWeightBits;  // bilinear weights in 1/1024

bool isMatrix(const cv::Mat& m, int rows, int cols) {
    return m.rows == rows && m.cols == cols;
}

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
        cv::stereoRectify(calibration.K1, calibration.D1, calibration.K2, calibration.D2,
                          imageSizePx, calibration.R, calibration.T, r1, r2, p1, p2, q,
                          cv::CALIB_ZERO_DISPARITY, kRectifyAlpha, imageSizePx);
        cv::Mat mapX, mapY;
        cv::initUndistortRectifyMap(calibration.K1, calibration.D1, r1, p1, imageSizePx, CV_32FC1,
                                    mapX, mapY);
        rectifier.leftTable_ = buildTable(mapX, mapY);
        cv::initUndistortRectifyMap(calibration.K2, calibration.D2, r2, p2, imageSizePx, CV_32FC1,
                                    mapX, mapY);
        rectifier.rightTable_ = buildTable(mapX, mapY);
        rectifier.leftProjection_ = p1;
    } catch (const cv::Exception& e) {
        return Error{std::string("calibration: stereoRectify failed: ") + e.what()};
    }
    rectifier.leftRaw_.create(imageSizePx, CV_8UC1);
    rectifier.rightRaw_.create(imageSizePx, CV_8UC1);
    rectifier.leftColourRaw_.create(imageSizePx, CV_8UC3);
    rectifier.passthrough_ = false;
    return rectifier;
}

Rectifier::RemapTable Rectifier::buildTable(const cv::Mat& mapX, const cv::Mat& mapY) {
    RemapTable table;
    const size_t n = mapX.total();
    table.sourceOffset.assign(n, -1);
    table.weights.assign(n, {});
    const int cols = mapX.cols, rows = mapX.rows;
    for (int v = 0; v < rows; ++v)
        for (int u = 0; u < cols; ++u) {
            const auto x = static_cast<double>(mapX.at<float>(v, u));
            const auto y = static_cast<double>(mapY.at<float>(v, u));
            if (!(x >= 0.0 && y >= 0.0 && x <= cols - 1 && y <= rows - 1))
                continue;  // outside: black
            // Clamp so the 2x2 neighbourhood stays inside (the last row/column
            // then interpolates with weight 1 on its own pixel).
            const double x0 = std::min(std::floor(x), cols - 2.0),
                         y0 = std::min(std::floor(y), rows - 2.0);
            const size_t i =
                static_cast<size_t>(v) * static_cast<size_t>(cols) + static_cast<size_t>(u);
            const auto fx = static_cast<int>(std::lround((x - x0) * kWeightOne));
            const auto fy = static_cast<int>(std::lround((y - y0) * kWeightOne));
            // Weights sum to kWeightOne * kWeightOne; stored per axis product >> kWeightBits.
            const int w00 = ((kWeightOne - fx) * (kWeightOne - fy)) >> kWeightBits;
            const int w01 = (fx * (kWeightOne - fy)) >> kWeightBits;
            const int w10 = ((kWeightOne - fx) * fy) >> kWeightBits;
            const int w11 = kWeightOne - w00 - w01 - w10;
            table.sourceOffset[i] = static_cast<int32_t>(y0) * cols + static_cast<int32_t>(x0);
            table.weights[i] = {static_cast<uint16_t>(w00), static_cast<uint16_t>(w01),
                                static_cast<uint16_t>(w10), static_cast<uint16_t>(w11)};
        }
    return table;
}

void Rectifier::remapGray(const cv::Mat& in, const RemapTable& table, cv::Mat& out) {
    const uint8_t* src = in.ptr<uint8_t>(0);  // continuous: our own buffer
    uint8_t* dst = out.ptr<uint8_t>(0);       // continuous: caller's preallocated image
    const int cols = in.cols;
    for (size_t i = 0; i < table.sourceOffset.size(); ++i) {
        const int32_t offset = table.sourceOffset[i];
        if (offset < 0) {
            dst[i] = 0;
            continue;
        }
        const uint8_t* p = src + offset;
        const auto& w = table.weights[i];
        const int value = w[0] * p[0] + w[1] * p[1] + w[2] * p[cols] + w[3] * p[cols + 1];
        dst[i] = static_cast<uint8_t>((value + kWeightOne / 2) >> kWeightBits);
    }
}

void Rectifier::remapColour(const cv::Mat& in, const RemapTable& table, cv::Mat& out) {
    constexpr int kChannels = 3;
    const bool grey = in.type() == CV_8UC1;
    const int pixelStep = grey ? 1 : kChannels;
    const uint8_t* src = in.ptr<uint8_t>(0);  // continuous: the caller's camera frame
    uint8_t* dst = out.ptr<uint8_t>(0);       // continuous: preallocated
    const int rowStep = in.cols * pixelStep;
    for (size_t i = 0; i < table.sourceOffset.size(); ++i) {
        uint8_t* o = dst + i * kChannels;
        const int32_t offset = table.sourceOffset[i];
        if (offset < 0) {
            o[0] = o[1] = o[2] = 0;
            continue;
        }
        const uint8_t* p = src + static_cast<ptrdiff_t>(offset) * pixelStep;
        const auto& w = table.weights[i];
        for (int c = 0; c < kChannels; ++c) {
            const int k = grey ? 0 : c;
            const int value = w[0] * p[k] + w[1] * p[pixelStep + k] + w[2] * p[rowStep + k] +
                              w[3] * p[rowStep + pixelStep + k];
            o[c] = static_cast<uint8_t>((value + kWeightOne / 2) >> kWeightBits);
        }
    }
}

void Rectifier::rectify(const cv::Mat& leftIn, const cv::Mat& rightIn, cv::Mat& leftGray,
                        cv::Mat& rightGray, cv::Mat& leftColour) {
    toGray(leftIn, rightIn, leftGray, rightGray);
    if (passthrough_) return;
    if (leftIn.isContinuous()) {
        remapColour(leftIn, leftTable_, leftColour);
        return;
    }
    // A view into a larger buffer: the table's offsets need a dense copy.
    cv::Mat& dense = leftIn.type() == CV_8UC1 ? leftRaw_ : leftColourRaw_;
    leftIn.copyTo(dense);
    remapColour(dense, leftTable_, leftColour);
}

void Rectifier::convert(const cv::Mat& in, cv::Mat& gray) const {
    if (in.type() == CV_8UC1)
        in.copyTo(gray);
    else
        cv::cvtColor(in, gray, cv::COLOR_BGR2GRAY);
}

void Rectifier::toGray(const cv::Mat& leftIn, const cv::Mat& rightIn, cv::Mat& leftGray,
                       cv::Mat& rightGray) {
    if (passthrough_) {
        convert(leftIn, leftGray);
        convert(rightIn, rightGray);
        return;
    }
    convert(leftIn, leftRaw_);
    convert(rightIn, rightRaw_);
    remapGray(leftRaw_, leftTable_, leftGray);
    remapGray(rightRaw_, rightTable_, rightGray);
}

}  // namespace canopy::algo
