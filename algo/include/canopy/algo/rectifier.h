// Raw-to-rectified remap of the stereo pair plus conversion to grey for the
// matcher. With an empty calibration the input is taken as rectified and
// only converted (no copy of the colour images).
//
// Frame path: create() computes the fixed-point remap tables and allocates
// every buffer; toGray() only writes into them.
#pragma once

#include <opencv2/core.hpp>

#include "canopy/algo/pipeline.h"
#include "canopy/common/result.h"

namespace canopy::algo {

class Rectifier {
public:
    static Result<Rectifier> create(const StereoCalibration& calibration, cv::Size imageSizePx);

    bool passthrough() const { return passthrough_; }

    // leftIn/rightIn: CV_8UC3 BGR or CV_8UC1, imageSizePx. Outputs CV_8UC1,
    // preallocated by the caller at imageSizePx.
    void toGray(const cv::Mat& leftIn, const cv::Mat& rightIn, cv::Mat& leftGray, cv::Mat& rightGray);

    // Rectified projection of the left camera (3x4, CV_64F); empty when passthrough.
    const cv::Mat& leftProjection() const { return leftProjection_; }

private:
    Rectifier() = default;
    void convert(const cv::Mat& in, cv::Mat& gray) const;

    bool passthrough_ = true;
    cv::Mat leftMap1_, leftMap2_, rightMap1_, rightMap2_;  // CV_16SC2 + CV_16UC1 fixed point
    cv::Mat leftRect_, rightRect_;                         // remapped input, input type
    cv::Mat leftProjection_;
};

}  // namespace canopy::algo
