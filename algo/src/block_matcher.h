// Allocation-free SAD block matcher on x-gradient images (internal to
// DisparityStage). Replaces cv::StereoBM on the real-time path because
// OpenCV 4.6's StereoBM allocates its stripe buffers (BufferBM/BufferArea)
// on every compute() call.
//
// Matching follows StereoBM with PREFILTER_XSOBEL: the inputs are the
// clipped horizontal Sobel response (0 .. 2*cap, cap = "no gradient"), the
// cost is the sum of absolute differences over a square block, the winner
// must beat every non-adjacent disparity by uniquenessRatioPct, and the
// subpixel offset comes from an equiangular (V) fit, which suits SAD.
//
// Threading: one instance per thread; allocate() at start-up, match() per frame.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace canopy::algo::detail {

inline constexpr int kBmMaxBlockSizePx = 31;   // keeps every block SAD within uint16
inline constexpr int kBmMaxDisparities = 256;  // winners stored as uint8

// Clipped horizontal Sobel, offset by cap: out = clamp(gx, -cap, cap) + cap.
// Border rows/columns get cap (no gradient). out is preallocated CV_8UC1.
void prefilterXSobel(const cv::Mat& gray, int cap, cv::Mat& out);

// The instruction sets the row kernels are built for (x86-64 GCC builds:
// both; otherwise baseline only). Both give the same output.
enum class BmIsa { kBaseline, kAvx2 };
bool bmIsaSupported(BmIsa isa);  // built in, and this CPU has it
BmIsa bmBestIsa();               // what a BlockMatcher uses unless told otherwise
const char* bmIsaName(BmIsa isa);

class BlockMatcher {
  public:
    // Pins the kernels' instruction set (tests, benchmarks); false, and no
    // change, when it is not supported here.
    bool setIsa(BmIsa isa);
    BmIsa isa() const { return isa_; }

    void allocate(cv::Size sizePx, int numDisparities, int blockSizePx, int cap);

    // leftPre/rightPre: prefiltered CV_8UC1. disp16: preallocated CV_16SC1,
    // 1/16 px fixed point, invalidValue where no decision. lrMaxDiffPx < 0
    // disables the left-right check. leftBand: also decide the left columns
    // whose full range would leave the image, over the disparities that fit.
    void match(const cv::Mat& leftPre, const cv::Mat& rightPre, int uniquenessPct, int lrMaxDiffPx,
               bool leftBand, int16_t invalidValue, cv::Mat& disp16);

  private:
    void reverseRight(const cv::Mat& rightPre);
    void accumulateRow(const cv::Mat& leftPre, int y, bool add);
    void evaluateRow(int uniquenessPct, bool leftBand, int16_t invalidValue, int16_t* out);
    void checkRow(int lrMaxDiffPx, int16_t invalidValue, int16_t* out) const;

    BmIsa isa_ = bmBestIsa();
    int width_ = 0;
    int height_ = 0;
    int numDisparities_ = 0;
    int radius_ = 0;
    std::vector<uint8_t> rightReversed_;  // per row: right pixels reversed, then numDisparities pad
    std::vector<uint16_t> columnSad_;     // [x][d] vertical block sums
    std::vector<uint16_t> blockSad_;      // [d] running horizontal sum for the current x
    std::vector<uint16_t> rightBestCost_;  // per reversed right column of the current row
    std::vector<uint8_t> rightBestD_;      // its winning disparity (numDisparities <= 256)
    std::vector<int> leftBestD_;           // integer winner per left column, -1 none
};

}  // namespace canopy::algo::detail
