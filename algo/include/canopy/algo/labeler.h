// Per-pixel classes from disparity and the ground geometry: ground where the
// pixel's 3D point lies within maxHeightAboveGroundM of the fitted plane
// (metres, not rows) below the horizon, obstacle where it stands higher
// (up to maxObstacleHeightM), unknown otherwise. Optional trunk refinement of
// obstacle pixels from tall U-disparity columns.
//
// Frame path: writes into preallocated CV_8UC1 images, no allocation.
#pragma once

#include <opencv2/core.hpp>

#include "canopy/algo/ground_geometry.h"
#include "canopy/algo/pipeline.h"

namespace canopy::algo {

// disparityPx CV_32FC1; labels, confidence CV_8UC1 of the same size.
void labelPixels(const cv::Mat& disparityPx, const GroundGeometry& geometry, const GroundParams& params,
                 cv::Mat& labels, cv::Mat& confidence);

}  // namespace canopy::algo
