// Trunk detector, step 3: the shape test and the split into column runs
// (see shape_test.h).
#include "trunks/shape_test.h"

#include <algorithm>
#include <cmath>

#include "trunks/verification.h"

namespace canopy::algo::trunks {

namespace {

// A region whose top is this close to the frame's first row with disparity
// (block matching leaves half a block above it) leaves the image there.
constexpr int kTopMarginRows = 2;
// A region whose top rows (within kSideTopFraction of its height) touch the
// image's left/right side (MatcherWindow::sideMarginCols) is a trunk cut
// off by the side and needs kSideCutHeightFraction * minHeightM of visible
// height.
constexpr double kSideTopFraction = 0.1;
constexpr double kSideCutHeightFraction = 0.4;
// A region whose top rows touch instead the left band's line, where block
// matching stops at their disparity (u - d within sideMarginCols: the left
// image still shows the trunk, the right image does not), is a trunk whose
// upper part runs into the band and needs kBandCutHeightFraction *
// minHeightM. More than at the side: the band cuts a bush or rock into a
// narrow, upright strip as well, and at the side the camera, not the
// matcher, has cut the trunk.
constexpr double kBandCutHeightFraction = 0.6;
constexpr double kTallColumnFraction = 0.5;     // split runs: columns this tall x the tallest
constexpr double kMinElongation = 2.0;          // axis length / width of a trunk region
constexpr double kUniformStripVariance = 12.0;  // a uniform strip of width w has variance w^2/12

}  // namespace

ShapeTest::ShapeTest(const CameraModel& camera)
    : columnCount_(static_cast<size_t>(camera.widthPx)),
      runs_(static_cast<size_t>(camera.widthPx)) {}

bool ShapeTest::isTrunkShaped(const TrunkContext& context, const cv::Mat& disparityPx,
                              const RegionStats& s, Candidate& c) const {
    const TrunkParams& params = context.params;
    const CameraModel& camera = context.camera;
    if (s.count < kMinRegionPixels) return false;
    const double n = s.count;
    const double mu = s.su / n, mv = s.sv / n, md = s.sd / n;
    const double cuu = s.suu / n - mu * mu, cvv = s.svv / n - mv * mv, cuv = s.suv / n - mu * mv;
    const double tiltRad = 0.5 * std::atan2(2.0 * cuv, cvv - cuu);  // major axis from vertical
    const double half = 0.5 * (cuu + cvv);
    const double spread = std::sqrt(0.25 * (cvv - cuu) * (cvv - cuu) + cuv * cuv);
    const double lengthPx = std::sqrt(kUniformStripVariance * (half + spread));
    const double widthPx = std::sqrt(kUniformStripVariance * std::max(0.0, half - spread));
    const double metresPerPx = camera.baselineM / md;  // Z/f = B/d
    const double heightM = (s.maxV - s.minV + 1) * metresPerPx;
    const double widthM = widthPx * metresPerPx;
    // The top row's ray rises: a trunk that leaves the image there is at
    // least as tall as the mount height.
    const bool leavesTop = s.minV <= context.firstDisparityRow + kTopMarginRows;
    // A close trunk that leans out of the image: its top is cut at the side.
    const bool topAtSide =
        s.minVAtSide <= s.minV + static_cast<int>(kSideTopFraction * (s.maxV - s.minV + 1));
    const bool topAtBand =
        s.minVAtBand <= s.minV + static_cast<int>(kSideTopFraction * (s.maxV - s.minV + 1));
    const double minHeightM = topAtSide   ? kSideCutHeightFraction * params.minHeightM
                              : topAtBand ? kBandCutHeightFraction * params.minHeightM
                                          : params.minHeightM;
    if (heightM < minHeightM && !leavesTop) return false;
    if (std::abs(degrees(tiltRad)) > params.maxTiltDeg) return false;
    if (widthM < params.minDiameterM || widthM > params.maxDiameterM) return false;
    // A thick, close trunk cannot look elongated: the pitched camera sees
    // only about 2 m of it. Tall enough on its own, it passes when it goes on
    // up to the image top through rows without disparity.
    auto upToTheTop = [&] {
        return continuesToTheTop(context, disparityPx, s.minV,
                                 mu + std::tan(tiltRad) * (s.minV - mv), widthPx, md);
    };
    if (!leavesTop && lengthPx < kMinElongation * widthPx &&
        (heightM < params.minHeightM || !upToTheTop()))
        return false;
    // Shorter than minHeightM by the side's allowance alone, and what lies
    // above it shows another depth: it may be a rock or bush that goes on
    // beyond the image side as well. Such a one is kept only as the
    // continuation of a track (a trunk seen whole before, now leaving the
    // image).
    const bool needsTrack = topAtSide && heightM < params.minHeightM && !leavesTop && !upToTheTop();
    c = Candidate{};
    c.vRef = mv;
    c.slope = std::tan(tiltRad);
    c.meanDisparityPx = md;
    // Disparity linear in the row: least squares d = dRef + dSlope * (v - mv).
    c.dSlope = cvv > 0.0 ? (s.sdv / n - md * mv) / cvv : 0.0;
    c.dRef = md;
    const double residual = s.sdd / n - md * md - c.dSlope * c.dSlope * cvv;
    c.dSigmaPx = std::sqrt(std::max(0.0, residual));
    // Step 4: the width grows per row as the disparity does (d'/d of the
    // fit), within what a lean of up to maxTiltDeg towards or away from the
    // camera adds to an upright trunk's: tan(lean) / f. An upright trunk's
    // disparity is proportional to g(v) = f*cos(tilt) - (v - cy)*sin(tilt).
    const double g = camera.focalPx * context.cosTilt - (mv - camera.cyPx) * context.sinTilt;
    const double upright = g > 0.0 ? -context.sinTilt / g : 0.0;
    const double lean = std::tan(radians(params.maxTiltDeg)) / camera.focalPx;
    c.widthGrowthPerRow = std::clamp(c.dSlope / md, upright - lean, upright + lean);
    c.vTop = s.minV;
    c.vBottom = s.maxV;
    c.pixelCount = s.count;
    c.visibleHeightM = heightM;
    c.regionWidthPx = widthPx;
    c.needsTrack = needsTrack;
    // Verified (step 3c): taller than an obstacle can be, unless the image
    // cuts its top off (the image's top row, where block matching leaves
    // half a block: not merely the frame's first row with disparity, which
    // is the top of a post against the sky), or it is close (nearer than kInvalidBridgeRangeM:
    // bark without texture there) and goes on up through rows without
    // disparity.
    const bool closeAndUp = context.depthOf(md) <= kInvalidBridgeRangeM && upToTheTop();
    const bool atImageTop = s.minV <= context.window.halfBlockPx + kTopMarginRows;
    return reachesAboveObstacles(context, c, atImageTop || topAtSide || topAtBand || closeAndUp);
}

// The rows above a region's top, up to the frame's first row with
// disparity, over the region's width: none of them may hold more than
// kMaxForeignFraction of pixels at another depth (the trunk continues up
// through bark without disparity; a bush or rock shows what lies behind it).
bool ShapeTest::continuesToTheTop(const TrunkContext& context, const cv::Mat& disparityPx,
                                  int topRow, double centreU, double widthPx, double dTrunk) const {
    const int firstRow = context.firstDisparityRow;
    const int u0 = std::max(0, static_cast<int>(std::lround(centreU - 0.5 * widthPx)));
    const int u1 =
        std::min(disparityPx.cols - 1, static_cast<int>(std::lround(centreU + 0.5 * widthPx)));
    if (u1 < u0 || topRow <= firstRow) return false;
    const double tol = std::max(
        kMinFillTolerancePx,
        dTrunk * (context.params.fillToleranceFraction + widthPx / (2.0 * context.camera.focalPx)));
    for (int v = firstRow; v < topRow; ++v) {
        const float* d = disparityPx.ptr<float>(v);
        int foreign = 0;
        for (int u = u0; u <= u1; ++u)
            foreign += d[u] > 0.0f && std::abs(static_cast<double>(d[u]) - dTrunk) > tol;
        if (foreign > kMaxForeignFraction * (u1 - u0 + 1)) return false;
    }
    return true;
}

// A region that is not trunk-shaped may be trunks at about the same depth
// joined by something low (a bush, roots, a log, ground at their depth), or
// a trunk joined to a bush at its base. Each run of columns where the region
// is tall (at least kTallColumnFraction of its tallest column) is tried on
// its own; a region tall over all its columns is not split.
int ShapeTest::tallColumnRuns(const RegionStats& region, std::span<const int> members, int cols) {
    if (region.count < kMinRegionPixels) return 0;
    const auto count = columnCount_.begin();
    std::fill(count + region.minU, count + region.maxU + 1, 0);
    for (const int index : members.first(static_cast<size_t>(region.count))) ++count[index % cols];
    const int peak = *std::max_element(count + region.minU, count + region.maxU + 1);
    const int tall = std::max(1, static_cast<int>(kTallColumnFraction * peak));
    int runs = 0;
    for (int u0 = region.minU; u0 <= region.maxU;) {
        if (count[u0] < tall) {
            ++u0;
            continue;
        }
        int u1 = u0;
        while (u1 < region.maxU && count[u1 + 1] >= tall) ++u1;
        if (u0 == region.minU && u1 == region.maxU) return 0;
        runs_[static_cast<size_t>(runs++)] = {u0, u1};
        u0 = u1 + 1;
    }
    return runs;
}

RegionStats ShapeTest::takeRun(const TrunkContext& context, int k, std::span<int> members,
                               const cv::Mat& disparityPx) const {
    const int cols = disparityPx.cols;
    const int u0 = runs_[static_cast<size_t>(k)].first;
    const int u1 = runs_[static_cast<size_t>(k)].second;
    const auto pixels = members.begin();
    const auto runEnd = std::partition(pixels, members.end(), [&](int index) {
        const int u = index % cols;
        return u >= u0 && u <= u1;
    });
    RegionStats part;
    part.reset(*pixels % cols, *pixels / cols);
    const auto* d = disparityPx.ptr<float>(0);
    for (auto it = pixels; it != runEnd; ++it)
        part.add(*it % cols, *it / cols, static_cast<double>(d[*it]), cols,
                 context.window.sideMarginCols);
    return part;
}

}  // namespace canopy::algo::trunks
