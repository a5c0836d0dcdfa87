// DisparityStage: our block matcher or OpenCV's SGBM, with preallocated
// buffers and the validity checks that keep invalid pixels meaningful (see
// disparity.h).
#include "canopy/algo/disparity.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>

#include <opencv2/imgproc.hpp>

#include "block_matcher.h"
#include "sgm_matcher.h"

namespace canopy::algo {

namespace {

constexpr int kDispScale = cv::StereoMatcher::DISP_SCALE;  // OpenCV fixed point: 1/16 px
constexpr int kMinBlockSizePx = 5;  // block matching lower limit (as StereoBM)
constexpr int kMinSgbmBlockSizePx = 3;
constexpr int kMaxBlockSizePx = 255;  // StereoBM upper limit
constexpr int kMaxUniquenessPct = 100;
constexpr int kPreFilterCap = 31;  // clip of the x-gradient prefilter (BM and SGBM)
constexpr int kSgbmP1PerPx = 8;    // smoothness penalties per block pixel (OpenCV's advice)
constexpr int kSgbmP2PerPx = 32;
constexpr int16_t kInvalid16 = -kDispScale;
constexpr int kSgmMedianPx = 3;  // median window after semi-global matching  // minDisparity 0 ->
                                 // OpenCV marks invalid as -16

Error paramError(const std::string& name, const std::string& why) {
    return Error{"disparity." + name + ": " + why};
}

// SGBM matches Birchfield-Tomasi costs on the clipped x-gradient
// (preFilterCap), so brightness offsets between the sides cancel too.
cv::Ptr<cv::StereoMatcher> makeSgbm(const DisparityParams& p) {
    const int area = p.blockSizePx * p.blockSizePx;
    const int mode = p.algorithm == DisparityAlgorithm::kSgbm ? cv::StereoSGBM::MODE_SGBM
                                                              : cv::StereoSGBM::MODE_SGBM_3WAY;
    return cv::StereoSGBM::create(0, p.numDisparities, p.blockSizePx, kSgbmP1PerPx * area,
                                  kSgbmP2PerPx * area, p.lrMaxDiffPx, kPreFilterCap,
                                  p.uniquenessRatioPct, 0, 0, mode);
}

// Clipped |Sobel x| summed over a block, as StereoBM's texture measure with
// the XSOBEL prefilter; used to apply textureThreshold to SGBM too.
// grad: CV_32SC1 image scratch, colAcc: 1 x cols CV_32SC1 scratch.
void clippedGradient(const cv::Mat& gray, cv::Mat& grad) {
    std::fill(grad.ptr<int>(0), grad.ptr<int>(0) + grad.total(), 0);
    for (int y = 1; y < gray.rows - 1; ++y) {
        const uint8_t* r0 = gray.ptr<uint8_t>(y - 1);
        const uint8_t* r1 = gray.ptr<uint8_t>(y);
        const uint8_t* r2 = gray.ptr<uint8_t>(y + 1);
        int* g = grad.ptr<int>(y);
        for (int x = 1; x < gray.cols - 1; ++x) {
            const int gx =
                (r0[x + 1] - r0[x - 1]) + 2 * (r1[x + 1] - r1[x - 1]) + (r2[x + 1] - r2[x - 1]);
            g[x] = std::min(std::abs(gx), kPreFilterCap);
        }
    }
}

// Horizontal running block sum of one row of column sums; invalidates the
// disparity where the block texture is below threshold.
void invalidateRow(const int* colAcc, int cols, int blockSizePx, int threshold, int16_t* disp) {
    const int radius = blockSizePx / 2;
    int acc = 0;
    for (int x = 0; x < cols + radius; ++x) {
        if (x < cols) acc += colAcc[x];
        if (x >= blockSizePx) acc -= colAcc[x - blockSizePx];
        const int xOut = x - radius;
        if (xOut >= 0 && acc < threshold) disp[xOut] = kInvalid16;
    }
}

void invalidateLowTexture(const cv::Mat& gray, int blockSizePx, int threshold, cv::Mat& grad,
                          cv::Mat& colAcc, cv::Mat& disp16) {
    clippedGradient(gray, grad);
    int* acc = colAcc.ptr<int>(0);
    std::fill(acc, acc + gray.cols, 0);
    const int radius = blockSizePx / 2;
    for (int y = 0; y < gray.rows + radius; ++y) {
        if (y < gray.rows) {
            const int* in = grad.ptr<int>(y);
            for (int x = 0; x < gray.cols; ++x) acc[x] += in[x];
        }
        if (y >= blockSizePx) {
            const int* out = grad.ptr<int>(y - blockSizePx);
            for (int x = 0; x < gray.cols; ++x) acc[x] -= out[x];
        }
        const int yOut = y - radius;
        if (yOut >= 0)
            invalidateRow(acc, gray.cols, blockSizePx, threshold, disp16.ptr<int16_t>(yOut));
    }
}

}  // namespace

Status DisparityStage::validate(const DisparityParams& p, cv::Size size) {
    if (size.width <= 0 || size.height <= 0)
        return Error{"disparity: image size must be positive, got " + std::to_string(size.width) +
                     "x" + std::to_string(size.height)};
    if (p.numDisparities <= 0 || p.numDisparities % 16 != 0)
        return paramError("num_disparities", "must be a positive multiple of 16, got " +
                                                 std::to_string(p.numDisparities));
    if (p.numDisparities >= size.width)
        return paramError("num_disparities", "must be smaller than the image width");
    const int minBlock =
        p.algorithm == DisparityAlgorithm::kBlockMatching ? kMinBlockSizePx : kMinSgbmBlockSizePx;
    if (p.blockSizePx % 2 == 0 || p.blockSizePx < minBlock || p.blockSizePx > kMaxBlockSizePx)
        return paramError("block_size_px", "must be odd and in [" + std::to_string(minBlock) +
                                               ", 255], got " + std::to_string(p.blockSizePx));
    if (p.algorithm == DisparityAlgorithm::kBlockMatching &&
        p.numDisparities > detail::kBmMaxDisparities)
        return paramError("num_disparities", "must be <= 256 for block matching");
    if (p.algorithm == DisparityAlgorithm::kBlockMatching &&
        p.blockSizePx > detail::kBmMaxBlockSizePx)
        return paramError("block_size_px",
                          "must be <= 31 for block matching, got " + std::to_string(p.blockSizePx));
    if (p.algorithm == DisparityAlgorithm::kSgm && p.numDisparities > detail::kSgmMaxDisparities)
        return paramError("num_disparities", "must be <= 256 for sgm");
    if (p.blockSizePx >= size.height || p.blockSizePx >= size.width)
        return paramError("block_size_px", "must be smaller than the image");
    if (p.textureThreshold < 0) return paramError("texture_threshold", "must be >= 0");
    if (p.uniquenessRatioPct < 0 || p.uniquenessRatioPct > kMaxUniquenessPct)
        return paramError("uniqueness_ratio_pct", "must be in [0, 100]");
    if (p.lrMaxDiffPx > p.numDisparities)
        return paramError("lr_max_diff_px", "must be < 0 (off) or <= num_disparities");
    if (p.speckleWindowPx < 0) return paramError("speckle_window_px", "must be >= 0 (0 disables)");
    if (p.speckleRangePx < 0 || (p.speckleWindowPx > 0 && p.speckleRangePx == 0))
        return paramError("speckle_range_px", "must be > 0 when the speckle filter is on");
    return Status::success();
}

DisparityStage::DisparityStage(DisparityStage&&) noexcept = default;
DisparityStage& DisparityStage::operator=(DisparityStage&&) noexcept = default;
DisparityStage::~DisparityStage() = default;

Result<DisparityStage> DisparityStage::create(const DisparityParams& params, cv::Size imageSizePx) {
    if (Status valid = validate(params, imageSizePx); !valid) return valid.error();
    DisparityStage stage;
    stage.params_ = params;
    stage.sizePx_ = imageSizePx;
    if (params.algorithm == DisparityAlgorithm::kBlockMatching) {
        stage.blockMatcher_ = std::make_unique<detail::BlockMatcher>();
        stage.blockMatcher_->allocate(imageSizePx, params.numDisparities, params.blockSizePx,
                                      kPreFilterCap);
        stage.leftPre_.create(imageSizePx, CV_8UC1);
        stage.rightPre_.create(imageSizePx, CV_8UC1);
    } else if (params.algorithm == DisparityAlgorithm::kSgm) {
        stage.sgmMatcher_ = std::make_unique<detail::SgmMatcher>();
        stage.sgmMatcher_->allocate(imageSizePx, params.numDisparities);
        stage.sgmRaw_.create(imageSizePx, CV_16SC1);
    } else {
        stage.sgbm_ = makeSgbm(params);
    }
    stage.disp16_.create(imageSizePx, CV_16SC1);
    stage.gradient_.create(imageSizePx, CV_32SC1);
    stage.colAcc_.create(1, imageSizePx.width, CV_32SC1);
    // filterSpeckles' own layout: per pixel a Point2s, an int label and a byte.
    const int speckleBytes = imageSizePx.area() * static_cast<int>(sizeof(cv::Point_<int16_t>) +
                                                                   sizeof(int) + sizeof(uchar));
    stage.speckleBuf_.create(speckleBytes, 1, CV_8U);
    return stage;
}

void DisparityStage::compute(const cv::Mat& leftGray, const cv::Mat& rightGray,
                             cv::Mat& disparityPx) {
    if (disparityPx.size() != sizePx_ || disparityPx.type() != CV_32FC1)
        disparityPx.create(sizePx_, CV_32FC1);
    if (params_.algorithm == DisparityAlgorithm::kBlockMatching) {
        detail::prefilterXSobel(leftGray, kPreFilterCap, leftPre_);
        detail::prefilterXSobel(rightGray, kPreFilterCap, rightPre_);
        blockMatcher_->match(leftPre_, rightPre_, params_.uniquenessRatioPct, params_.lrMaxDiffPx,
                             params_.matchLeftBand, kInvalid16, disp16_);
    } else if (params_.algorithm == DisparityAlgorithm::kSgm) {
        sgmMatcher_->match(leftGray, rightGray, params_.uniquenessRatioPct, params_.lrMaxDiffPx,
                           params_.matchLeftBand, kInvalid16, sgmRaw_);
        // SGM's isolated outliers and one-pixel holes (Hirschmueller 2008's
        // median step): on Middlebury v2 bad-1px 12.2 % -> 6.6 %.
        cv::medianBlur(sgmRaw_, disp16_, kSgmMedianPx);
    } else {
        sgbm_->compute(leftGray, rightGray, disp16_);  // LR check inside (disp12MaxDiff)
    }
    if (params_.textureThreshold > 0)
        invalidateLowTexture(leftGray, params_.blockSizePx, params_.textureThreshold, gradient_,
                             colAcc_, disp16_);
    if (params_.speckleWindowPx > 0)
        cv::filterSpeckles(disp16_, kInvalid16, params_.speckleWindowPx,
                           params_.speckleRangePx * kDispScale, speckleBuf_);
    toFloat(disparityPx);
}

void DisparityStage::toFloat(cv::Mat& disparityPx) const {
    constexpr float kPxPerUnit = 1.0f / static_cast<float>(kDispScale);
    for (int y = 0; y < sizePx_.height; ++y) {
        const int16_t* s = disp16_.ptr<int16_t>(y);
        float* d = disparityPx.ptr<float>(y);
        for (int x = 0; x < sizePx_.width; ++x)
            d[x] = s[x] > 0 ? static_cast<float>(s[x]) * kPxPerUnit : -1.0f;
    }
}

}  // namespace canopy::algo
