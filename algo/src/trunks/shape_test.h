// Trunk detector, step 3 (trunk_detector.h): is a grown region trunk-
// shaped (tall, elongated, upright, of trunk width, from its second
// moments)? And a region that is not is split into its runs of tall
// columns, each tried alone: trunks at one depth joined by a log, roots or
// a bush between them.
// Frame path: the constructor sizes the buffers; nothing else allocates.
#pragma once

#include <span>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "trunks/context.h"
#include "trunks/region_growing.h"

namespace canopy::algo::trunks {

class ShapeTest {
  public:
    ShapeTest() = default;
    explicit ShapeTest(const CameraModel& camera);

    // Whether the region is trunk-shaped; if so, c is the candidate from
    // its moments (axis, disparity fit, width growth), edges not yet fitted.
    bool isTrunkShaped(const TrunkContext& context, const cv::Mat& disparityPx,
                       const RegionStats& s, Candidate& c) const;

    // The region's runs of columns at least kTallColumnFraction as tall as
    // its tallest column; 0 when it is too small or tall over all its
    // columns (not split). members: the region's pixels.
    int tallColumnRuns(const RegionStats& region, std::span<const int> members, int cols);
    // Run k's pixels first in members (the edge fit reads them there), and
    // their sums.
    RegionStats takeRun(const TrunkContext& context, int k, std::span<int> members,
                        const cv::Mat& disparityPx) const;

  private:
    bool continuesToTheTop(const TrunkContext& context, const cv::Mat& disparityPx, int topRow,
                           double centreU, double widthPx, double dTrunk) const;

    std::vector<int> columnCount_;           // per column: pixels of the region being split
    std::vector<std::pair<int, int>> runs_;  // its tall runs: first and last column
};

}  // namespace canopy::algo::trunks
