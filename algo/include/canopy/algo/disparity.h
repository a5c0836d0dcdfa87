// Dense disparity for one rectified grey stereo pair: block matching (our
// allocation-free SAD matcher on x-gradient images, StereoBM semantics),
// our allocation-free semi-global matcher (census, 5 paths) or OpenCV
// StereoSGBM (full / 3-way), with left-right consistency, uniqueness,
// texture and speckle filtering, subpixel float output.
//
// Threading: one instance per thread. create() allocates every buffer;
// compute() with kBlockMatching or kSgm never allocates. OpenCV 4.6's SGBM
// allocates its working buffers (cv::utils::BufferArea) inside every
// compute() call, so kSgbm / kSgbm3Way are not allocation-free.
#pragma once

#include <memory>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "canopy/algo/pipeline.h"
#include "canopy/common/result.h"

namespace canopy::algo {

namespace detail {
class BlockMatcher;
class SgmMatcher;
}  // namespace detail

class DisparityStage {
  public:
    // Validates params (errors name the param) and preallocates buffers.
    static Result<DisparityStage> create(const DisparityParams& params, cv::Size imageSizePx);

    // Move-only: the workspaces belong to one instance (one thread).
    DisparityStage(DisparityStage&&) noexcept;
    DisparityStage& operator=(DisparityStage&&) noexcept;
    ~DisparityStage();

    // leftGray/rightGray: CV_8UC1 rectified, imageSizePx. disparityPx:
    // CV_32FC1 (sized by create if empty or mis-sized), <= 0 = invalid.
    void compute(const cv::Mat& leftGray, const cv::Mat& rightGray, cv::Mat& disparityPx);

    const DisparityParams& params() const { return params_; }
    cv::Size imageSize() const { return sizePx_; }

    // Validation shared with Pipeline::create(); errors name the param.
    static Status validate(const DisparityParams& params, cv::Size imageSizePx);

  private:
    DisparityStage() = default;
    void toFloat(cv::Mat& disparityPx) const;

    DisparityParams params_;
    cv::Size sizePx_;
    std::unique_ptr<detail::BlockMatcher> blockMatcher_;  // kBlockMatching (own, allocation-free)
    std::unique_ptr<detail::SgmMatcher> sgmMatcher_;      // kSgm (own, allocation-free)
    cv::Ptr<cv::StereoMatcher> sgbm_;                     // kSgbm / kSgbm3Way (OpenCV)
    cv::Mat disp16_;              // CV_16SC1, 1/16 px fixed point, left reference
    cv::Mat sgmRaw_;              // CV_16SC1, kSgm before its median filter
    cv::Mat leftPre_, rightPre_;  // CV_8UC1 x-gradient prefiltered
    cv::Mat gradient_;            // CV_32SC1, texture check scratch
    cv::Mat colAcc_;              // 1 x cols CV_32SC1, texture check scratch
    cv::Mat speckleBuf_;          // filterSpeckles scratch
};

}  // namespace canopy::algo
