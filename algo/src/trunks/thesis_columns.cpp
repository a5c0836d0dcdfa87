// The thesis's column test (labelTrunks in trunk_detector.h), kept as the
// baseline TrunkDetector is measured against; the pipeline does not call it.
#include <algorithm>

#include "canopy/algo/trunk_detector.h"
#include "canopy/algo/vdisparity.h"
#include "canopy/common/class_ids.h"

namespace canopy::algo {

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
