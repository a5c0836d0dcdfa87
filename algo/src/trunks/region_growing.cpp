// Trunk detector, steps 1-2: candidate pixels and region growing (see
// region_growing.h).
#include "trunks/region_growing.h"

#include <algorithm>
#include <cmath>

#include "canopy/common/class_ids.h"

namespace canopy::algo::trunks {

namespace {

constexpr double kMinAboveGroundM = 0.0;  // candidates stand above the plane (not reflections)
constexpr double kBridgeGapM = 0.1;       // growth bridges gaps this wide at the pixel's depth
constexpr int kMaxBridgePx = 24;
// ... and, closer than kInvalidBridgeRangeM, gaps of missing disparity up to
// kInvalidBridgeGapM wide, at most this many px (farther away such bridges
// join trunks that stand one behind the other).
constexpr int kMaxInvalidBridgePx = 96;
constexpr double kMinJoinStepPx = 1.0;  // region growing: at least this |delta d|, px
// ... and within this fraction of the region's mean disparity so far: the
// disparity ramp that block matching leaves at an occlusion edge would
// otherwise chain a trunk to one standing behind it (a close upright trunk
// spans about +-15 % of its mean disparity from base to image top).
constexpr double kMaxRegionDisparitySpread = 0.25;

}  // namespace

int firstRowWithDisparity(const cv::Mat& disparityPx) {
    for (int v = 0; v < disparityPx.rows; ++v) {
        const float* d = disparityPx.ptr<float>(v);
        if (std::any_of(d, d + disparityPx.cols, [](float x) { return x > 0.0f; })) return v;
    }
    return disparityPx.rows;
}

RegionGrower::RegionGrower(const CameraModel& camera)
    : region_(static_cast<size_t>(camera.widthPx) * static_cast<size_t>(camera.heightPx)) {
    open_.create(camera.heightPx, camera.widthPx, CV_8UC1);
}

// Candidates: not ground, valid disparity within maxRangeM, above the plane.
void RegionGrower::markCandidates(const TrunkContext& context, const cv::Mat& disparityPx,
                                  const cv::Mat& labels, const GroundGeometry& geometry) {
    const double baselineM = context.camera.baselineM;
    const auto minD = static_cast<float>(context.minDisparityPx);
    for (int v = 0; v < disparityPx.rows; ++v) {
        const float* d = disparityPx.ptr<float>(v);
        const uint8_t* label = labels.ptr<uint8_t>(v);
        uint8_t* open = open_.ptr<uint8_t>(v);
        // height above ground = h - B*k(v)/d > m  <=>  d*(h - m) > B*k(v)  (d > 0)
        const double rowFactor = baselineM * geometry.rowHeightFactor(v);
        const double margin = geometry.heightM() - kMinAboveGroundM;
        for (int u = 0; u < disparityPx.cols; ++u) {
            const bool candidate = d[u] >= minD && label[u] != toByte(ClassId::kGround) &&
                                   static_cast<double>(d[u]) * margin > rowFactor;
            open[u] = candidate ? kOpen : kNotCandidate;
        }
    }
}

// Breadth-first growth from one seed (ComponentGrower); the region's pixels
// stay in region_.members(). 4-neighbours join when their disparities
// differ by at most max(kMinJoinStepPx, joinStepFraction*d) and stay within
// kMaxRegionDisparitySpread of the region's mean disparity so far.
// A neighbour that is not a candidate (no disparity on low-texture bark,
// or labelled ground) is bridged: the growth looks past it, up to
// kBridgeGapM at the pixel's depth, for a candidate at the same depth.
void RegionGrower::growOne(const TrunkContext& context, const cv::Mat& disparityPx, int seedIndex,
                           RegionStats& stats) {
    const int cols = disparityPx.cols;
    const int rows = disparityPx.rows;
    const int sideMargin = context.window.sideMarginCols;
    const auto* dAll = disparityPx.ptr<float>(0);  // continuous: FrameResult / test images
    uint8_t* open = open_.ptr<uint8_t>(0);
    const auto stepFraction = static_cast<float>(context.params.joinStepFraction);
    const auto minStep = static_cast<float>(kMinJoinStepPx);
    const double baselineM = context.camera.baselineM;
    const double bridgePerPx = kBridgeGapM / baselineM;  // px of gap per px of disparity
    const double invalidBridgePerPx = kInvalidBridgeGapM / baselineM;
    const double invalidBridgeMinD = context.camera.focalPx * baselineM / kInvalidBridgeRangeM;
    open[seedIndex] = kConsumed;
    stats.reset(seedIndex % cols, seedIndex / cols);
    region_.grow(seedIndex, [&](int index, const auto& push) {
        const int u = index % cols;
        const int v = index / cols;
        const float d = dAll[index];
        stats.add(u, v, static_cast<double>(d), cols, sideMargin);
        const float step = std::max(minStep, stepFraction * d);
        const auto meanD = static_cast<float>(stats.sd / stats.count);
        const auto spread = static_cast<float>(kMaxRegionDisparitySpread) * meanD;
        const int gap = std::max(
            1, std::min(kMaxBridgePx, static_cast<int>(bridgePerPx * static_cast<double>(d))));
        const int invalidGap =
            static_cast<double>(d) < invalidBridgeMinD
                ? gap
                : std::max(gap,
                           std::min(kMaxInvalidBridgePx,
                                    static_cast<int>(invalidBridgePerPx * static_cast<double>(d))));
        // Walks from the pixel in one direction (delta per step, `room` steps
        // inside the image): joins the first candidate at the same depth.
        // Beyond `gap` steps only pixels without disparity are bridged.
        auto visit = [&](int delta, int room) {
            const int reach = std::min(room, invalidGap);
            for (int k = 1; k <= reach; ++k) {
                const int n = index + k * delta;
                if (open[n] == kNotCandidate) {
                    if (k >= gap && dAll[n] > 0.0f) return;
                    continue;
                }
                if (open[n] == kOpen && std::abs(dAll[n] - d) <= step &&
                    std::abs(dAll[n] - meanD) <= spread) {
                    open[n] = kConsumed;
                    push(n);
                }
                return;
            }
        };
        visit(-1, u);
        visit(1, cols - 1 - u);
        visit(-cols, v);
        visit(cols, rows - 1 - v);
    });
}

}  // namespace canopy::algo::trunks
