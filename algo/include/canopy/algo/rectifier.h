// Raw-to-rectified remap of the stereo pair plus conversion to grey for the
// matcher. With an empty calibration the input is taken as rectified and
// only converted (no copy of the colour images).
//
// Frame path: create() computes fixed-point bilinear remap tables and
// allocates every buffer; toGray() only writes into them. The remap is our
// own loop: OpenCV 4.6's cv::remap allocates per-stripe buffers on every call.
// Order: colour -> grey, then remap the grey image (a third of the work).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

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
    void toGray(const cv::Mat& leftIn, const cv::Mat& rightIn, cv::Mat& leftGray,
                cv::Mat& rightGray);

    // As toGray, and with a calibration also the rectified left colour
    // image (leftColour: CV_8UC3 preallocated at imageSizePx; a CV_8UC1
    // input gives grey in all three channels). Passthrough leaves leftColour
    // untouched: the input itself is the rectified colour image.
    void rectify(const cv::Mat& leftIn, const cv::Mat& rightIn, cv::Mat& leftGray,
                 cv::Mat& rightGray, cv::Mat& leftColour);

    // Rectified projection of the left camera (3x4, CV_64F); empty when passthrough.
    const cv::Mat& leftProjection() const { return leftProjection_; }

  private:
    Rectifier() = default;
    // Per output pixel: offset of the top-left source pixel (-1: outside,
    // output 0) and the four bilinear weights in 1/kWeightOne.
    struct RemapTable {
        std::vector<int32_t> sourceOffset;
        std::vector<std::array<uint16_t, 4>> weights;
    };
    static RemapTable buildTable(const cv::Mat& mapX, const cv::Mat& mapY);
    static void remapGray(const cv::Mat& in, const RemapTable& table, cv::Mat& out);
    static void remapColour(const cv::Mat& in, const RemapTable& table, cv::Mat& out);
    void convert(const cv::Mat& in, cv::Mat& gray) const;

    bool passthrough_ = true;
    RemapTable leftTable_, rightTable_;
    cv::Mat leftRaw_, rightRaw_;  // CV_8UC1 grey before rectification
    cv::Mat leftColourRaw_;       // CV_8UC3 dense copy of a non-continuous colour input
    cv::Mat leftProjection_;
};

}  // namespace canopy::algo
