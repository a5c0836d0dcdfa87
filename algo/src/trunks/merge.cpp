// Trunk detector, step 3b: candidates that are parts of one trunk (see
// merge.h).
#include "trunks/merge.h"

#include <algorithm>
#include <cmath>

#include "canopy/common/class_ids.h"

namespace canopy::algo::trunks {

namespace {

// a and b overlap in rows, agree in depth at their common middle row, and
// are no more than kInvalidBridgeGapM apart there with at most
// kMaxForeignFraction of the gap at another depth; together no wider than
// maxDiameterM. merged: the pair as one candidate, with the larger one's
// slant and disparity fit.
bool sameTrunk(const TrunkContext& context, const cv::Mat& disparityPx, const cv::Mat& labels,
               const Candidate& a, const Candidate& b, Candidate& merged) {
    const int top = std::max(a.vTop, b.vTop);
    const int bottom = std::min(a.vBottom, b.vBottom);
    const int shorter = std::min(a.vBottom - a.vTop, b.vBottom - b.vTop) + 1;
    if (bottom - top + 1 < shorter / 2) return false;
    const int vm = (top + bottom) / 2;
    const Candidate& big = a.pixelCount >= b.pixelCount ? a : b;
    const Candidate& small = a.pixelCount >= b.pixelCount ? b : a;
    auto at = [vm](const Candidate& c, bool left) { return c.edgeAt(left, vm); };
    const double dBigAt = big.dRef + big.dSlope * (vm - big.vRef);
    const double dSmallAt = small.dRef + small.dSlope * (vm - small.vRef);
    if (dBigAt <= 0.0 || std::abs(dBigAt - dSmallAt) > context.tolerancePx(big, dBigAt))
        return false;
    const double left = std::min(at(a, true), at(b, true));
    const double right = std::max(at(a, false), at(b, false));
    const double metresPerPx = context.camera.baselineM / dBigAt;
    if ((right - left + 1.0) * metresPerPx > context.params.maxDiameterM) return false;
    const double gapStart = std::min(at(a, false), at(b, false));
    const double gapEnd = std::max(at(a, true), at(b, true));
    if ((gapEnd - gapStart - 1.0) * metresPerPx > kInvalidBridgeGapM) return false;
    merged = big;
    merged.widthGrowthPerRow = big.widthGrowthAt(vm);
    merged.vRef = vm;
    merged.leftEdge = left;
    merged.rightEdge = right;
    merged.dRef = dBigAt;
    merged.vTop = std::min(a.vTop, b.vTop);
    merged.vBottom = std::max(a.vBottom, b.vBottom);
    merged.pixelCount = a.pixelCount + b.pixelCount;
    merged.meanDisparityPx =
        (a.meanDisparityPx * a.pixelCount + b.meanDisparityPx * b.pixelCount) / merged.pixelCount;
    merged.edgeStrength = std::max(a.edgeStrength, b.edgeStrength);
    merged.openLeft = a.openLeft || b.openLeft;
    merged.openRight = a.openRight || b.openRight;
    merged.needsTrack = a.needsTrack && b.needsTrack;
    merged.visibleHeightM = (merged.vBottom - merged.vTop + 1) * metresPerPx;
    if (gapEnd <= gapStart + 1.0) return true;  // overlapping: nothing between them
    // The gap over the common rows: another surface there means two trunks.
    int foreign = 0, width = 0;
    for (int v = top; v <= bottom; ++v) {
        const double shift = merged.slope * (v - vm);
        const int u0 = std::max(0, static_cast<int>(std::ceil(gapStart + shift)));
        const int u1 = std::min(disparityPx.cols - 1, static_cast<int>(std::floor(gapEnd + shift)));
        const double dExpected = merged.dRef + merged.dSlope * (v - vm);
        const double tol = context.tolerancePx(merged, dExpected);
        const float* d = disparityPx.ptr<float>(v);
        const uint8_t* label = labels.ptr<uint8_t>(v);
        for (int u = u0; u <= u1; ++u) {
            foreign += d[u] > 0.0f && (std::abs(static_cast<double>(d[u]) - dExpected) > tol ||
                                       label[u] == toByte(ClassId::kGround));
        }
        width += std::max(0, u1 - u0 + 1);
    }
    return foreign <= kMaxForeignFraction * width;
}

}  // namespace

void mergeSplitCandidates(const TrunkContext& context, const cv::Mat& disparityPx,
                          const cv::Mat& labels, CandidateList& candidates) {
    bool merged = true;
    while (merged) {
        merged = false;
        for (int i = 0; i < candidates.count() && !merged; ++i) {
            for (int j = i + 1; j < candidates.count() && !merged; ++j) {
                Candidate joined;
                if (!sameTrunk(context, disparityPx, labels, candidates[i], candidates[j], joined))
                    continue;
                candidates[i] = joined;
                candidates.swapRemove(j);
                merged = true;
            }
        }
    }
}

}  // namespace canopy::algo::trunks
