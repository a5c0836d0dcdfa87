// Trunk detector, steps 1-2 (trunk_detector.h): the candidate pixels (not
// ground, valid disparity within range, above the fitted ground plane) and
// the regions grown over them, surfaces continuous in depth, with the
// running sums the shape test reads.
// Frame path: the constructor sizes the buffers; nothing else allocates.
#pragma once

#include <cstdint>
#include <limits>
#include <span>

#include <opencv2/core.hpp>

#include "canopy/algo/connected_components.h"
#include "canopy/algo/ground_geometry.h"
#include "trunks/context.h"

namespace canopy::algo::trunks {

// Running sums of one region (u, v in px, d in px of disparity).
struct RegionStats {
    int count = 0;
    int minU = 0, maxU = 0, minV = 0, maxV = 0;
    int minVAtSide = std::numeric_limits<int>::max();  // top row of pixels at the image's sides
    int minVAtBand = std::numeric_limits<int>::max();  // top row of pixels where matching stops
    double su = 0, sv = 0, suu = 0, svv = 0, suv = 0, sd = 0, sdv = 0, sdd = 0;

    void reset(int u, int v) {
        *this = RegionStats{};
        minU = maxU = u;
        minV = maxV = v;
    }
    // cols: the image width; sideMarginCols: MatcherWindow's (pixels that
    // near the image's sides give minVAtSide, that near the left band's
    // line minVAtBand).
    void add(int u, int v, double d, int cols, int sideMarginCols) {
        if (u <= sideMarginCols || u >= cols - 1 - sideMarginCols)
            minVAtSide = std::min(minVAtSide, v);
        else if (u - d <= sideMarginCols)
            minVAtBand = std::min(minVAtBand, v);
        ++count;
        minU = std::min(minU, u);
        maxU = std::max(maxU, u);
        minV = std::min(minV, v);
        maxV = std::max(maxV, v);
        su += u;
        sv += v;
        suu += static_cast<double>(u) * u;
        svv += static_cast<double>(v) * v;
        suv += static_cast<double>(u) * v;
        sd += d;
        sdv += d * v;
        sdd += d * d;
    }
};

// The first row of disparityPx with any valid disparity (rows: none).
int firstRowWithDisparity(const cv::Mat& disparityPx);

class RegionGrower {
  public:
    RegionGrower() = default;
    explicit RegionGrower(const CameraModel& camera);

    // Step 1: marks the candidate pixels.
    void markCandidates(const TrunkContext& context, const cv::Mat& disparityPx,
                        const cv::Mat& labels, const GroundGeometry& geometry);

    // Step 2: grows every region over the candidates, seeds in raster order,
    // and calls onRegion(stats) for each; its pixels are members() until
    // the next region is grown (onRegion may reorder them).
    template <typename OnRegion>
    void forEachRegion(const TrunkContext& context, const cv::Mat& disparityPx,
                       OnRegion&& onRegion) {
        const int cols = disparityPx.cols;
        for (int v = 0; v < disparityPx.rows; ++v) {
            const uint8_t* open = open_.ptr<uint8_t>(v);
            for (int u = 0; u < cols; ++u) {
                if (open[u] != kOpen) continue;
                RegionStats stats;
                growOne(context, disparityPx, v * cols + u, stats);
                onRegion(static_cast<const RegionStats&>(stats));
            }
        }
    }

    std::span<int> members() { return region_.members(); }

  private:
    static constexpr uint8_t kNotCandidate = 0;  // open_ states
    static constexpr uint8_t kOpen = 1;
    static constexpr uint8_t kConsumed = 2;

    void growOne(const TrunkContext& context, const cv::Mat& disparityPx, int seedIndex,
                 RegionStats& stats);

    cv::Mat open_;            // CV_8UC1: kNotCandidate, kOpen or kConsumed
    ComponentGrower region_;  // the region being grown: its pixel indices (w*h)
};

}  // namespace canopy::algo::trunks
