// V- and U-disparity histograms (see vdisparity.h).
#include "canopy/algo/vdisparity.h"

#include <algorithm>

namespace canopy::algo {

void allocateHistograms(cv::Size imageSizePx, int numDisparities, cv::Mat& vdisp, cv::Mat& udisp) {
    vdisp.create(imageSizePx.height, numDisparities, CV_32SC1);
    udisp.create(numDisparities, imageSizePx.width, CV_32SC1);
    vdisp.setTo(0);
    udisp.setTo(0);
}

void computeUVDisparity(const cv::Mat& disparityPx, cv::Mat& vdisp, cv::Mat& udisp) {
    const int numDisparities = vdisp.cols;
    // std::fill, not Mat::setTo: setTo allocates a scratch block per call in OpenCV 4.6.
    std::fill(vdisp.ptr<int>(0), vdisp.ptr<int>(0) + vdisp.total(),
              0);  // continuous: allocateHistograms
    std::fill(udisp.ptr<int>(0), udisp.ptr<int>(0) + udisp.total(), 0);
    for (int v = 0; v < disparityPx.rows; ++v) {
        const float* d = disparityPx.ptr<float>(v);
        int* vRow = vdisp.ptr<int>(v);
        for (int u = 0; u < disparityPx.cols; ++u) {
            const int bin = disparityBin(d[u], numDisparities);
            if (bin == 0) continue;
            ++vRow[bin];
            ++udisp.ptr<int>(bin)[u];
        }
    }
}

}  // namespace canopy::algo
