// Trunk detector, steps 4 and 4b (trunk_detector.h): a trunk-shaped
// region's two edge lines about its axis, at the region's per-row median
// extent over the rows of typical width, spreading with the width's growth
// per row, moved to the strongest intensity step nearby; and an edge where
// matching stops (the left band at the trunk's disparity, the right image
// side) either moved to a silhouette seen beyond it or opened to the side.
// Frame path: the constructor sizes the buffers; nothing else allocates.
#pragma once

#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "trunks/context.h"
#include "trunks/region_growing.h"

namespace canopy::algo::trunks {

class EdgeFitter {
  public:
    EdgeFitter() = default;
    EdgeFitter(const CameraModel& camera, const MatcherWindow& window);

    // Fits c's edges to the region (its pixels first in members);
    // leftGray empty: no refinement by intensity.
    void fitEdges(const TrunkContext& context, const RegionStats& s, std::span<const int> members,
                  const cv::Mat& leftGray, Candidate& c);

  private:
    void collectRowExtents(const RegionStats& s, std::span<const int> members, int cols);
    void slantByClosedEdge(const TrunkContext& context, const RegionStats& s,
                           const cv::Mat& leftGray, Candidate& c) const;
    double refineEdge(const cv::Mat& gray, const Candidate& c, double edge, bool left,
                      double& meanStep) const;
    void openToImageSides(const TrunkContext& context, const cv::Mat& gray, Candidate& c) const;

    // From the matcher's window: block matching fattens a region by about
    // half a block, so the edge search reaches that far inward (plus
    // kEdgeSearchSlackPx); a silhouette's step is searched within half a
    // block and a pixel of the line; an edge within a block and a half of
    // where matching stops is tested as lying at that limit, px.
    int edgeSearchInwardPx_ = 0;
    int silhouetteSlackPx_ = 0;
    double sideBandSlackPx_ = 0.0;
    std::vector<int> rowLeft_;     // per row: leftmost column of the region, or -1
    std::vector<int> rowRight_;    // per row: rightmost column
    std::vector<double> scratch_;  // per row values for medians
};

}  // namespace canopy::algo::trunks
