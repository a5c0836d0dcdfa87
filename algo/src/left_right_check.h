// The left-right consistency check that both matchers (block matcher, SGM)
// run on each row after choosing the left winners. Perception thread.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <limits>

namespace canopy::algo::detail {

// At integer precision (as StereoSGBM's disp12MaxDiff): the right pixel a
// left pixel lands on must pick the same disparity within lrMaxDiffPx, else
// the left pixel becomes invalidValue. Right pixels without any candidate
// (image border: cost still at its maximum) give no evidence and keep it.
// leftBestD: winner per left column, -1 none; rightBestCost/rightBestD per
// reversed right column (j = width - 1 - xr).
template <typename RightDisparity>
void leftRightCheckRow(int width, const int* leftBestD, const uint16_t* rightBestCost,
                       const RightDisparity* rightBestD, int lrMaxDiffPx, int16_t invalidValue,
                       int16_t* out) {
    for (int x = 0; x < width; ++x) {
        const int d = leftBestD[x];
        if (d < 0) continue;
        const auto j = static_cast<size_t>(width - 1 - (x - d));
        if (rightBestCost[j] == std::numeric_limits<uint16_t>::max()) continue;
        if (std::abs(static_cast<int>(rightBestD[j]) - d) > lrMaxDiffPx) out[x] = invalidValue;
    }
}

}  // namespace canopy::algo::detail
