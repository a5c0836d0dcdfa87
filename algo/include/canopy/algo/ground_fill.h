// Ground densification: labels the invalid-disparity pixels below the
// horizon that lie inside ground. Matching fails on blurred or shadowed near
// ground and in the left border strip (no search range), which left about a
// third of the ground "unknown". A pixel with no disparity and no label is
// filled with ground when, walking from it to the first labelled pixel in
// each of the four directions (left, right, up, down), at least
// fillMinSides of them meet ground (the image's left, right and bottom
// borders and the horizon row count as ground; labels above the horizon are
// not looked at). With colour, a side counts only when the ground it meets
// has the candidate's chromaticity (within fillMaxChromaDist): a textureless
// bush also has no disparity and ground around it, but not its colour. The
// ground colour of a side is a running mean over the ground pixels the
// walk passed last (shadows change brightness, not chromaticity). A second,
// frame-wide colour gate: the candidate's chromaticity bin must be at least
// as frequent among this frame's disparity-labelled ground pixels as among
// its obstacle and trunk pixels (a bush whose rim leaked into the ground
// labels still has the colour of the obstacles).
// Runs after the water
// stage: water, trunk and obstacle pixels stop the walk and are never
// overwritten.
//
// Frame path: create() sizes the scratch; fill() does not allocate.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/algo/pipeline.h"
#include "canopy/common/result.h"

namespace canopy::algo {

class GroundFiller {
  public:
    static Result<GroundFiller> create(const GroundParams& params, cv::Size imageSizePx);

    // leftBgr: rectified left colour CV_8UC3, or empty (no colour test).
    // disparityPx CV_32FC1 (<= 0 invalid); labels, confidence CV_8UC1,
    // updated in place. Rows at or above horizonRow are never filled.
    // Returns the number of pixels filled.
    int fill(const cv::Mat& leftBgr, const cv::Mat& disparityPx, int horizonRow, cv::Mat& labels,
             cv::Mat& confidence);

  private:
    GroundFiller() = default;
    // Chromaticity of a pixel, 0-255 per channel: (r, g) / (r + g + b).
    struct Chroma {
        float r = 0.0f, g = 0.0f;
    };
    static void blendChroma(Chroma& mean, const Chroma& own, bool fresh);
    void computeChroma(const cv::Mat& leftBgr, int firstRow);
    void sweepDown(const cv::Mat& disparityPx, const cv::Mat& labels, int firstRow);
    int sweepUp(const cv::Mat& disparityPx, int firstRow, cv::Mat& labels, cv::Mat& confidence);
    bool sideAgrees(uint8_t side, const Chroma& sideChroma, const Chroma& own) const;
    void countColours(const cv::Mat& labels, const cv::Mat& disparityPx, int firstRow);
    bool colourIsGround(const Chroma& own) const;
    static int chromaBin(const Chroma& c);

    int minSides_ = 3;
    uint8_t confidence_ = 0;
    float maxChromaDist_ = 0.0f;     // 0: colour test off
    bool colour_ = false;            // this frame has colour
    cv::Mat chroma_;                 // CV_32FC2 chromaticity of the left image
    cv::Mat leftSide_, upSide_;      // CV_8UC1: class met walking left / up from a candidate
    cv::Mat leftChroma_, upChroma_;  // CV_32FC2: ground colour met walking left / up
    std::vector<uint8_t> colLast_;   // per column: last label met in the current sweep
    std::vector<Chroma> colChroma_;  // per column: running ground colour of the current sweep
    std::vector<int> groundHist_, obstacleHist_;  // chromaticity histograms of this frame
    int groundTotal_ = 0, obstacleTotal_ = 0;
};

}  // namespace canopy::algo
