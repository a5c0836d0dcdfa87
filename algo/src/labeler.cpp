// labelPixels (see labeler.h).
#include "canopy/algo/labeler.h"

#include <algorithm>
#include <cmath>

#include "canopy/common/class_ids.h"

namespace canopy::algo {

namespace {

constexpr double kMaxConfidence = 255.0;
constexpr double kMinDecisionConfidence = 128.0;  // a labelled pixel is at least "likely"

// Ground: full confidence on the plane, falling to kMinDecisionConfidence at
// the tolerance. Obstacle: rising from kMinDecisionConfidence at the
// tolerance to full at twice the tolerance.
uint8_t groundConfidence(double heightM, double toleranceM) {
    const double c = kMaxConfidence - (kMaxConfidence - kMinDecisionConfidence) * std::abs(heightM) / toleranceM;
    return static_cast<uint8_t>(std::clamp(c, kMinDecisionConfidence, kMaxConfidence));
}

uint8_t obstacleConfidence(double heightM, double toleranceM) {
    const double c = kMinDecisionConfidence + (kMaxConfidence - kMinDecisionConfidence) * (heightM - toleranceM) / toleranceM;
    return static_cast<uint8_t>(std::clamp(c, kMinDecisionConfidence, kMaxConfidence));
}

}  // namespace

void labelPixels(const cv::Mat& disparityPx, const GroundGeometry& geometry, const GroundParams& params,
                 cv::Mat& labels, cv::Mat& confidence) {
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

}  // namespace canopy::algo
