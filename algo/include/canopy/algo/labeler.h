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
void labelPixels(const cv::Mat& disparityPx, const GroundGeometry& geometry,
                 const GroundParams& params, cv::Mat& labels, cv::Mat& confidence);

// Relabels obstacle pixels as trunk. A vertical surface at disparity d
// spans about heightM * d / B image rows (f/Z = d/B), so a column u whose
// obstacle pixels at bins d-1..d+1 number at least minHeightM * d / B holds
// an upright structure that tall. obstacleUdisp: numDisparities x cols
// CV_32SC1 scratch (allocateHistograms' udisp shape), refilled here.
void labelTrunks(const cv::Mat& disparityPx, double baselineM, const TrunkParams& params,
                 cv::Mat& obstacleUdisp, cv::Mat& labels);

}  // namespace canopy::algo
