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

// The frame-path labeller, hazards by geometry: heights above a ground
// reference that follows slopes and cross-slopes, the piecewise profile
// (ground_profile.h) plus a per-frame lateral term, dG(u, v) = dG(v) + a*(u -
// cx) (a sideways-tilted plane is linear in u), Y_ground - Y = B*k(v)*(1/dG -
// 1/d), which equals the plane's formula on flat ground. Whatever its shape, a
// point higher than maxHeightAboveGroundM (the traversable step up) is an
// obstacle, one lower than maxStepDownM (the traversable step down, plus the
// disparity-error margin) below the profile is a negative obstacle (class
// obstacle too); between the two it is ground. Plus the foot rule: below an
// obstacle run (of at least kMinFootRunPx rows) in a column, ground-height
// pixels whose disparity stays within footDisparityTolPx of the run's bottom
// disparity are the lower part of the same upright surface (a trunk base) and
// stay obstacle.
class PixelLabeler {
  public:
    static Result<PixelLabeler> create(const GroundParams& params, cv::Size imageSizePx);

    void label(const cv::Mat& disparityPx, const GroundGeometry& geometry,
               const GroundProfile& profile, cv::Mat& labels, cv::Mat& confidence);

    // This frame's cross-slope term a, px of ground disparity per column.
    double lateralGradient() const { return lateralGradient_; }

  private:
    PixelLabeler() = default;
    double fitLateralGradient(const cv::Mat& disparityPx, const GroundGeometry& geometry,
                              const GroundProfile& profile);
    struct Reference {
        bool belowHorizon = false;  // the profile holds here
        double groundY = 0.0;       // metres, the camera's level frame
        double down = 0.0;          // step down plus the disparity-error margin, metres
    };
    Reference reference(double groundPx, double rowFactor, double planeHeightM) const;
    void spreadRowOffsets(double gradient, const CameraModel& camera);
    void labelRow(int v, const cv::Mat& disparityPx, const GroundGeometry& geometry,
                  const GroundProfile& profile, cv::Mat& labels, cv::Mat& confidence);

    GroundParams params_;
    double lateralGradient_ = 0.0;
    std::vector<float> footAnchorPx_;  // per column: bottom disparity of the current obstacle run
    std::vector<int> runRows_;         // per column: length of that run, rows
    std::vector<double> rowOffsetPx_;  // per row: the cross-slope fit's offset from the profile
};

}  // namespace canopy::algo
