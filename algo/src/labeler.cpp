// labelPixels (see labeler.h).
#include "canopy/algo/labeler.h"

#include <algorithm>
#include <cmath>

#include "canopy/algo/vdisparity.h"
#include "canopy/common/class_ids.h"

namespace canopy::algo {

namespace {

constexpr double kMaxConfidence = 255.0;
constexpr double kMinDecisionConfidence = 128.0;  // a labelled pixel is at least "likely"

// Ground: full confidence on the plane, falling to kMinDecisionConfidence at
// the tolerance. Obstacle: rising from kMinDecisionConfidence at the
// tolerance to full at twice the tolerance.
uint8_t groundConfidence(double heightM, double toleranceM) {
    const double c =
        kMaxConfidence - (kMaxConfidence - kMinDecisionConfidence) * std::abs(heightM) / toleranceM;
    return static_cast<uint8_t>(std::clamp(c, kMinDecisionConfidence, kMaxConfidence));
}

uint8_t obstacleConfidence(double heightM, double toleranceM) {
    const double c = kMinDecisionConfidence + (kMaxConfidence - kMinDecisionConfidence) *
                                                  (heightM - toleranceM) / toleranceM;
    return static_cast<uint8_t>(std::clamp(c, kMinDecisionConfidence, kMaxConfidence));
}

}  // namespace

void labelPixels(const cv::Mat& disparityPx, const GroundGeometry& geometry,
                 const GroundParams& params, cv::Mat& labels, cv::Mat& confidence) {
    const double horizon = geometry.horizonRow();
    const double baselineM = geometry.camera().baselineM;
    const double tol = params.maxHeightAboveGroundM;
    for (int v = 0; v < disparityPx.rows; ++v) {
        const float* d = disparityPx.ptr<float>(v);
        uint8_t* label = labels.ptr<uint8_t>(v);
        uint8_t* conf = confidence.ptr<uint8_t>(v);
        const double rowFactor = baselineM * geometry.rowHeightFactor(v);
        const bool belowHorizon = v > horizon;
        for (int u = 0; u < disparityPx.cols; ++u) {
            label[u] = toByte(ClassId::kUnknown);
            conf[u] = 0;
            if (!(d[u] > 0.0f)) continue;
            const double heightM = geometry.heightM() - rowFactor / static_cast<double>(d[u]);
            if (belowHorizon && std::abs(heightM) <= tol) {
                label[u] = toByte(ClassId::kGround);
                conf[u] = groundConfidence(heightM, tol);
            } else if (heightM > tol && heightM <= params.maxObstacleHeightM) {
                label[u] = toByte(ClassId::kObstacle);
                conf[u] = obstacleConfidence(heightM, tol);
            }
        }
    }
}

namespace {

constexpr int kMinFootRunPx = 3;  // obstacle rows in a column before the foot rule applies

// Cross-slope. A ground plane tilted sideways (or a rolled camera) is still a
// plane, and a plane is linear in (u, v, d): it adds a * (u - cx) to the ground
// disparity of every row, with a = s * B / h for a lateral slope s (B the
// baseline, h the camera height). The per-row profile cannot hold that term,
// so it is fitted per frame. Bounded to this slope (issue 21: cross-slopes up
// to 20 %, plus roll on bumps).
constexpr double kMaxCrossSlope = 0.35;
constexpr int kLateralSampleStepPx = 4;  // every n-th row and column feeds the fit
constexpr int kLateralFitPasses = 3;     // one wide pass, then trimmed to the profile band
constexpr int kMinLateralSamples = 200;  // fewer (pooled or per image half): no cross-slope term
// The halves' slopes must agree within this fraction of the larger plus a
// noise floor (0.002 px/px: 0.6 px of disparity at the image side).
constexpr double kMaxHalfDisagreement = 0.5;
constexpr double kHalfSlopeNoisePxPerPx = 0.002;

}  // namespace

Result<PixelLabeler> PixelLabeler::create(const GroundParams& params, cv::Size imageSizePx) {
    if (!(params.footDisparityTolPx >= 0.0))
        return Error{"ground.foot_disparity_tol_px: must be >= 0"};
    if (!(params.maxStepDownM >= 0.0)) return Error{"ground.max_step_down_m: must be >= 0"};
    PixelLabeler labeler;
    labeler.params_ = params;
    labeler.footAnchorPx_.assign(static_cast<size_t>(imageSizePx.width), 0.0f);
    labeler.runRows_.assign(static_cast<size_t>(imageSizePx.width), 0);
    labeler.rowOffsetPx_.assign(static_cast<size_t>(imageSizePx.height), 0.0);
    return labeler;
}

namespace {

// Running sums of one row's (x, r) samples, x = u - cx.
struct RowSums {
    double n = 0.0, sx = 0.0, sr = 0.0, xx = 0.0, xr = 0.0;
    void add(double x, double r) {
        n += 1.0;
        sx += x;
        sr += r;
        xx += x * x;
        xr += x * r;
    }
    RowSums operator+(const RowSums& o) const {
        return {n + o.n, sx + o.sx, sr + o.sr, xx + o.xx, xr + o.xr};
    }
};

// Slope sums pooled over rows, each row centred on its own means.
struct SlopeSums {
    double xx = 0.0, xr = 0.0;
    int samples = 0;
    void addRow(const RowSums& row) {
        if (row.n < 2.0) return;
        xx += row.xx - row.sx * row.sx / row.n;
        xr += row.xr - row.sx * row.sr / row.n;
        samples += static_cast<int>(row.n);
    }
    bool enough() const { return samples >= kMinLateralSamples && xx > 0.0; }
    double slope() const { return xr / xx; }
};

// A plane gives both image halves the same slope; an obstacle field or a
// bank on one side does not (it would tilt the reference under itself).
bool halvesAgree(const SlopeSums& left, const SlopeSums& right) {
    if (!left.enough() || !right.enough()) return false;
    const double a = left.slope();
    const double b = right.slope();
    return std::abs(a - b) <=
           kMaxHalfDisagreement * std::max(std::abs(a), std::abs(b)) + kHalfSlopeNoisePxPerPx;
}

}  // namespace

// Least squares of r = d - dG(v) against (u - cx) on a sparse sample, with
// an offset of its own per sampled row (the profile may sit off the centre of
// a row whose ground disparities a cross-slope spreads, so only the slope
// within each row is pooled): first over everything the largest cross-slope
// could put on the ground, then over the pixels within the profile's band of
// the last fit (obstacles, ditches and mismatches leave the sample). No term
// (0) unless the left and right image halves agree on it.
double PixelLabeler::fitLateralGradient(const cv::Mat& disparityPx, const GroundGeometry& geometry,
                                        const GroundProfile& profile) {
    const double cxPx = geometry.camera().cxPx;
    const double maxGradient = kMaxCrossSlope * geometry.camera().baselineM / geometry.heightM();
    double gradient = 0.0;
    std::fill(rowOffsetPx_.begin(), rowOffsetPx_.end(), 0.0);
    for (int pass = 0; pass < kLateralFitPasses; ++pass) {
        const double spread = pass == 0 ? maxGradient : 0.0;
        SlopeSums all, left, right;
        for (int v = disparityPx.rows - 1; v >= 0; v -= kLateralSampleStepPx) {
            const auto groundPx = static_cast<double>(profile.groundDisparityPx(v));
            if (!(groundPx > 0.0)) break;  // the profile has ended: above the horizon
            const float* d = disparityPx.ptr<float>(v);
            double& offset = rowOffsetPx_[static_cast<size_t>(v)];
            RowSums rowLeft, rowRight;
            for (int u = 0; u < disparityPx.cols; u += kLateralSampleStepPx) {
                if (!(d[u] > 0.0f)) continue;
                const double x = u - cxPx;
                const double r = static_cast<double>(d[u]) - groundPx;
                if (std::abs(r - gradient * x - offset) <=
                    spread * std::abs(x) + params_.profileSearchPx)
                    (x < 0.0 ? rowLeft : rowRight).add(x, r);
            }
            const RowSums row = rowLeft + rowRight;
            all.addRow(row);
            left.addRow(rowLeft);
            right.addRow(rowRight);
            if (row.n > 0.0) offset = (row.sr - gradient * row.sx) / row.n;  // next pass's band
        }
        if (!all.enough() || (pass == kLateralFitPasses - 1 && !halvesAgree(left, right))) {
            std::fill(rowOffsetPx_.begin(), rowOffsetPx_.end(), 0.0);
            return 0.0;
        }
        gradient = std::clamp(all.slope(), -maxGradient, maxGradient);
    }
    spreadRowOffsets(gradient, geometry.camera());
    return gradient;
}

// The profile sits off a row's centre by at most the half-spread the
// cross-slope gives the row's ground disparities, |a| * (the farther image
// side from cx); without a cross-slope the offsets vanish, so they cannot
// carry the ground reference down into a ditch. Rows between the sampled
// ones take the nearest sampled row's offset.
void PixelLabeler::spreadRowOffsets(double gradient, const CameraModel& camera) {
    const double bound = std::abs(gradient) * std::max(camera.cxPx, camera.widthPx - camera.cxPx);
    const int rows = static_cast<int>(rowOffsetPx_.size());
    for (int v = rows - 1; v >= 0; v -= kLateralSampleStepPx) {
        double& offset = rowOffsetPx_[static_cast<size_t>(v)];
        offset = std::clamp(offset, -bound, bound);
    }
    for (int v = 0; v < rows; ++v) {
        const int fromEnd = (rows - 1 - v + kLateralSampleStepPx / 2) / kLateralSampleStepPx;
        const int sampled = std::max(rows - 1 - fromEnd * kLateralSampleStepPx, 0);
        rowOffsetPx_[static_cast<size_t>(v)] = rowOffsetPx_[static_cast<size_t>(sampled)];
    }
}

void PixelLabeler::label(const cv::Mat& disparityPx, const GroundGeometry& geometry,
                         const GroundProfile& profile, cv::Mat& labels, cv::Mat& confidence) {
    if (params_.crossSlopeEnabled) {
        lateralGradient_ = fitLateralGradient(disparityPx, geometry, profile);
    } else {
        lateralGradient_ = 0.0;
        std::fill(rowOffsetPx_.begin(), rowOffsetPx_.end(), 0.0);
    }
    std::fill(runRows_.begin(), runRows_.end(), 0);
    for (int v = 0; v < disparityPx.rows; ++v)
        labelRow(v, disparityPx, geometry, profile, labels, confidence);
}

// One row. Heights are against the ground reference dG(v) + b(v) + a * (u -
// cx) (the profile, the cross-slope fit's bounded row offset and its lateral
// term) where the profile holds (below its horizon), against the plane
// elsewhere. Below the horizon:
//   -(step down + margin) <= height <= step up: ground (or the foot of the
//       obstacle run above it);
//   height > step up (up to maxObstacleHeightM): obstacle;
//   height < -(step down + margin): obstacle, a negative hazard (a ditch
//       bottom, the ground beyond a drop-off: the disparity jumps farther
//       than the ground predicts for that pixel).
// The margin is the height error of a ground pixel matched
// belowGroundDisparityPx too far: dY/dd = rowFactor / dG^2.
// The ground reference at ground disparity groundPx: Y of the ground (the
// plane's height where the profile has ended) and the depth below it that is
// still ground.
PixelLabeler::Reference PixelLabeler::reference(double groundPx, double rowFactor,
                                                double planeHeightM) const {
    if (!(groundPx > 0.0)) return {false, planeHeightM, 0.0};
    const double groundY = rowFactor / groundPx;
    return {true, groundY,
            params_.maxStepDownM + params_.belowGroundDisparityPx * groundY / groundPx};
}

void PixelLabeler::labelRow(int v, const cv::Mat& disparityPx, const GroundGeometry& geometry,
                            const GroundProfile& profile, cv::Mat& labels, cv::Mat& confidence) {
    const double tol = params_.maxHeightAboveGroundM;
    const auto footTol = static_cast<float>(params_.footDisparityTolPx);
    const double cxPx = geometry.camera().cxPx;
    const float* d = disparityPx.ptr<float>(v);
    uint8_t* label = labels.ptr<uint8_t>(v);
    uint8_t* conf = confidence.ptr<uint8_t>(v);
    const double rowFactor = geometry.camera().baselineM * geometry.rowHeightFactor(v);
    const auto profilePx = static_cast<double>(profile.groundDisparityPx(v));
    const double rowGroundPx =
        profilePx > 0.0 ? profilePx + rowOffsetPx_[static_cast<size_t>(v)] : 0.0;
    // Without a cross-slope term the reference is the row's: no division per pixel.
    const bool lateral = lateralGradient_ != 0.0 && rowGroundPx > 0.0;
    Reference ref = reference(rowGroundPx, rowFactor, geometry.heightM());
    for (int u = 0; u < disparityPx.cols; ++u) {
        label[u] = toByte(ClassId::kUnknown);
        conf[u] = 0;
        if (!(d[u] > 0.0f)) continue;
        const auto col = static_cast<size_t>(u);
        if (lateral)
            ref = reference(rowGroundPx + lateralGradient_ * (u - cxPx), rowFactor,
                            geometry.heightM());
        const double heightM = ref.groundY - rowFactor / static_cast<double>(d[u]);
        if (heightM > tol) {
            if (heightM > params_.maxObstacleHeightM) continue;  // canopy, sky: unknown
            label[u] = toByte(ClassId::kObstacle);
            conf[u] = obstacleConfidence(heightM, tol);
            footAnchorPx_[col] = d[u];
            ++runRows_[col];
            continue;
        }
        if (!ref.belowHorizon) continue;
        const double down = ref.down;
        if (heightM < -down) {
            label[u] = toByte(ClassId::kObstacle);
            conf[u] = obstacleConfidence(-heightM, down);
            continue;
        }
        const bool foot =
            runRows_[col] >= kMinFootRunPx && std::abs(d[u] - footAnchorPx_[col]) <= footTol;
        label[u] = toByte(foot ? ClassId::kObstacle : ClassId::kGround);
        conf[u] = foot ? static_cast<uint8_t>(kMinDecisionConfidence)
                       : groundConfidence(heightM, heightM < 0.0 ? down : tol);
        if (!foot) runRows_[col] = 0;
    }
}

}  // namespace canopy::algo
