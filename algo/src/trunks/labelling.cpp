// Trunk detector, step 5: the strip labelled, and the trunk object (see
// labelling.h).
#include "trunks/labelling.h"

#include <algorithm>
#include <cmath>

#include "canopy/common/class_ids.h"

namespace canopy::algo::trunks {

namespace {

constexpr double kMaxBaseExtensionM = 0.25;  // root growth to the ground contact, at most (m)
constexpr int kBaseIterations = 3;
constexpr double kMaxConfidence = 255.0;
// Trunk object: confidence = weighted height, edge and density scores.
constexpr double kHeightWeight = 0.4;
constexpr double kEdgeWeight = 0.3;
constexpr double kDensityWeight = 0.3;
constexpr double kStrongEdgeStep = 24.0;  // mean step of a clear silhouette, grey levels
constexpr double kMinMeanDisparitySigmaPx = 0.1;

// A valid disparity away from the expected one by more than tol.
bool atOtherDepth(float d, double expected, double tol) {
    return d > 0.0f && std::abs(static_cast<double>(d) - expected) > tol;
}

// Pixels of the strip between the edges at row v that belong to another
// surface: a disparity away from the trunk's, or labelled ground.
int foreignPixels(const TrunkContext& context, const cv::Mat& disparityPx, const cv::Mat& labels,
                  const Candidate& c, int v, int& stripWidth) {
    int u0 = 0, u1 = 0;
    context.stripColumns(c, v, u0, u1);
    stripWidth = std::max(0, u1 - u0 + 1);
    const double dExpected = c.disparityAt(v);
    const double tol = context.tolerancePx(c, dExpected);
    const float* d = disparityPx.ptr<float>(v);
    const uint8_t* label = labels.ptr<uint8_t>(v);
    int foreign = 0;
    for (int u = u0; u <= u1; ++u) {
        const bool valid = d[u] > 0.0f;
        foreign += valid && (std::abs(static_cast<double>(d[u]) - dExpected) > tol ||
                             label[u] == toByte(ClassId::kGround));
    }
    return foreign;
}

}  // namespace

TrunkLabeller::TrunkLabeller(const MatcherWindow& window)
    : depthStepBlockPx_(window.blockPx),
      maxOcclusionBandPx_(window.disparityRangePx),
      edgeSlackPx_(window.halfBlockPx) {}

void TrunkLabeller::extendUp(const TrunkContext& context, const cv::Mat& disparityPx,
                             const cv::Mat& labels, Candidate& c) const {
    for (int v = c.vTop - 1; v >= 0; --v) {
        int width = 0;
        const int foreign = foreignPixels(context, disparityPx, labels, c, v, width);
        if (width == 0 || foreign > kMaxForeignFraction * width) break;
        c.vTop = v;
    }
}

// Down to the ground contact (the row where the ground plane has the
// trunk's disparity), then over the root, which is labelled ground by its
// height but is part of the trunk.
void TrunkLabeller::extendDown(const TrunkContext& context, const cv::Mat& disparityPx,
                               const cv::Mat& labels, const GroundGeometry& geometry,
                               Candidate& c) const {
    const int heightPx = context.camera.heightPx;
    const VDisparityLine line = geometry.line();
    auto groundRow = [&](int v) {
        const double d = c.dRef + c.dSlope * (v - c.vRef);
        return static_cast<int>(std::lround(line.slope * d + line.intercept));
    };
    for (int v = c.vBottom + 1; v < heightPx && v <= groundRow(v); ++v) {
        int width = 0;
        const int foreign = foreignPixels(context, disparityPx, labels, c, v, width);
        if (width == 0 || foreign > kMaxForeignFraction * width) break;
        c.vBottom = v;
    }
    const int maxRows =
        static_cast<int>(kMaxBaseExtensionM * c.meanDisparityPx / context.camera.baselineM);
    const int limit = std::min(heightPx - 1, c.vBottom + maxRows);
    int base = c.vBottom;
    for (int i = 0; i < kBaseIterations; ++i) base = std::clamp(groundRow(base), c.vBottom, limit);
    c.vBottom = base;
}

// Every pixel between the edges whose disparity is invalid or agrees with
// the trunk's; and, per row, the columns beyond an edge that
// lastTrunkColumnBeyond gives.
void TrunkLabeller::fill(const TrunkContext& context, const Candidate& c, double confidence,
                         const cv::Mat& disparityPx, cv::Mat& labels,
                         cv::Mat& confidenceImage) const {
    const auto conf =
        static_cast<uint8_t>(std::clamp(confidence * kMaxConfidence, 0.0, kMaxConfidence));
    for (int v = c.vTop; v <= c.vBottom; ++v) {
        // Every column the edge lines cross at least half of.
        const auto [left, right] = context.edgesAt(c, v);
        const int u0 = static_cast<int>(std::ceil(left - 0.5));
        const int u1 = static_cast<int>(std::floor(right + 0.5));
        if (u1 < u0) continue;
        const double dExpected = c.disparityAt(v);
        const double tol = context.tolerancePx(c, dExpected);
        const float* d = disparityPx.ptr<float>(v);
        uint8_t* label = labels.ptr<uint8_t>(v);
        uint8_t* confRow = confidenceImage.ptr<uint8_t>(v);
        for (int u = u0; u <= u1; ++u) {
            if (atOtherDepth(d[u], dExpected, tol)) continue;
            label[u] = toByte(ClassId::kTrunk);
            confRow[u] = conf;
        }
        for (const int direction : {-1, 1}) {
            const int first = direction < 0 ? u0 - 1 : u1 + 1;
            const int last =
                lastTrunkColumnBeyond(d, label, disparityPx.cols, first, direction, dExpected, tol);
            if (last == first - direction) continue;
            const int lo = std::min(first, last), hi = std::max(first, last);
            std::fill(label + lo, label + hi + 1, toByte(ClassId::kTrunk));
            std::fill(confRow + lo, confRow + hi + 1, conf);
        }
    }
}

// Beyond an edge (direction -1: left of the strip, +1: right; first: the
// column next to it). The columns without disparity or at the trunk's
// depth up to a nearer surface, when it lies within a block (left) or the
// disparity step plus a block (right: the half-occlusion band), are the
// trunk's. Otherwise the pixels at its depth (not ground), and on the right
// also those without disparity, within half a block are: the edge lines
// are fitted, and a silhouette row can lie a few columns outside them.
// Returns the last such column (first - direction: none).
int TrunkLabeller::lastTrunkColumnBeyond(const float* d, const uint8_t* label, int cols, int first,
                                         int direction, double dExpected, double tol) const {
    auto foreign = [&](int u) { return atOtherDepth(d[u], dExpected, tol); };
    const int reach = depthStepBlockPx_ + (direction < 0 ? 0 : maxOcclusionBandPx_);
    const int limit = std::clamp(first + direction * reach, -1, cols);
    int u = first;
    while (u != limit && !foreign(u)) u += direction;
    const double stepPx = u == limit ? 0.0 : static_cast<double>(d[u]) - dExpected;
    const bool nearer = u != first && u != limit && stepPx > 0.0 &&
                        std::abs(u - first) <= depthStepBlockPx_ + (direction < 0 ? 0.0 : stepPx);
    if (nearer) return u - direction;
    // On the right, when what lies behind shows within a block, also without
    // disparity: the trunk's own columns whose window straddled the step to
    // it (not sky or bark without texture). On the left those are the
    // background's half-occlusion band.
    const bool stepLoss = direction > 0 && u != limit && u - first <= depthStepBlockPx_;
    const int slackEnd = std::clamp(first + direction * edgeSlackPx_, -1, cols);
    int last = first - direction;
    for (int k = first; k != slackEnd && (d[k] > 0.0f || stepLoss) && !foreign(k) &&
                        label[k] != toByte(ClassId::kGround);
         k += direction)
        last = k;
    return last;
}

TrunkObject toObject(const TrunkContext& context, const Candidate& c,
                     const GroundGeometry& geometry) {
    const CameraModel& camera = context.camera;
    const double f = camera.focalPx;
    const double fb = f * camera.baselineM;
    TrunkObject t;
    const double atBottom = c.slope * (c.vBottom - c.vRef);
    // The columns it covers in the image: a carried trunk's predicted edges
    // may lie beyond the image side, like an open side's.
    const int lastColumn = camera.widthPx - 1;
    t.uMinPx = c.openLeft
                   ? 0
                   : std::clamp(static_cast<int>(std::lround(c.outerColumn(true))), 0, lastColumn);
    t.uMaxPx = c.openRight ? lastColumn
                           : std::clamp(static_cast<int>(std::lround(c.outerColumn(false))),
                                        t.uMinPx, lastColumn);
    t.vTopPx = c.vTop;
    t.vBottomPx = c.vBottom;
    t.tiltDeg = degrees(std::atan(c.slope));
    t.depthM = fb / c.meanDisparityPx;
    // Huertas et al.: diameter = edge-to-edge width at the axis's depth; the
    // silhouette lies about one radius behind the visible front surface.
    const double widthPx = (c.rightEdge - c.leftEdge + 1.0) * std::cos(std::atan(c.slope));
    t.diameterM = widthPx * t.depthM / std::max(1.0, f - 0.5 * widthPx);
    // Axis at ground level: the base row, the disparity fit extrapolated there.
    const double dBase = std::max(context.minDisparityPx, c.dRef + c.dSlope * (c.vBottom - c.vRef));
    const double uBase = 0.5 * (c.leftEdge + c.rightEdge) + atBottom;
    const double xFront = geometry.forwardM(c.vBottom, dBase);
    const double yFront = geometry.lateralM(uBase, dBase);
    const double frontRange = std::hypot(xFront, yFront);
    t.rangeM = frontRange + 0.5 * t.diameterM;
    const double scale = frontRange > 0.0 ? t.rangeM / frontRange : 1.0;
    t.xM = xFront * scale;
    t.yM = yFront * scale;
    t.bearingDeg = degrees(std::atan2(t.yM, t.xM));
    const int rows = std::max(1, c.vBottom - c.vTop + 1);
    const double dSigma = std::max(kMinMeanDisparitySigmaPx, c.dSigmaPx / std::sqrt(rows));
    t.rangeSigmaM = t.depthM * t.depthM / fb * dSigma;
    const double heightScore = std::min(1.0, c.visibleHeightM / (2.0 * context.params.minHeightM));
    const double edgeScore = std::min(1.0, c.edgeStrength / kStrongEdgeStep);
    const double area = std::max(1.0, widthPx * rows);
    const double densityScore = std::min(1.0, c.pixelCount / area);
    t.confidence = c.confidenceScale * (kHeightWeight * heightScore + kEdgeWeight * edgeScore +
                                        kDensityWeight * densityScore);
    return t;
}

}  // namespace canopy::algo::trunks
