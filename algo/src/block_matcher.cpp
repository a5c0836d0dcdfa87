// BlockMatcher (see block_matcher.h). Layout: every per-pixel cost array is
// [x][d] with d innermost, so each inner loop runs over contiguous d and the
// compiler vectorises it (this file is built with -O3).
#include "block_matcher.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <limits>

namespace canopy::algo::detail {

namespace {

constexpr int kSubpixelScale = 16;  // output fixed point, as OpenCV: 1/16 px
constexpr int kPercent = 100;

}  // namespace

void prefilterXSobel(const cv::Mat& gray, int cap, cv::Mat& out) {
    const int rows = gray.rows, cols = gray.cols;
    std::memset(out.ptr<uint8_t>(0), cap, static_cast<size_t>(cols));
    std::memset(out.ptr<uint8_t>(rows - 1), cap, static_cast<size_t>(cols));
    for (int y = 1; y < rows - 1; ++y) {
        const uint8_t* r0 = gray.ptr<uint8_t>(y - 1);
        const uint8_t* r1 = gray.ptr<uint8_t>(y);
        const uint8_t* r2 = gray.ptr<uint8_t>(y + 1);
        uint8_t* o = out.ptr<uint8_t>(y);
        o[0] = o[cols - 1] = static_cast<uint8_t>(cap);
        for (int x = 1; x < cols - 1; ++x) {
            const int gx = (r0[x + 1] - r0[x - 1]) + 2 * (r1[x + 1] - r1[x - 1]) + (r2[x + 1] - r2[x - 1]);
            o[x] = static_cast<uint8_t>(std::clamp(gx, -cap, cap) + cap);
        }
    }
}

void BlockMatcher::allocate(cv::Size sizePx, int numDisparities, int blockSizePx, int cap) {
    width_ = sizePx.width;
    height_ = sizePx.height;
    numDisparities_ = numDisparities;
    radius_ = blockSizePx / 2;
    const auto rowLength = static_cast<size_t>(width_ + numDisparities_);
    // The pad after each reversed row stands for pixels left of the image:
    // "no gradient", so costs there are finite and never used for output.
    rightReversed_.assign(rowLength * static_cast<size_t>(height_), static_cast<uint8_t>(cap));
    columnSad_.assign(static_cast<size_t>(width_) * static_cast<size_t>(numDisparities_), 0);
    blockSad_.assign(static_cast<size_t>(numDisparities_), 0);
    rightBestCost_.assign(static_cast<size_t>(width_), 0);
    rightBestD_.assign(static_cast<size_t>(width_), 0);
    leftBestD_.assign(static_cast<size_t>(width_), -1);
}

// rightReversed_[y][j] = right[y][W-1-j]: then right[x-d] = reversed[W-1-x+d],
// contiguous and increasing in d.
void BlockMatcher::reverseRight(const cv::Mat& rightPre) {
    const size_t rowLength = static_cast<size_t>(width_ + numDisparities_);
    for (int y = 0; y < height_; ++y) {
        const uint8_t* src = rightPre.ptr<uint8_t>(y);
        uint8_t* dst = rightReversed_.data() + static_cast<size_t>(y) * rowLength;
        for (int j = 0; j < width_; ++j) dst[j] = src[width_ - 1 - j];
    }
}

namespace {

// Hot loops as free functions so that they can be cloned for AVX2 (picked
// at load time by the CPU; the default clone is plain x86-64 SSE2).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define CANOPY_HOT_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define CANOPY_HOT_CLONES
#endif

CANOPY_HOT_CLONES
void accumulate(const uint8_t* left, const uint8_t* reversed, int width, int nd, bool add, uint16_t* columnSad) {
    for (int x = 0; x < width; ++x) {
        const int l = left[x];
        const uint8_t* __restrict r = reversed + (width - 1 - x);
        uint16_t* __restrict col = columnSad + static_cast<size_t>(x) * static_cast<size_t>(nd);
        if (add)
            for (int d = 0; d < nd; ++d) col[d] = static_cast<uint16_t>(col[d] + std::abs(l - r[d]));
        else
            for (int d = 0; d < nd; ++d) col[d] = static_cast<uint16_t>(col[d] - std::abs(l - r[d]));
    }
}

CANOPY_HOT_CLONES
void slide(uint16_t* __restrict sad, const uint16_t* __restrict in, const uint16_t* __restrict out, int nd) {
    for (int d = 0; d < nd; ++d) sad[d] = static_cast<uint16_t>(sad[d] + in[d] - out[d]);
}

CANOPY_HOT_CLONES
uint16_t minimum(const uint16_t* __restrict sad, int nd) {
    uint16_t best = sad[0];
    for (int d = 1; d < nd; ++d) best = std::min(best, sad[d]);
    return best;
}

// Right-reference winner: right pixel xr sees cost sad[d] from left pixel
// x = xr + d. With the right row stored reversed (j = W-1-xr), the d loop
// runs over contiguous memory.
CANOPY_HOT_CLONES
void updateRightWinner(const uint16_t* __restrict sad, uint16_t* __restrict bestCost, uint8_t* __restrict bestD, int nd) {
    for (int d = 0; d < nd; ++d) {
        const bool better = sad[d] < bestCost[d];
        bestCost[d] = better ? sad[d] : bestCost[d];
        bestD[d] = better ? static_cast<uint8_t>(d) : bestD[d];
    }
}

CANOPY_HOT_CLONES
int countRivals(const uint16_t* __restrict sad, int nd, int threshold, int bestD) {
    int rivals = 0;
    for (int d = 0; d < nd; ++d) rivals += (sad[d] <= threshold) & ((d < bestD - 1) | (d > bestD + 1));
    return rivals;
}

}  // namespace

void BlockMatcher::accumulateRow(const cv::Mat& leftPre, int y, bool add) {
    const uint8_t* reversed = rightReversed_.data() + static_cast<size_t>(y) * static_cast<size_t>(width_ + numDisparities_);
    accumulate(leftPre.ptr<uint8_t>(y), reversed, width_, numDisparities_, add, columnSad_.data());
}

// Slides the block along row y and decides each pixel whose full search
// range lies inside the image (x >= numDisparities - 1 + radius, like StereoBM).
void BlockMatcher::evaluateRow(int uniquenessPct, int16_t invalidValue, int16_t* out) {
    const int nd = numDisparities_;
    const int r = radius_;
    uint16_t* sad = blockSad_.data();
    std::fill(sad, sad + nd, uint16_t{0});
    std::fill(out, out + width_, invalidValue);
    std::fill(rightBestCost_.begin(), rightBestCost_.end(), std::numeric_limits<uint16_t>::max());
    std::fill(leftBestD_.begin(), leftBestD_.end(), -1);
    for (int x = 0; x < 2 * r + 1 && x < width_; ++x) {
        const uint16_t* col = columnSad_.data() + static_cast<size_t>(x) * static_cast<size_t>(nd);
        for (int d = 0; d < nd; ++d) sad[d] = static_cast<uint16_t>(sad[d] + col[d]);
    }
    const int firstX = nd - 1 + r;
    for (int x = r; x < width_ - r; ++x) {
        if (x > r)
            slide(sad, columnSad_.data() + static_cast<size_t>(x + r) * static_cast<size_t>(nd),
                  columnSad_.data() + static_cast<size_t>(x - r - 1) * static_cast<size_t>(nd), nd);
        if (x < firstX) continue;
        const auto j = static_cast<size_t>(width_ - 1 - x);
        updateRightWinner(sad, rightBestCost_.data() + j, rightBestD_.data() + j, nd);
        const uint16_t best = minimum(sad, nd);
        int bestD = 0;
        while (sad[bestD] != best) ++bestD;
        if (uniquenessPct > 0 && countRivals(sad, nd, best + best * uniquenessPct / kPercent, bestD) > 0) continue;
        if (bestD == 0 || bestD == nd - 1) continue;  // no interpolation at the range ends: no decision
        const int next = sad[bestD + 1], prev = sad[bestD - 1];
        const int denom = 2 * (std::max(next, prev) - best);
        const int offset16 = denom > 0 ? ((prev - next) * kSubpixelScale + (prev > next ? denom / 2 : -denom / 2)) / denom : 0;
        out[x] = static_cast<int16_t>(bestD * kSubpixelScale + offset16);
        leftBestD_[static_cast<size_t>(x)] = bestD;
    }
}

// Left-right consistency at integer precision (as StereoSGBM's
// disp12MaxDiff): the right pixel a left pixel lands on must pick the same
// disparity within lrMaxDiffPx. Right pixels without any candidate (image
// border) give no evidence and keep the left pixel.
void BlockMatcher::checkRow(int lrMaxDiffPx, int16_t invalidValue, int16_t* out) const {
    for (int x = 0; x < width_; ++x) {
        const int d = leftBestD_[static_cast<size_t>(x)];
        if (d < 0) continue;
        const auto j = static_cast<size_t>(width_ - 1 - (x - d));
        if (rightBestCost_[j] == std::numeric_limits<uint16_t>::max()) continue;
        if (std::abs(static_cast<int>(rightBestD_[j]) - d) > lrMaxDiffPx) out[x] = invalidValue;
    }
}

void BlockMatcher::match(const cv::Mat& leftPre, const cv::Mat& rightPre, int uniquenessPct, int lrMaxDiffPx,
                         int16_t invalidValue, cv::Mat& disp16) {
    reverseRight(rightPre);
    std::fill(columnSad_.begin(), columnSad_.end(), uint16_t{0});
    for (int y = 0; y < height_; ++y) {
        int16_t* out = disp16.ptr<int16_t>(y);
        if (y - radius_ < 0 || y + radius_ >= height_) {
            for (int x = 0; x < width_; ++x) out[x] = invalidValue;
            if (y - radius_ < 0) accumulateRow(leftPre, y, true);  // rows 0 .. r-1 of the first block
            continue;
        }
        if (y == radius_)
            for (int yy = radius_; yy <= 2 * radius_; ++yy) accumulateRow(leftPre, yy, true);
        else {
            accumulateRow(leftPre, y + radius_, true);
            accumulateRow(leftPre, y - radius_ - 1, false);
        }
        evaluateRow(uniquenessPct, invalidValue, out);
        if (lrMaxDiffPx >= 0) checkRow(lrMaxDiffPx, invalidValue, out);
    }
}

}  // namespace canopy::algo::detail
