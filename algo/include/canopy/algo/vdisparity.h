// V-disparity (per image row, a histogram over disparity) and U-disparity
// (per image column, a histogram over disparity) of a float disparity image.
// Integer counts of valid disparities rounded to the nearest px; bins
// 1 .. numDisparities-1 (0 = invalid / at infinity is never counted).
//
// Frame path: the outputs must be preallocated (allocateHistograms); the
// functions only write into them.
#pragma once

#include <opencv2/core.hpp>

namespace canopy::algo {

// vdisp: rows x numDisparities CV_32SC1; udisp: numDisparities x cols CV_32SC1.
void allocateHistograms(cv::Size imageSizePx, int numDisparities, cv::Mat& vdisp, cv::Mat& udisp);

// Fills both histograms in one pass over disparityPx (CV_32FC1, <= 0 invalid).
void computeUVDisparity(const cv::Mat& disparityPx, cv::Mat& vdisp, cv::Mat& udisp);

// Rounds a valid float disparity to its histogram bin; 0 when invalid or
// out of range.
inline int disparityBin(float dPx, int numDisparities) {
    if (!(dPx > 0.0f)) return 0;
    // d > 0 here, so truncating d + 0.5 rounds to nearest (lround is a call per pixel).
    const int bin = static_cast<int>(dPx + 0.5f);  // NOLINT(bugprone-incorrect-roundings)
    return bin < numDisparities ? bin : 0;
}

}  // namespace canopy::algo
