// Trunk detector, steps 4 and 4b: the edge lines (see edge_fit.h).
#include "trunks/edge_fit.h"

#include <algorithm>
#include <cmath>

namespace canopy::algo::trunks {

namespace {

constexpr double kWidthBandFraction = 0.25;   // rows of the typical width: within this fraction
constexpr double kWidthBandPx = 2.0;          // ... plus this many px
constexpr double kMinFitRows = 10.0;          // a line fit needs this many rows
constexpr double kOneSidedRowFraction = 0.5;  // narrower rows (x region width): one silhouette
constexpr double kMaxCentreResidualPx = 3.0;  // second pass of a line fit drops rows beyond this
constexpr int kEdgeSearchSlackPx = 2;         // the inward search, beyond half a block
constexpr int kEdgeSearchOutwardPx = 3;
constexpr double kMinEdgeStep = 4.0;  // mean grey-level step that makes an edge
// Step 4b: a silhouette's step is this many times the bark's texture step,
// measured along kTextureLines lines inside the strip.
constexpr double kSilhouetteOverTexture = 1.5;
constexpr int kTextureLines = 3;

// Least-squares line u = centre + slope * (v - vRef) through a column per
// selected row (columnOf) of rows minV..maxV, refitted once without rows
// far from the first fit. Returns the slope, or `fallback` when too few
// rows take part.
template <typename RowFilter, typename RowColumn>
double fitSlope(const RegionStats& s, RowFilter selected, RowColumn columnOf, double vRef,
                double fallback) {
    double centre = 0.0, slope = fallback, maxResidual = 1e9;
    for (int pass = 0; pass < 2; ++pass) {
        double n = 0, sv = 0, sc = 0, svv = 0, svc = 0;
        for (int v = s.minV; v <= s.maxV; ++v) {
            if (!selected(v)) continue;
            const double column = columnOf(static_cast<size_t>(v));
            const double dv = v - vRef;
            if (pass > 0 && std::abs(column - centre - slope * dv) > maxResidual) continue;
            n += 1;
            sv += dv;
            sc += column;
            svv += dv * dv;
            svc += dv * column;
        }
        const double det = n * svv - sv * sv;
        if (n < kMinFitRows || det <= 0.0) return fallback;
        slope = (n * svc - sv * sc) / det;
        centre = (sc - slope * sv) / n;
        maxResidual = kMaxCentreResidualPx;
    }
    return slope;
}

// Mean intensity step across the line u = offset + slope * (v - vRef) over
// the candidate's rows (left edge: between columns u-1 and u; right: u and
// u+1), grey levels; with slackPx > 0 each row takes its largest step within
// that many columns of the line (a silhouette that curves with perspective).
// used: the rows where the step lies inside the image.
double stepAlong(const cv::Mat& gray, const Candidate& c, double offset, double lineSlope,
                 bool left, int slackPx, int& used) {
    double sum = 0.0;
    used = 0;
    for (int v = c.vTop; v <= c.vBottom; ++v) {
        const int col = static_cast<int>(std::lround(offset + lineSlope * (v - c.vRef)));
        const int a = left ? col - 1 : col;
        if (a < 0 || a + 1 >= gray.cols) continue;
        const uint8_t* row = gray.ptr<uint8_t>(v);
        int step = 0;
        for (int b = std::max(0, a - slackPx); b <= std::min(gray.cols - 2, a + slackPx); ++b)
            step =
                std::max(step, std::abs(static_cast<int>(row[b + 1]) - static_cast<int>(row[b])));
        sum += step;
        ++used;
    }
    return used > 0 ? sum / used : 0.0;
}

}  // namespace

EdgeFitter::EdgeFitter(const CameraModel& camera, const MatcherWindow& window)
    : edgeSearchInwardPx_(window.halfBlockPx + kEdgeSearchSlackPx),
      silhouetteSlackPx_(window.halfBlockPx + 1),
      sideBandSlackPx_(window.blockPx + window.halfBlockPx),
      rowLeft_(static_cast<size_t>(camera.heightPx)),
      rowRight_(static_cast<size_t>(camera.heightPx)),
      scratch_(static_cast<size_t>(camera.heightPx)) {}

// Edge lines at the median per-row extent of the region, with the slant of
// a line fitted through the row centres. Only rows of the region's typical
// width take part: rows where it merged with a bush or a root are wider.
void EdgeFitter::fitEdges(const TrunkContext& context, const RegionStats& s,
                          std::span<const int> members, const cv::Mat& leftGray, Candidate& c) {
    collectRowExtents(s, members, context.camera.widthPx);
    int rowsUsed = 0;
    for (int v = s.minV; v <= s.maxV; ++v) {
        const auto r = static_cast<size_t>(v);
        if (rowLeft_[r] >= 0)
            scratch_[static_cast<size_t>(rowsUsed++)] = rowRight_[r] - rowLeft_[r] + 1;
    }
    double typicalWidth = median(scratch_, rowsUsed);
    // Close bark with little texture: many rows hold disparity at one
    // silhouette only (about a block wide) while the region spans the whole
    // trunk. Those rows are narrower than the region; the width is then the
    // median of the rows that span it.
    const double spanningPx = kOneSidedRowFraction * c.regionWidthPx;
    if (typicalWidth < spanningPx) {
        int spanning = 0;
        for (int i = 0; i < rowsUsed; ++i) {
            const double w = scratch_[static_cast<size_t>(i)];
            if (w >= spanningPx) scratch_[static_cast<size_t>(spanning++)] = w;
        }
        if (spanning >= kMinFitRows) typicalWidth = median(scratch_, spanning);
    }
    const double widthBand = kWidthBandFraction * typicalWidth + kWidthBandPx;
    auto typical = [&](int v) {
        const auto r = static_cast<size_t>(v);
        return rowLeft_[r] >= 0 &&
               std::abs(rowRight_[r] - rowLeft_[r] + 1 - typicalWidth) <= widthBand;
    };
    // The axis: through the row centres (the moments' slope when too few).
    c.slope = fitSlope(
        s, typical, [&](size_t r) { return 0.5 * (rowLeft_[r] + rowRight_[r]); }, c.vRef, c.slope);
    const double spread = 0.5 * typicalWidth * c.widthGrowthPerRow;
    for (const bool left : {true, false}) {
        rowsUsed = 0;
        const double edgeSlope = left ? c.slope - spread : c.slope + spread;
        for (int v = s.minV; v <= s.maxV; ++v) {
            if (!typical(v)) continue;
            const auto r = static_cast<size_t>(v);
            scratch_[static_cast<size_t>(rowsUsed++)] =
                (left ? rowLeft_[r] : rowRight_[r]) - edgeSlope * (v - c.vRef);
        }
        (left ? c.leftEdge : c.rightEdge) = rowsUsed > 0 ? median(scratch_, rowsUsed) : 0.0;
    }
    if (leftGray.empty()) return;
    if (context.params.refineEdges) {
        double leftStep = 0.0, rightStep = 0.0;
        const double left = refineEdge(leftGray, c, c.leftEdge, true, leftStep);
        const double right = refineEdge(leftGray, c, c.rightEdge, false, rightStep);
        c.edgeStrength = 0.5 * (leftStep + rightStep);
        if (right - left >= 1.0) {
            c.leftEdge = left;
            c.rightEdge = right;
        }
    }
    if (context.params.openToImageSides) {
        openToImageSides(context, leftGray, c);
        if (c.openLeft != c.openRight) slantByClosedEdge(context, s, leftGray, c);
    }
}

// A candidate open on one side: there the region's extent, row by row, is
// where matching stopped (close bark may match in some rows only at its
// silhouette), not the trunk's, and it tilts the row centres. The axis (its
// bearing, range and the upright test) keeps that slant: the open side's
// position is unknown anyway. But the closed edge line is the silhouette
// seen in every row, and the strip is labelled and carried along it: its
// slope is fitted to the closed side's extent in every row of the region,
// and set through the width's change per row (only the closed edge shows
// it). The edge keeps its column at vRef and is refined along the new line.
void EdgeFitter::slantByClosedEdge(const TrunkContext& context, const RegionStats& s,
                                   const cv::Mat& leftGray, Candidate& c) const {
    const bool closedLeft = c.openRight;
    const double closedSlope = fitSlope(
        s, [&](int v) { return rowLeft_[static_cast<size_t>(v)] >= 0; },
        [&](size_t r) { return closedLeft ? rowLeft_[r] : rowRight_[r]; }, c.vRef,
        c.edgeSlope(closedLeft));
    // edgeSlope(closed) = slope -/+ half the width times its change per row.
    auto followClosedEdge = [&] {
        const double widthPx = c.rightEdge - c.leftEdge + 1.0;
        c.widthGrowthPerRow =
            2.0 * (closedLeft ? c.slope - closedSlope : closedSlope - c.slope) / widthPx;
    };
    followClosedEdge();
    if (!context.params.refineEdges) return;
    double step = 0.0;
    double& edge = closedLeft ? c.leftEdge : c.rightEdge;
    const double refined = refineEdge(leftGray, c, edge, closedLeft, step);
    if (c.rightEdge - c.leftEdge < 1.0 + std::abs(refined - edge)) return;
    edge = refined;
    followClosedEdge();
}

// Per row of the region (its members), its leftmost and rightmost column.
void EdgeFitter::collectRowExtents(const RegionStats& s, std::span<const int> members, int cols) {
    std::fill(rowLeft_.begin() + s.minV, rowLeft_.begin() + s.maxV + 1, -1);
    for (int i = 0; i < s.count; ++i) {
        const int index = members[static_cast<size_t>(i)];
        const int u = index % cols;
        const auto v = static_cast<size_t>(index / cols);
        if (rowLeft_[v] < 0) {
            rowLeft_[v] = rowRight_[v] = u;
        } else {
            rowLeft_[v] = std::min(rowLeft_[v], u);
            rowRight_[v] = std::max(rowRight_[v], u);
        }
    }
}

// Moves one edge line to the offset with the largest mean intensity step
// across it. meanStep: that step, grey levels.
double EdgeFitter::refineEdge(const cv::Mat& gray, const Candidate& c, double edge, bool left,
                              double& meanStep) const {
    const int inward = left ? 1 : -1;
    const int maxIn =
        std::min(edgeSearchInwardPx_, static_cast<int>((c.rightEdge - c.leftEdge) / 2.0) - 1);
    double bestScore = -1.0;
    int bestOffset = 0;
    for (int k = -kEdgeSearchOutwardPx; k <= maxIn; ++k) {
        int used = 0;
        const double score =
            stepAlong(gray, c, edge + inward * k, c.edgeSlope(left), left, 0, used);
        if (score > bestScore) {
            bestScore = score;
            bestOffset = k;
        }
    }
    meanStep = std::max(0.0, bestScore);
    return bestScore >= kMinEdgeStep ? edge + inward * bestOffset : edge;
}

// Step 4b. A left-image column u < d shows a point the right image does not
// hold, so a trunk at disparity d has no disparity left of about d plus
// half a block, and none in the last half block on the right. An edge at
// that limit is where matching stopped, not a silhouette unless the image
// shows one there: a step along the edge line clearly above the bark's own
// texture (kSilhouetteOverTexture x the mean step along lines inside the
// strip). Without one there, the strongest such step beyond it is the
// silhouette; without any, the trunk is open to the image side: its strip
// reaches the side, and its edge stays where it was measured (diameter and
// bearing do not guess beyond it).
void EdgeFitter::openToImageSides(const TrunkContext& context, const cv::Mat& gray,
                                  Candidate& c) const {
    const int widthPx = context.camera.widthPx;
    const double vm = 0.5 * (c.vTop + c.vBottom);
    const bool leftAtLimit = c.edgeAt(true, vm) <= c.disparityAt(vm) + sideBandSlackPx_;
    const bool rightAtLimit = c.edgeAt(false, vm) >= widthPx - 1 - sideBandSlackPx_;
    if (!leftAtLimit && !rightAtLimit) return;
    const int minRows = std::max(static_cast<int>(kMinFitRows), (c.vBottom - c.vTop + 1) / 2);
    double texture = 0.0;
    int used = 0;
    for (int k = 1; k <= kTextureLines; ++k) {
        const double offset = c.leftEdge + (c.rightEdge - c.leftEdge) * k / (kTextureLines + 1.0);
        texture += stepAlong(gray, c, offset, c.slope, true, silhouetteSlackPx_, used);
    }
    const double threshold =
        std::max(kMinEdgeStep, kSilhouetteOverTexture * texture / kTextureLines);
    for (const bool left : {true, false}) {
        if (!(left ? leftAtLimit : rightAtLimit)) continue;
        // The lines keep the axis's slant: the edge's spread would be half the
        // change of a width measured only up to where matching stopped.
        const double lineSlope = c.slope;
        const double atTop = lineSlope * (c.vTop - c.vRef);
        const double atBottom = lineSlope * (c.vBottom - c.vRef);
        double& edge = left ? c.leftEdge : c.rightEdge;
        if (stepAlong(gray, c, edge, lineSlope, left, silhouetteSlackPx_, used) >= threshold)
            continue;
        // Offsets beyond the edge, up to the line leaving the image at every row.
        const double outside =
            left ? -std::max(atTop, atBottom) - 1.0 : widthPx - std::min(atTop, atBottom);
        const int direction = left ? -1 : 1;
        double best = threshold;
        bool found = false;
        for (double offset = std::round(edge) + direction;
             left ? offset > outside : offset < outside; offset += direction) {
            const double step =
                stepAlong(gray, c, offset, lineSlope, left, silhouetteSlackPx_, used);
            if (used >= minRows && step >= best) {
                best = step;
                edge = offset;
                found = true;
            }
        }
        (left ? c.openLeft : c.openRight) = !found;
    }
}

}  // namespace canopy::algo::trunks
