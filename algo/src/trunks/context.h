// What every stage of the trunk detector reads: the trunk parameters, the
// camera, the matcher's window (the margins block matching leaves around
// depth steps and at the image sides follow its block and disparity range),
// and this frame's camera tilt and first row with disparity. Also the few
// rules more than one stage applies (depth, disparity agreement, the
// strip's columns) and the constants they share.
// Header-only; one thread at a time (the perception thread).
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

#include "canopy/algo/ground_geometry.h"
#include "canopy/algo/pipeline.h"
#include "trunks/candidate.h"

namespace canopy::algo::trunks {

// Shared by several stages.
inline constexpr int kMaxCandidates =
    128;  // trunk regions kept per frame (then nearest kMaxTrunks)
inline constexpr int kMinRegionPixels = 60;  // smaller regions are noise
// Region growing bridges gaps of missing disparity up to kInvalidBridgeGapM
// wide closer than kInvalidBridgeRangeM (close, low-texture bark has
// disparity only at its silhouettes and in streaks); a merge bridges the
// same gap, and tracking carries trunks closer than that range.
inline constexpr double kInvalidBridgeGapM = 0.3;
inline constexpr double kInvalidBridgeRangeM = 3.5;
// A row of a trunk's strip with more of another surface than this is not
// the trunk's (upward growth, gaps between parts, the rows above a region).
inline constexpr double kMaxForeignFraction = 0.3;
inline constexpr double kMinFillTolerancePx =
    1.5;  // disparity agreement: at least this |delta d|, px

// The matcher's window (DisparityParams), and the margins it sets.
struct MatcherWindow {
    int blockPx = 0;           // the block: a window straddling a depth step matches neither side
    int halfBlockPx = 0;       // block matching fattens a surface by half a block
    int disparityRangePx = 0;  // the widest half-occlusion band
    // Block matching leaves half a block without disparity at the image's
    // sides and at the left band's line (u - d); a region within this many
    // columns of them touches them (half a block plus kSideSlackPx).
    int sideMarginCols = 0;

    static constexpr int kSideSlackPx = 3;

    static MatcherWindow of(const DisparityParams& matcher) {
        MatcherWindow w;
        w.blockPx = matcher.blockSizePx;
        w.halfBlockPx = matcher.blockSizePx / 2;
        w.disparityRangePx = matcher.numDisparities;
        w.sideMarginCols = w.halfBlockPx + kSideSlackPx;
        return w;
    }
};

struct TrunkContext {
    TrunkParams params;
    CameraModel camera;
    MatcherWindow window;
    double minDisparityPx = 0.0;  // f*B/maxRangeM
    double obstacleLimitM = 0.0;  // ground.max_obstacle_height_m: a trunk's top stands above it
    // This frame's.
    double sinTilt = 0.0;  // camera tilt (down positive), for the width's growth
    double cosTilt = 1.0;
    int firstDisparityRow = 0;                 // first row with any disparity (BM: half a block)
    const GroundGeometry* geometry = nullptr;  // the fitted ground plane

    // Camera depth (m) of a point at this disparity: Z = f * B / d.
    double depthOf(double disparityPx) const {
        return camera.focalPx * camera.baselineM / disparityPx;
    }

    // Disparity agreement with the trunk: its own depth relief (front to
    // silhouette, a radius: d * w / 2f) plus fillToleranceFraction of d.
    double tolerancePx(const Candidate& c, double dExpected) const {
        const double widthPx = c.rightEdge - c.leftEdge + 1.0;
        const double relief = widthPx / (2.0 * camera.focalPx);
        return std::max(kMinFillTolerancePx, dExpected * (params.fillToleranceFraction + relief));
    }

    // The candidate's edge lines at row v, inside the image; an open side is
    // the image side (step 4b).
    std::pair<double, double> edgesAt(const Candidate& c, double v) const {
        const double lastColumn = camera.widthPx - 1.0;
        return {c.openLeft ? 0.0 : std::max(0.0, c.edgeAt(true, v)),
                c.openRight ? lastColumn : std::min(lastColumn, c.edgeAt(false, v))};
    }

    // The image columns between the candidate's edge lines at row v (u1 < u0:
    // none inside the image).
    void stripColumns(const Candidate& c, int v, int& u0, int& u1) const {
        const auto [left, right] = edgesAt(c, v);
        u0 = static_cast<int>(std::ceil(left));
        u1 = static_cast<int>(std::floor(right));
    }
};

inline double degrees(double rad) {
    return rad * 180.0 / std::numbers::pi;
}

inline double radians(double deg) {
    return deg * std::numbers::pi / 180.0;
}

// The median of values[0, count) (reorders them).
inline double median(std::vector<double>& values, int count) {
    const auto mid = values.begin() + count / 2;
    std::nth_element(values.begin(), mid, values.begin() + count);
    return *mid;
}

}  // namespace canopy::algo::trunks
