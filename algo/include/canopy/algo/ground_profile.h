// Piecewise ground profile: the ground disparity of every image row,
// re-estimated from the V-disparity cells near the fitted line, so that
// slopes, bumps and downhill (a V-disparity curve, not a line) keep their
// ground labels.
//
// Method. From the bottom row up, the expected ground disparity is the
// previous row's minus the line's per-row step 1/m; the subpixel peak of
// the V-disparity cells within profileSearchPx of it (fullest bin and its
// fuller neighbour, count-weighted) becomes the row's estimate when those
// hold profileMinRowSupport pixels, else the expectation carries on. The step per row is bounded to
// [0.5, 1.5] times 1/m, so an upright obstacle (a vertical segment in V-disparity, step 0) cannot
// pull the profile along. A moving mean over profileWindowRows then smooths it. The line's own
// value is used where the profile has ended (d <= 0).
//
// Frame path: create() sizes the scratch; build() does not allocate.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "canopy/algo/ground_geometry.h"
#include "canopy/algo/pipeline.h"
#include "canopy/common/result.h"

namespace canopy::algo {

class GroundProfile {
  public:
    static Result<GroundProfile> create(const GroundParams& params, int imageRows);

    // vdisp: rows x numDisparities CV_32SC1. line: the fitted ground line.
    // enabled false: the profile is the line itself.
    void build(const cv::Mat& vdisp, const VDisparityLine& line, bool enabled);

    // Ground disparity of row v, px; <= 0 at and above the horizon.
    float groundDisparityPx(int v) const { return groundPx_[static_cast<size_t>(v)]; }
    // First row (from the top) with ground disparity > 0.
    int horizonRow() const { return horizonRow_; }

  private:
    GroundProfile() = default;
    void track(const cv::Mat& vdisp, const VDisparityLine& line);
    void smooth();

    GroundParams params_;
    std::vector<float> rawPx_;     // per row, before smoothing
    std::vector<float> groundPx_;  // per row, smoothed
    int horizonRow_ = 0;
};

}  // namespace canopy::algo
