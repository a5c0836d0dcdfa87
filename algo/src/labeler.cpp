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

constexpr int kMinTrunkPixels = 20;  // floor of the column count, against noise at small d

void countObstacleColumns(const cv::Mat& disparityPx, const cv::Mat& labels, cv::Mat& udisp) {
    std::fill(udisp.ptr<int>(0), udisp.ptr<int>(0) + udisp.total(),
              0);  // continuous: allocateHistograms
    for (int v = 0; v < disparityPx.rows; ++v) {
        const float* d = disparityPx.ptr<float>(v);
        const uint8_t* label = labels.ptr<uint8_t>(v);
        for (int u = 0; u < disparityPx.cols; ++u) {
            if (label[u] != toByte(ClassId::kObstacle)) continue;
            const int bin = disparityBin(d[u], udisp.rows);
            if (bin > 0) ++udisp.ptr<int>(bin)[u];
        }
    }
}

}  // namespace

void labelTrunks(const cv::Mat& disparityPx, double baselineM, const TrunkParams& params,
                 cv::Mat& obstacleUdisp, cv::Mat& labels) {
    countObstacleColumns(disparityPx, labels, obstacleUdisp);
    const int maxBin = obstacleUdisp.rows - 1;
    const double rowsPerBin = params.minHeightM / baselineM;  // threshold rows per px of disparity
    for (int v = 0; v < disparityPx.rows; ++v) {
        const float* d = disparityPx.ptr<float>(v);
        uint8_t* label = labels.ptr<uint8_t>(v);
        for (int u = 0; u < disparityPx.cols; ++u) {
            if (label[u] != toByte(ClassId::kObstacle)) continue;
            const int bin = disparityBin(d[u], obstacleUdisp.rows);
            if (bin == 0) continue;
            int count = obstacleUdisp.ptr<int>(bin)[u];
            if (bin > 1) count += obstacleUdisp.ptr<int>(bin - 1)[u];
            if (bin < maxBin) count += obstacleUdisp.ptr<int>(bin + 1)[u];
            if (count >= kMinTrunkPixels && count >= rowsPerBin * bin)
                label[u] = toByte(ClassId::kTrunk);
        }
    }
}

}  // namespace canopy::algo
