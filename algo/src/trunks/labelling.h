// Trunk detector, step 5 (trunk_detector.h): a candidate's strip grown up
// through rows without disparity and down to its ground contact and root,
// labelled trunk densely (with the columns beyond its edges that block
// matching lost at a depth step), and reported as a TrunkObject (range,
// bearing, Huertas diameter, tilt, confidence).
// Frame path: allocation-free.
#pragma once

#include <opencv2/core.hpp>

#include "canopy/algo/ground_geometry.h"
#include "trunks/context.h"

namespace canopy::algo::trunks {

class TrunkLabeller {
  public:
    TrunkLabeller() = default;
    explicit TrunkLabeller(const MatcherWindow& window);

    // Grows the top upwards through rows whose strip holds no more than
    // kMaxForeignFraction of another surface (bands without disparity).
    void extendUp(const TrunkContext& context, const cv::Mat& disparityPx, const cv::Mat& labels,
                  Candidate& c) const;
    // Grows the bottom the same way down to the ground contact, then over
    // the root.
    void extendDown(const TrunkContext& context, const cv::Mat& disparityPx, const cv::Mat& labels,
                    const GroundGeometry& geometry, Candidate& c) const;
    // Labels the strip trunk (confidence 0..1 into confidenceImage).
    void fill(const TrunkContext& context, const Candidate& c, double confidence,
              const cv::Mat& disparityPx, cv::Mat& labels, cv::Mat& confidenceImage) const;

  private:
    int lastTrunkColumnBeyond(const float* d, const uint8_t* label, int cols, int first,
                              int direction, double dExpected, double tol) const;

    // From the matcher's window: beside a nearer surface block matching
    // loses up to a block whose window straddles the depth step, and right
    // of the trunk also the half-occlusion band, up to the disparity range
    // wide; a silhouette row may lie up to half a block out of the fitted
    // edge lines, px.
    int depthStepBlockPx_ = 0;
    int maxOcclusionBandPx_ = 0;
    int edgeSlackPx_ = 0;
};

// The candidate as a TrunkObject (after extendUp/extendDown).
TrunkObject toObject(const TrunkContext& context, const Candidate& c,
                     const GroundGeometry& geometry);

}  // namespace canopy::algo::trunks
