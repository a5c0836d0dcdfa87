// Allocation-free semi-global matcher (internal to DisparityStage,
// algorithm "sgm"): dense disparity at block-matching cost.
//
// Cost: 5x5 census (24 bits, kept as three byte planes) and Hamming
// distance, 0..24: invariant to the brightness and gain differences between
// the polarized sides and robust on unevenly lit bark. Aggregation:
// semi-global (Hirschmueller 2008) over 5 paths in one top-down sweep
// (left-right, right-left, top-down and the two downward diagonals), so only
// a few rows of path costs are held and everything stays in cache; 8-bit path
// costs (bounded by kSgmMaxCost + kSgmP2, no saturation needed), summed in
// 8 bits per group (3 downward, 2 horizontal), the total in 16 bits.
// Decision: the first disparity holding the minimum sum, uniqueness against
// every non-adjacent disparity, left-right check against the right-reference
// winners of the same sums, parabola subpixel fit, output as the block
// matcher (int16, 1/16 px, invalidValue where no decision).
//
// Threading: one instance per thread; allocate() at start-up, match() per
// frame never allocates.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "block_matcher.h"  // BmIsa: the one instruction-set choice of algo's kernels

namespace canopy::algo::detail {

inline constexpr int kSgmCensusRadiusPx = 2;  // 5x5 census window
inline constexpr int kSgmCensusBytes = 3;     // 24 neighbour bits
inline constexpr int kSgmMaxCost = 8 * kSgmCensusBytes;
// Smoothness penalties in census bits: P1 for a 1 px disparity change along a
// path (slanted ground), P2 for a jump (depth step). Measured on Middlebury v2
// (nonocc bad-1px after the 3x3 median, P1 2-10 x P2 32-56): P1 = 8, P2 = 32
// gave 6.6 % (P1 4 / P2 44: 8.6 %); a third of the cost range per step, P2 = 4 P1.
inline constexpr int kSgmP1 = 8;
inline constexpr int kSgmP2 = 32;
inline constexpr int kSgmPaths = 5;
inline constexpr int kSgmMaxDisparities = 256;  // winners stored as uint8
static_assert(kSgmMaxCost + kSgmP2 + kSgmP1 < 255, "8-bit path costs must not overflow");

class SgmMatcher {
  public:
    // Pins the kernels' instruction set (tests, benchmarks); false, and no
    // change, when it is not supported here.
    bool setIsa(BmIsa isa);
    BmIsa isa() const { return isa_; }

    void allocate(cv::Size sizePx, int numDisparities);

    // leftGray/rightGray: CV_8UC1 rectified. disp16: preallocated CV_16SC1,
    // 1/16 px fixed point, invalidValue where no decision. lrMaxDiffPx < 0
    // disables the left-right check. leftBand: also decide the left columns
    // x < numDisparities - 1 over the disparities d <= x that fit.
    void match(const cv::Mat& leftGray, const cv::Mat& rightGray, int uniquenessPct,
               int lrMaxDiffPx, bool leftBand, int16_t invalidValue, cv::Mat& disp16);

  private:
    void census(const cv::Mat& gray, std::vector<uint8_t>& planes);
    void reverseRightRow(int y);
    void checkRow(int lrMaxDiffPx, int16_t invalidValue, int16_t* out) const;

    BmIsa isa_ = bmBestIsa();
    int width_ = 0;
    int height_ = 0;
    int numDisparities_ = 0;
    int stride_ = 0;                       // per pixel path costs: guard, nd costs, guard
    cv::Mat padded_;                       // grey image with replicated census border
    std::vector<uint8_t> leftCensus_;      // [plane][y][x]
    std::vector<uint8_t> rightCensus_;     // [plane][y][x]
    std::vector<uint8_t> rightReversed_;   // [plane][j]: one row reversed, then nd pad
    std::vector<uint8_t> cost_;            // [x][d] census Hamming cost of the current row
    std::vector<uint8_t> horizontal_;      // two pixels of path costs per horizontal direction
    std::vector<uint8_t> vertical_;        // [2 rows][3 paths][x][stride]
    std::vector<uint8_t> verticalMin_;     // [2 rows][3 paths][x]
    std::vector<uint8_t> sumVertical_;     // [x][d] current row: the 3 downward paths summed
    std::vector<uint8_t> sumHorizontal_;   // [x][d] current row: the 2 horizontal paths summed
    std::vector<uint16_t> rightBestCost_;  // per reversed right column of the current row
    std::vector<uint16_t>
        rightBestD_;              // its winning disparity (16 bits: vectorises with the costs)
    std::vector<int> leftBestD_;  // integer winner per left column, -1 none
};

}  // namespace canopy::algo::detail
