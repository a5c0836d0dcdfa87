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

}  // namespace

Result<PixelLabeler> PixelLabeler::create(const GroundParams& params, cv::Size imageSizePx) {
    if (!(params.footDisparityTolPx >= 0.0))
        return Error{"ground.foot_disparity_tol_px: must be >= 0"};
    PixelLabeler labeler;
    labeler.params_ = params;
    labeler.footAnchorPx_.assign(static_cast<size_t>(imageSizePx.width), 0.0f);
    labeler.runRows_.assign(static_cast<size_t>(imageSizePx.width), 0);
    return labeler;
}

void PixelLabeler::label(const cv::Mat& disparityPx, const GroundGeometry& geometry,
                         const GroundProfile& profile, cv::Mat& labels, cv::Mat& confidence) {
    const double baselineM = geometry.camera().baselineM;
    const double tol = params_.maxHeightAboveGroundM;
    const auto footTol = static_cast<float>(params_.footDisparityTolPx);
    std::fill(runRows_.begin(), runRows_.end(), 0);
    for (int v = 0; v < disparityPx.rows; ++v) {
        const float* d = disparityPx.ptr<float>(v);
        uint8_t* label = labels.ptr<uint8_t>(v);
        uint8_t* conf = confidence.ptr<uint8_t>(v);
        const double rowFactor = baselineM * geometry.rowHeightFactor(v);
        const double groundPx = static_cast<double>(profile.groundDisparityPx(v));
        const bool belowHorizon = groundPx > 0.0;
        // Y of the ground at this row (plane height where the profile has ended).
        const double groundY = belowHorizon ? rowFactor / groundPx : geometry.heightM();
        // Height error of a ground pixel matched belowGroundDisparityPx too
        // far: dY/dd = rowFactor / d^2.
        const double below =
            belowHorizon ? tol + params_.belowGroundDisparityPx * rowFactor / (groundPx * groundPx)
                         : tol;
        for (int u = 0; u < disparityPx.cols; ++u) {
            label[u] = toByte(ClassId::kUnknown);
            conf[u] = 0;
            if (!(d[u] > 0.0f)) continue;
            const auto col = static_cast<size_t>(u);
            const double heightM = groundY - rowFactor / static_cast<double>(d[u]);
            if (belowHorizon && heightM <= tol && heightM >= -below) {
                const bool foot = runRows_[col] >= kMinFootRunPx &&
                                  std::abs(d[u] - footAnchorPx_[col]) <= footTol;
                label[u] = toByte(foot ? ClassId::kObstacle : ClassId::kGround);
                conf[u] = foot ? static_cast<uint8_t>(kMinDecisionConfidence)
                               : groundConfidence(heightM, heightM < 0.0 ? below : tol);
                if (!foot) runRows_[col] = 0;
            } else if (heightM > tol && heightM <= params_.maxObstacleHeightM) {
                label[u] = toByte(ClassId::kObstacle);
                conf[u] = obstacleConfidence(heightM, tol);
                footAnchorPx_[col] = d[u];
                ++runRows_[col];
            }
        }
    }
}

}  // namespace canopy::algo
