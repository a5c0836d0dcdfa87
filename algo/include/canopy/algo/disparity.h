// Dense disparity for one rectified grey stereo pair: OpenCV StereoBM or
// StereoSGBM (full / 3-way), left-right consistency, uniqueness, texture and
// speckle filtering, subpixel float output.
//
// Threading: one instance per thread. create() allocates every buffer;
// compute() reuses them (no allocation once sized, when OpenCV runs
// sequentially, cv::setNumThreads(0)).
#pragma once

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "canopy/algo/pipeline.h"
#include "canopy/common/result.h"

namespace canopy::algo {

class DisparityStage {
public:
    // Validates params (errors name the param) and preallocates buffers.
    static Result<DisparityStage> create(const DisparityParams& params, cv::Size imageSizePx);

    // leftGray/rightGray: CV_8UC1 rectified, imageSizePx. disparityPx:
    // CV_32FC1 (sized by create if empty or mis-sized), <= 0 = invalid.
    void compute(const cv::Mat& leftGray, const cv::Mat& rightGray, cv::Mat& disparityPx);

    const DisparityParams& params() const { return params_; }
    cv::Size imageSize() const { return sizePx_; }

    // Validation shared with Pipeline::create(); errors name the param.
    static Status validate(const DisparityParams& params, cv::Size imageSizePx);

private:
    DisparityStage() = default;
    void computeLeftRightCheck(const cv::Mat& leftGray, const cv::Mat& rightGray);
    void toFloat(cv::Mat& disparityPx) const;

    DisparityParams params_;
    cv::Size sizePx_;
    cv::Ptr<cv::StereoMatcher> matcher_;
    cv::Mat disp16_;        // CV_16SC1, 1/16 px fixed point, left reference
    cv::Mat rightDisp16_;   // CV_16SC1, right reference (LR check)
    cv::Mat leftFlipped_;   // CV_8UC1 scratch for the right-reference match
    cv::Mat rightFlipped_;
    cv::Mat gradient_;      // CV_32SC1, SGBM texture check scratch
    cv::Mat colAcc_;        // 1 x cols CV_32SC1, SGBM texture check scratch
    cv::Mat speckleBuf_;    // filterSpeckles scratch
};

}  // namespace canopy::algo
