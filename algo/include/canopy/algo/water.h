// Water detection (see pipeline.h WaterParams for the cues and parameters).
//
// Runs after labelPixels/labelTrunks: considers ground and unknown pixels
// below the horizon, relabels the water ones as ClassId::kWater with a
// confidence, estimates the reference/polarized gain ratio G from non-water
// ground pixels, and groups water pixels into bodies.
//
// Method, per frame:
//  1. Box sums of both grey images and of the polarized image's squares,
//     over the searched rows.
//  2. G = median over dry ground pixels (ground label, valid disparity, not
//     water last frame) of the reference/polarized box-mean ratio at
//     corresponding pixels (left u <-> right u - d).
//  3. Per candidate pixel (ground, or unknown with no disparity or a
//     disparity below the ground plane; below the horizon; within
//     maxRangeM) an evidence score: polarization P = ref / (G * pol) at the
//     correspondence (pixel disparity, or the ground plane's at that row),
//     plus votes from the disparity state (invalid / mirror image / matched
//     ground), texture of the polarized image and the sky-reflection colour
//     rules. Evidence is filtered over frames (persistenceAlpha); >= 1 is water.
//  4. Open + close (3x3), column fill of short gaps, connected components
//     (small ones dropped) -> labels, confidence and WaterBody objects.
//
// Threading: one instance per thread. Frame path: create() sizes every
// buffer; detect() does not allocate.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/algo/connected_components.h"
#include "canopy/algo/ground_geometry.h"
#include "canopy/algo/pipeline.h"
#include "canopy/common/result.h"

namespace canopy::algo {

struct WaterOutput {
    double gainRatio = 1.0;  // estimated G (reference / polarized) on non-water ground
    int bodyCount = 0;
    std::array<WaterBody, kMaxWaterBodies> bodies{};  // nearest first
};

class WaterDetector {
  public:
    // referenceIsLeft: the left lens carries the 0 deg polarizer.
    static Result<WaterDetector> create(const WaterParams& params, const CameraModel& camera,
                                        bool referenceIsLeft);

    // leftBgr: rectified left colour (CV_8UC3), or empty (the colour cue is
    // then skipped). leftGray/rightGray: rectified CV_8UC1. disparityPx:
    // CV_32FC1 of the left image (<= 0 invalid). labels/confidence: CV_8UC1,
    // updated in place. Inputs of the wrong size or type: nothing is found.
    void detect(const cv::Mat& leftBgr, const cv::Mat& leftGray, const cv::Mat& rightGray,
                const cv::Mat& disparityPx, const GroundGeometry& geometry, cv::Mat& labels,
                cv::Mat& confidence, WaterOutput& out);

    // Forgets the previous frames (persistence, gain, last water mask).
    void reset();

  private:
    WaterDetector() = default;

    // Per-row ground geometry of this frame.
    struct RowGeometry {
        float groundDispPx = 0.0f;  // disparity of the ground plane at this row, <= 0 above horizon
        double forwardM = 0.0;      // forward distance of the ground at this row
        double heightFactor = 0.0;  // B * k(v): height above ground = h - heightFactor / d
    };

    // A component found this frame, kept while it is among the nearest.
    struct BodyStats {
        int count = 0;
        int uMin = 0, uMax = 0, vMin = 0, vMax = 0;
        double confSum = 0.0;
    };

    bool inputsOk(const cv::Mat& leftBgr, const cv::Mat& leftGray, const cv::Mat& rightGray,
                  const cv::Mat& disparityPx, const cv::Mat& labels,
                  const cv::Mat& confidence) const;
    void prepareRows(const GroundGeometry& geometry);
    void computeBoxSums(const cv::Mat& refGray, const cv::Mat& polGray);
    double estimateGain(const cv::Mat& disparityPx, const cv::Mat& labels);
    bool eligible(uint8_t label, float dispPx, const RowGeometry& row) const;
    float pixelEvidence(const cv::Mat& leftBgr, float dispPx, int u, int v,
                        const RowGeometry& row) const;
    void scoreEvidence(const cv::Mat& leftBgr, const cv::Mat& disparityPx, const cv::Mat& labels);
    void morphology();
    void fillColumns();
    void fillRows();
    double correspondingRatio(int uLeft, int uRight, int v, int slackPx) const;
    void extractBodies(WaterOutput& out);
    void addToBody(int v, int u, BodyStats& stats);
    void addBody(const BodyStats& stats, WaterOutput& out);
    int outline(const BodyStats& stats, WaterBody& body);
    void writeLabels(cv::Mat& labels, cv::Mat& confidence) const;
    static uint8_t pixelConfidence(float evidence);

    // Box mean over the window centred at (u, v) from a box-sum plane.
    double boxMean(const cv::Mat& sums, int u, int v) const;

    WaterParams params_;
    CameraModel camera_;
    bool referenceIsLeft_ = true;
    int halfWindowPx_ = 2;
    double invArea_ = 1.0 / 25.0;  // 1 / window pixel count
    int firstRow_ = 0;             // first row searched this frame (horizon / maxRangeM)
    double groundHeightM_ = 0.0;   // camera height above the plane this frame
    double gain_ = 1.0;
    bool havePrevious_ = false;

    std::vector<RowGeometry> rows_;  // heightPx
    cv::Mat sumRef_;                 // CV_32SC1 window sums of the reference image (searched rows)
    cv::Mat sumPol_;                 // same, polarized image
    cv::Mat sumPolSq_;               // same, squares of the polarized image
    std::vector<int32_t> columnSums_;  // box-sum scratch, w
    cv::Mat eligible_;                 // CV_8UC1 1 = candidate region pixel this frame
    cv::Mat evidence_;                 // CV_32FC1 filtered evidence, persists across frames
    cv::Mat mask_;     // CV_8UC1 water mask; after detect(): the final water (gain exclusion)
    cv::Mat maskTmp_;  // CV_8UC1 morphology scratch
    std::vector<int> gainHistogram_;      // log-ratio bins
    ComponentGrower components_;          // water components, w*h
    std::vector<int> rowMinU_, rowMaxU_;  // per-row extent of the current component
    std::vector<int> colLastWater_;       // column fill: last water row per column, -1 none
    std::vector<uint8_t> colBlocked_;     // column fill: a non-candidate pixel since then
    std::vector<cv::Point2d> groundPoints_, hull_;  // vehicle-frame outline scratch
};

}  // namespace canopy::algo
