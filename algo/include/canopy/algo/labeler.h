// Per-pixel classes from disparity and the ground geometry: ground where the
// pixel's 3D point lies within maxHeightAboveGroundM of the fitted plane
// (metres, not rows) below the horizon, obstacle where it stands higher
// (up to maxObstacleHeightM), unknown otherwise. Trunks: trunk_detector.h
// (included here for the thesis column test labelTrunks, which moved there).
//
// Frame path: writes into preallocated CV_8UC1 images, no allocation.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "canopy/algo/ground_geometry.h"
#include "canopy/algo/ground_profile.h"
#include "canopy/algo/pipeline.h"
#include "canopy/algo/trunk_detector.h"
#include "canopy/common/result.h"

namespace canopy::algo {

// disparityPx CV_32FC1; labels, confidence CV_8UC1 of the same size.
// Flat ground only (the plane of geometry), no foot rule.
void labelPixels(const cv::Mat& disparityPx, const GroundGeometry& geometry,
                 const GroundParams& params, cv::Mat& labels, cv::Mat& confidence);

// The frame-path labeller: heights above the piecewise ground profile
// (ground_profile.h) instead of the plane, Y_ground(v) - Y = B*k(v)*(1/dG(v)
// - 1/d), which equals the plane's formula on flat ground; plus the foot
// rule: below an obstacle run (of at least kMinFootRunPx rows) in a column,
// ground-height pixels whose disparity stays within footDisparityTolPx of
// the run's bottom disparity are the lower part of the same upright surface
// (a trunk base) and stay obstacle.
class PixelLabeler {
  public:
    static Result<PixelLabeler> create(const GroundParams& params, cv::Size imageSizePx);

    void label(const cv::Mat& disparityPx, const GroundGeometry& geometry,
               const GroundProfile& profile, cv::Mat& labels, cv::Mat& confidence);

  private:
    PixelLabeler() = default;
    GroundParams params_;
    std::vector<float> footAnchorPx_;  // per column: bottom disparity of the current obstacle run
    std::vector<int> runRows_;         // per column: length of that run, rows
};

}  // namespace canopy::algo
