// SgmMatcher (see sgm_matcher.h). Layout: every per-pixel cost array is
// [x][d] with d innermost, so each inner loop runs over contiguous d and the
// compiler vectorises it (this file is built with -O3). Only the current
// row's costs and sums and two rows of downward path costs are held.
#include "sgm_matcher.h"
#include "left_right_check.h"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <utility>

namespace canopy::algo::detail {

namespace {

constexpr int kSgmSubpixelScale = 16;  // output fixed point, as OpenCV: 1/16 px
constexpr int kSgmPercent = 100;
constexpr int kSgmMinBandRange = 3;  // a band winner needs both neighbours inside its range
constexpr int kCensusSidePx = 2 * kSgmCensusRadiusPx + 1;
constexpr int kVerticalPaths = 3;
// A guard beside every pixel's path costs: never the minimum, and +P1 stays in 8 bits.
constexpr uint8_t kPathGuard = 255 - kSgmP1;
constexpr int kHorizontalPaths = 2;
static_assert(kVerticalPaths * (kSgmMaxCost + kSgmP2) <= 255 &&
                  kHorizontalPaths * (kSgmMaxCost + kSgmP2) <= 255,
              "the partial sums fit 8 bits");
static_assert(kVerticalPaths + kHorizontalPaths == kSgmPaths);
static_assert(kCensusSidePx * kCensusSidePx - 1 == 8 * kSgmCensusBytes,
              "census bits fill the planes");

// The census neighbours in plane order: {row in the window, column in the window}.
constexpr size_t kCensusBits = size_t{8} * kSgmCensusBytes;
constexpr std::array<std::array<int, 2>, kCensusBits> censusOffsets() {
    std::array<std::array<int, 2>, kCensusBits> offsets{};
    size_t i = 0;
    for (int dy = 0; dy < kCensusSidePx; ++dy)
        for (int dx = 0; dx < kCensusSidePx; ++dx)
            if (dy != kSgmCensusRadiusPx || dx != kSgmCensusRadiusPx) offsets[i++] = {dy, dx};
    return offsets;
}
constexpr auto kCensusOffsets = censusOffsets();

// Everything a row kernel reads and writes.
struct SgmRowContext {
    const uint8_t* left[kSgmCensusBytes];           // census planes of the left row
    const uint8_t* rightReversed[kSgmCensusBytes];  // right row reversed, then nd pad
    int width;
    int numDisparities;
    int stride;
    int uniquenessPct;
    bool leftBand;
    bool firstRow;
    uint8_t* cost;
    uint8_t* horizontal;
    const uint8_t* prevVertical;
    const uint8_t* prevVerticalMin;
    uint8_t* curVertical;
    uint8_t* curVerticalMin;
    uint8_t* sumVertical;    // [x][d] the 3 downward paths' costs summed
    uint8_t* sumHorizontal;  // [x][d] the 2 horizontal paths' costs summed
    uint16_t* rightBestCost;
    uint16_t* rightBestD;
    int* leftBestD;
    int16_t* out;
};

namespace generic {
#include "sgm_matcher_kernels.inc"
}  // namespace generic

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define CANOPY_HAVE_SGM_X86_KERNELS 1
#pragma GCC push_options
#pragma GCC target("avx2")
namespace avx2 {
#include "sgm_matcher_kernels.inc"
}  // namespace avx2
#pragma GCC pop_options
#endif

}  // namespace

bool SgmMatcher::setIsa(BmIsa isa) {
    if (!bmIsaSupported(isa)) return false;
    isa_ = isa;
    return true;
}

void SgmMatcher::allocate(cv::Size sizePx, int numDisparities) {
    width_ = sizePx.width;
    height_ = sizePx.height;
    numDisparities_ = numDisparities;
    stride_ = numDisparities + 2;
    const auto w = static_cast<size_t>(width_);
    const auto pixels = w * static_cast<size_t>(height_);
    const auto nd = static_cast<size_t>(numDisparities_);
    const auto stride = static_cast<size_t>(stride_);
    padded_.create(height_ + 2 * kSgmCensusRadiusPx, width_ + 2 * kSgmCensusRadiusPx, CV_8UC1);
    leftCensus_.assign(kSgmCensusBytes * pixels, 0);
    rightCensus_.assign(kSgmCensusBytes * pixels, 0);
    // The pad stands for pixels left of the image; their costs are replaced
    // by the maximum, so its value does not matter.
    rightReversed_.assign(kSgmCensusBytes * (w + nd), 0);
    cost_.assign(w * nd, 0);
    horizontal_.assign(4 * stride, kPathGuard);  // two pixels per direction
    vertical_.assign(size_t{2} * kVerticalPaths * w * stride, kPathGuard);
    verticalMin_.assign(size_t{2} * kVerticalPaths * w, 0);
    sumVertical_.assign(w * nd, 0);
    sumHorizontal_.assign(w * nd, 0);
    rightBestCost_.assign(w, 0);
    rightBestD_.assign(w, 0);
    leftBestD_.assign(w, -1);
}

// Replicates the border into padded_, then one byte plane at a time.
void SgmMatcher::census(const cv::Mat& gray, std::vector<uint8_t>& planes) {
    const int r = kSgmCensusRadiusPx;
    for (int y = 0; y < padded_.rows; ++y) {
        const uint8_t* src = gray.ptr<uint8_t>(std::clamp(y - r, 0, height_ - 1));
        uint8_t* dst = padded_.ptr<uint8_t>(y);
        std::memset(dst, src[0], static_cast<size_t>(r));
        std::memcpy(dst + r, src, static_cast<size_t>(width_));
        std::memset(dst + r + width_, src[width_ - 1], static_cast<size_t>(r));
    }
    const auto pixels = static_cast<size_t>(width_) * static_cast<size_t>(height_);
    for (int y = 0; y < height_; ++y) {
        const uint8_t* rows[kCensusSidePx];
        for (int i = 0; i < kCensusSidePx; ++i) rows[i] = padded_.ptr<uint8_t>(y + i);
        for (int b = 0; b < kSgmCensusBytes; ++b) {
            int offsets[8][2];
            for (int i = 0; i < 8; ++i) {
                const auto bit = size_t{8} * static_cast<size_t>(b) + static_cast<size_t>(i);
                offsets[i][0] = kCensusOffsets[bit][0];
                offsets[i][1] = kCensusOffsets[bit][1];
            }
            uint8_t* out = planes.data() + static_cast<size_t>(b) * pixels +
                           static_cast<size_t>(y) * static_cast<size_t>(width_);
            switch (isa_) {
#ifdef CANOPY_HAVE_SGM_X86_KERNELS
                case BmIsa::kAvx2:
                    avx2::censusPlaneRow(rows, offsets, width_, out);
                    break;
#endif
                default:
                    generic::censusPlaneRow(rows, offsets, width_, out);
            }
        }
    }
}

// rightReversed_[b][j] = right census plane b at column W-1-j of row y.
void SgmMatcher::reverseRightRow(int y) {
    const auto pixels = static_cast<size_t>(width_) * static_cast<size_t>(height_);
    const auto rowLength = static_cast<size_t>(width_) + static_cast<size_t>(numDisparities_);
    for (int b = 0; b < kSgmCensusBytes; ++b) {
        const uint8_t* src = rightCensus_.data() + static_cast<size_t>(b) * pixels +
                             static_cast<size_t>(y) * static_cast<size_t>(width_);
        uint8_t* dst = rightReversed_.data() + static_cast<size_t>(b) * rowLength;
        for (int j = 0; j < width_; ++j) dst[j] = src[width_ - 1 - j];
    }
}

void SgmMatcher::checkRow(int lrMaxDiffPx, int16_t invalidValue, int16_t* out) const {
    leftRightCheckRow(width_, leftBestD_.data(), rightBestCost_.data(), rightBestD_.data(),
                      lrMaxDiffPx, invalidValue, out);
}

void SgmMatcher::match(const cv::Mat& leftGray, const cv::Mat& rightGray, int uniquenessPct,
                       int lrMaxDiffPx, bool leftBand, int16_t invalidValue, cv::Mat& disp16) {
    census(leftGray, leftCensus_);
    census(rightGray, rightCensus_);
    const auto w = static_cast<size_t>(width_);
    const auto pixels = w * static_cast<size_t>(height_);
    const auto rowLength = w + static_cast<size_t>(numDisparities_);
    const auto verticalRow = kVerticalPaths * w * static_cast<size_t>(stride_);
    const auto verticalMinRow = kVerticalPaths * w;
    SgmRowContext c{};
    for (int b = 0; b < kSgmCensusBytes; ++b)
        c.rightReversed[b] = rightReversed_.data() + static_cast<size_t>(b) * rowLength;
    c.width = width_;
    c.numDisparities = numDisparities_;
    c.stride = stride_;
    c.uniquenessPct = uniquenessPct;
    c.leftBand = leftBand;
    c.cost = cost_.data();
    c.horizontal = horizontal_.data();
    c.sumVertical = sumVertical_.data();
    c.sumHorizontal = sumHorizontal_.data();
    c.rightBestCost = rightBestCost_.data();
    c.rightBestD = rightBestD_.data();
    c.leftBestD = leftBestD_.data();
    for (int y = 0; y < height_; ++y) {
        const auto parity = static_cast<size_t>(y & 1);
        for (int b = 0; b < kSgmCensusBytes; ++b)
            c.left[b] =
                leftCensus_.data() + static_cast<size_t>(b) * pixels + static_cast<size_t>(y) * w;
        reverseRightRow(y);
        c.firstRow = y == 0;
        c.prevVertical = vertical_.data() + (1 - parity) * verticalRow;
        c.prevVerticalMin = verticalMin_.data() + (1 - parity) * verticalMinRow;
        c.curVertical = vertical_.data() + parity * verticalRow;
        c.curVerticalMin = verticalMin_.data() + parity * verticalMinRow;
        c.out = disp16.ptr<int16_t>(y);
        std::fill(c.out, c.out + width_, invalidValue);
        std::fill(rightBestCost_.begin(), rightBestCost_.end(),
                  std::numeric_limits<uint16_t>::max());
        std::fill(leftBestD_.begin(), leftBestD_.end(), -1);
        switch (isa_) {
#ifdef CANOPY_HAVE_SGM_X86_KERNELS
            case BmIsa::kAvx2:
                avx2::processRowDispatch(c);
                break;
#endif
            default:
                generic::processRowDispatch(c);
        }
        if (lrMaxDiffPx >= 0) checkRow(lrMaxDiffPx, invalidValue, c.out);
    }
}

}  // namespace canopy::algo::detail
