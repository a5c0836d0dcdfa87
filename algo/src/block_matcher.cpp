// BlockMatcher (see block_matcher.h). Layout: every per-pixel cost array is
// [x][d] with d innermost, so each inner loop runs over contiguous d and the
// compiler vectorises it (this file is built with -O3).
#include "block_matcher.h"
#include "left_right_check.h"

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
            const int gx =
                (r0[x + 1] - r0[x - 1]) + 2 * (r1[x + 1] - r1[x - 1]) + (r2[x + 1] - r2[x - 1]);
            o[x] = static_cast<uint8_t>(std::clamp(gx, -cap, cap) + cap);
        }
    }
}

void BlockMatcher::allocate(cv::Size sizePx, int numDisparities, int blockSizePx, int cap) {
    width_ = sizePx.width;
    height_ = sizePx.height;
    numDisparities_ = numDisparities;
    radius_ = blockSizePx / 2;
    const size_t rowLength = static_cast<size_t>(width_) + static_cast<size_t>(numDisparities_);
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
    const size_t rowLength = static_cast<size_t>(width_) + static_cast<size_t>(numDisparities_);
    for (int y = 0; y < height_; ++y) {
        const uint8_t* src = rightPre.ptr<uint8_t>(y);
        uint8_t* dst = rightReversed_.data() + static_cast<size_t>(y) * rowLength;
        for (int j = 0; j < width_; ++j) dst[j] = src[width_ - 1 - j];
    }
}

namespace {

// Everything a row kernel reads and writes.
struct RowContext {
    const uint16_t* columnSad;
    int width;
    int numDisparities;
    int radius;
    int uniquenessPct;
    bool leftBand;
    uint16_t* blockSad;
    uint16_t* rightBestCost;
    uint8_t* rightBestD;
    int* leftBestD;
    int16_t* out;
};

namespace generic {
#include "block_matcher_kernels.inc"
}  // namespace generic

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define CANOPY_HAVE_X86_KERNELS 1
#pragma GCC push_options
#pragma GCC target("avx2")
namespace avx2 {
#include "block_matcher_kernels.inc"
}  // namespace avx2
#pragma GCC pop_options
#endif

}  // namespace

bool bmIsaSupported(BmIsa isa) {
    switch (isa) {
        case BmIsa::kBaseline:
            return true;
#ifdef CANOPY_HAVE_X86_KERNELS
        case BmIsa::kAvx2: {
            static const bool supported = __builtin_cpu_supports("avx2");
            return supported;
        }
#else
        case BmIsa::kAvx2:
            return false;
#endif
    }
    return false;
}

BmIsa bmBestIsa() {
    return bmIsaSupported(BmIsa::kAvx2) ? BmIsa::kAvx2 : BmIsa::kBaseline;
}

const char* bmIsaName(BmIsa isa) {
    switch (isa) {
        case BmIsa::kBaseline:
            return "baseline";
        case BmIsa::kAvx2:
            return "avx2";
    }
    return "?";
}

bool BlockMatcher::setIsa(BmIsa isa) {
    if (!bmIsaSupported(isa)) return false;
    isa_ = isa;
    return true;
}

void BlockMatcher::accumulateRow(const cv::Mat& leftPre, int y, bool add) {
    const uint8_t* left = leftPre.ptr<uint8_t>(y);
    const uint8_t* reversed =
        rightReversed_.data() +
        static_cast<size_t>(y) * static_cast<size_t>(width_ + numDisparities_);
    switch (isa_) {
#ifdef CANOPY_HAVE_X86_KERNELS
        case BmIsa::kAvx2:
            avx2::accumulateRowDispatch(left, reversed, width_, numDisparities_, add,
                                        columnSad_.data());
            return;
#endif
        default:
            generic::accumulateRowDispatch(left, reversed, width_, numDisparities_, add,
                                           columnSad_.data());
    }
}

// Slides the block along row y and decides each pixel whose full search
// range lies inside the image (x >= numDisparities - 1 + radius, like
// StereoBM) and, with leftBand, the pixels left of that over the part of the
// range that fits.
void BlockMatcher::evaluateRow(int uniquenessPct, bool leftBand, int16_t invalidValue,
                               int16_t* out) {
    std::fill(out, out + width_, invalidValue);
    std::fill(rightBestCost_.begin(), rightBestCost_.end(), std::numeric_limits<uint16_t>::max());
    std::fill(leftBestD_.begin(), leftBestD_.end(), -1);
    const RowContext context{columnSad_.data(),
                             width_,
                             numDisparities_,
                             radius_,
                             uniquenessPct,
                             leftBand,
                             blockSad_.data(),
                             rightBestCost_.data(),
                             rightBestD_.data(),
                             leftBestD_.data(),
                             out};
    switch (isa_) {
#ifdef CANOPY_HAVE_X86_KERNELS
        case BmIsa::kAvx2:
            avx2::evaluateRowDispatch(context);
            return;
#endif
        default:
            generic::evaluateRowDispatch(context);
    }
}

void BlockMatcher::checkRow(int lrMaxDiffPx, int16_t invalidValue, int16_t* out) const {
    leftRightCheckRow(width_, leftBestD_.data(), rightBestCost_.data(), rightBestD_.data(),
                      lrMaxDiffPx, invalidValue, out);
}

void BlockMatcher::match(const cv::Mat& leftPre, const cv::Mat& rightPre, int uniquenessPct,
                         int lrMaxDiffPx, bool leftBand, int16_t invalidValue, cv::Mat& disp16) {
    reverseRight(rightPre);
    std::fill(columnSad_.begin(), columnSad_.end(), uint16_t{0});
    for (int y = 0; y < height_; ++y) {
        int16_t* out = disp16.ptr<int16_t>(y);
        if (y - radius_ < 0 || y + radius_ >= height_) {
            for (int x = 0; x < width_; ++x) out[x] = invalidValue;
            if (y - radius_ < 0) accumulateRow(leftPre, y, -1);  // rows 0 .. r-1 of the first block
            continue;
        }
        if (y == radius_)
            for (int yy = radius_; yy <= 2 * radius_; ++yy) accumulateRow(leftPre, yy, true);
        else {
            accumulateRow(leftPre, y + radius_, true);
            accumulateRow(leftPre, y - radius_ - 1, false);
        }
        evaluateRow(uniquenessPct, leftBand, invalidValue, out);
        if (lrMaxDiffPx >= 0) checkRow(lrMaxDiffPx, invalidValue, out);
    }
}

}  // namespace canopy::algo::detail
