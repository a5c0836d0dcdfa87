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
};

// The estimate (height, pitch, horizon) that a V-disparity line implies.
GroundEstimate estimateFromLine(const CameraModel& camera, const VDisparityLine& line,
                                int inlierCount);

// Temporal smoothing: current line = alpha * previous + (1 - alpha) *
// current, when both are valid (an invalid frame resets the filter).
void smoothEstimate(const CameraModel& camera, double alpha, const GroundEstimate& previous,
                    GroundEstimate& current);

}  // namespace canopy::algo
