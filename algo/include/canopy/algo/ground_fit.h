// Ground line fit in V-disparity: RANSAC over histogram cells (weighted by
// their counts, fixed seed), candidates limited by the flat-ground slope
// prior, then weighted least squares on the inlier band.
//
// Frame path: create() sizes the scratch; fit() does not allocate.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/algo/ground_geometry.h"
#include "canopy/algo/pipeline.h"
#include "canopy/common/result.h"

namespace canopy::algo {

class GroundFitter {
  public:
    static Result<GroundFitter> create(const GroundParams& params, const CameraModel& camera,
                                       int numDisparities);
    static Status validate(const GroundParams& params, const CameraModel& camera);

    // vdisp: rows x numDisparities CV_32SC1 (computeUVDisparity).
    GroundEstimate fit(const cv::Mat& vdisp);

    double priorSlope() const { return priorSlope_; }

    // Refines a candidate line on the V-disparity band (weighted least
    // squares) and validates it against the slope prior and the support
    // limits; shared by the RANSAC and the K-means methods.
    GroundEstimate fromCandidate(const cv::Mat& vdisp, VDisparityLine line);

    // Count-weighted centre (row, disparity px) of the last accepted fit's
    // band: the point the tracker rotates the line about.
    double pivotRow() const { return pivotRow_; }
    double pivotDisparityPx() const { return pivotDisparityPx_; }

  private:
    GroundFitter() = default;
    int64_t bandScore(const cv::Mat& vdisp, double slope, double intercept) const;
    bool refine(const cv::Mat& vdisp, VDisparityLine& line) const;
    bool slopeAllowed(double slope) const;
    int pickCell(uint64_t& rng) const;
    int supportedBins(const cv::Mat& vdisp, const VDisparityLine& line);

    GroundParams params_;
    CameraModel camera_;
    int numDisparities_ = 0;
    double priorSlope_ = 0.0;
    std::vector<int64_t>
        cumulative_;  // running count over cells (row-major), for weighted sampling
    int64_t total_ = 0;
    std::vector<int64_t> binSupport_;  // band pixels per disparity bin
    double pivotRow_ = 0.0;
    double pivotDisparityPx_ = 0.0;
};

// Tracking through pitch vibration (GroundParams::slopeTrackingAlpha,
// trackHoldFrames). Pitch moves the V-disparity line parallel to itself and
// the camera height barely changes, so the slope is low-pass filtered about
// the fit's pivot point while the offset follows every frame; a frame
// without a fit reuses the last estimate for a few frames.
class GroundTracker {
  public:
    GroundTracker(const GroundParams& params, const CameraModel& camera);

    // current: this frame's fit (updated in place); pivot: its band centre.
    void update(GroundEstimate& current, double pivotRow, double pivotDisparityPx);
    void reset() { previous_ = GroundEstimate{}; }

  private:
    GroundParams params_;
    CameraModel camera_;
    GroundEstimate previous_;
    int heldFrames_ = 0;
};

// The estimate (height, pitch, horizon) that a V-disparity line implies.
GroundEstimate estimateFromLine(const CameraModel& camera, const VDisparityLine& line,
                                int inlierCount);

// Temporal smoothing: current line = alpha * previous + (1 - alpha) *
// current, when both are valid (an invalid frame resets the filter).
void smoothEstimate(const CameraModel& camera, double alpha, const GroundEstimate& previous,
                    GroundEstimate& current);

}  // namespace canopy::algo
