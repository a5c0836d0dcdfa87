// The perception pipeline: one stereo pair in, labels + disparity + a
// vehicle-frame terrain grid out.
//
// Threading: a Pipeline instance is used by one thread at a time (the
// daemon's perception thread, or canopy-replay's main thread). create() and
// prepareResult() allocate (start-up); process() must not allocate once a
// FrameResult has been prepared and one warm-up frame has run.
//
// algo/ is free of driver, DDS and systemd headers: inputs are plain cv::Mat.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "canopy/algo/frame_capacities.h"
#include "canopy/algo/terrain_grid.h"
#include "canopy/common/result.h"
#include "canopy/common/stages.h"

namespace canopy::algo {

// Rectified pinhole stereo model plus the nominal mount (priors).
struct CameraModel {
    int widthPx = 640;
    int heightPx = 480;
    double focalPx = 500.0;
    double cxPx = 320.0;
    double cyPx = 240.0;
    double baselineM = 0.12;
    double mountHeightM = 1.3;     // prior for the ground fit
    double mountPitchDeg = -15.0;  // prior; negative = looking down
};

// Optional raw-to-rectified calibration (OpenCV stereoCalibrate conventions).
// When empty, input is taken as already rectified and passed through.
struct StereoCalibration {
    cv::Mat K1, D1, K2, D2, R, T;
    bool empty() const { return K1.empty(); }
};

enum class DisparityAlgorithm { kBlockMatching, kSgbm, kSgbm3Way, kSgm };

struct DisparityParams {
    DisparityAlgorithm algorithm = DisparityAlgorithm::kBlockMatching;
    int numDisparities = 64;      // px, multiple of 16
    int blockSizePx = 11;         // odd
    int textureThreshold = 10;    // BM: minimum summed texture in the block
    int uniquenessRatioPct = 10;  // best match must beat the 2nd by this %
    int lrMaxDiffPx = 1;          // left-right consistency tolerance; <0 disables
    int speckleWindowPx = 100;    // speckle filter region size; 0 disables
    int speckleRangePx = 2;
    // BM: also match the left numDisparities columns (no decision in
    // StereoBM) over the disparities whose block stays inside the right
    // image: near objects at the left edge get disparity.
    bool matchLeftBand = true;

    bool operator==(const DisparityParams&) const = default;
};

// Ground estimation method: "ransac" (robust line with a slope prior in
// V-disparity) or "kmeans" (the thesis: K-means on hue, saturation and
// disparity of the lower half, a line per cluster, the ground line chosen
// among them).
enum class GroundMethod { kRansac, kKmeans };

struct GroundParams {
    GroundMethod method = GroundMethod::kRansac;
    double maxHeightAboveGroundM = 0.12;  // ground tolerance, metres above the ground profile
    // Below the profile the tolerance also covers this much disparity error:
    // far ground matched a fraction of a pixel too far lies well below the
    // plane in metres (0.17 m per px at 8 m with a 0.12 m baseline), and
    // nothing solid stands below the ground, px.
    double belowGroundDisparityPx = 1.0;
    // Traversable step down: a pixel lower than the ground reference by more
    // than this (plus the disparity-error margin above) is a negative hazard
    // (ditch bottom, the far side of a drop-off), labelled obstacle, metres.
    // The step up is maxHeightAboveGroundM.
    double maxStepDownM = 0.2;
    // Cross-slope term of the ground reference (labeler.h): off by default
    // until it stops costing obstacle pixels on the random world (issue 21).
    bool crossSlopeEnabled = false;
    double maxObstacleHeightM = 2.5;  // above this (canopy, sky) a pixel stays unknown, metres
    double maxSlopeDeviation = 0.35;  // allowed |m - m_prior| / m_prior of the V-disparity line
    int ransacIterations = 200;
    double ransacInlierPx = 1.5;  // V-disparity inlier band: px of disparity from the line, per row
    uint32_t ransacSeed = 12345;  // fixed seed: deterministic output
    int minGroundPoints = 200;
    int minInlierDisparities = 8;  // the ground line must be supported at this many disparity bins
    double smoothingAlpha = 0.0;   // weight of the previous frame's line, [0, 1); 0 = per-frame fit
    // Tracking through pitch vibration: pitch moves the V-disparity line
    // parallel to itself, so the slope (camera height) is filtered with
    // this weight of the previous frame while the intercept follows each
    // frame; a failed fit reuses the last estimate for up to trackHoldFrames.
    double slopeTrackingAlpha = 0.7;  // [0, 1); 0 = off
    int trackHoldFrames = 5;
    // Piecewise profile: per row, the ground disparity is re-estimated from
    // the V-disparity cells near the fitted line (slopes, downhill).
    bool profileEnabled = true;
    double profileSearchPx = 2.0;   // half-width of the per-row search band around the line, px
    int profileWindowRows = 9;      // smoothing window of the per-row profile, rows (odd)
    int profileMinRowSupport = 20;  // a row needs this many band pixels to trust its own estimate
    // Foot of upright objects: ground-height pixels directly below an
    // obstacle run whose disparity stays within this of the run's bottom
    // disparity belong to the same vertical surface (trunk bases), px.
    double footDisparityTolPx = 0.35;
    // Densification of invalid-disparity ground (ground_fill.h).
    bool fillEnabled = true;
    int fillMinSides = 3;             // of left/right/up/down that must meet ground
    int fillConfidence = 100;         // 0-255 confidence of filled pixels
    double fillMaxChromaDist = 12.0;  // colour gate: chromaticity distance, 0-255 scale; 0 = off
    // Thesis K-means variant (method = kKmeans).
    int kmeansClusters = 5;
    int kmeansIterations = 10;
    double kmeansEpsilon = 1.0;  // stop when no centre moves more than this (feature units)
    uint32_t kmeansSeed = 4242;  // k-means++ seeding: fixed seed, deterministic
    int kmeansSampleStep = 2;    // features from every n-th row and column of the lower half
    // U-disparity cell count above which pixels are upright (thesis: 20).
    int uDispObstacleCount = 20;

    bool operator==(const GroundParams&) const = default;
};

// Trunks: regions of depth-continuous pixels outside the ground that stand
// upright, tall and narrow become trunk objects and are labelled trunk (2)
// between their two edges (algo/trunk_detector.h).
struct TrunkParams {
    bool enabled = true;
    double minHeightM = 1.5;              // visible upright extent that makes a trunk, metres
    double maxRangeM = 15.0;              // trunks are searched up to this camera depth, metres
    double minDiameterM = 0.08;           // narrower regions are not trunks, metres
    double maxDiameterM = 1.6;            // wider regions are not trunks, metres
    double maxTiltDeg = 25.0;             // lean of the axis from vertical, degrees
    double joinStepFraction = 0.08;       // neighbours join a region within this |delta d| / d
    double fillToleranceFraction = 0.05;  // labelling: |delta d| / d beyond the trunk's relief
    bool refineEdges = true;              // move the edges to the strongest intensity step nearby
    // An edge where matching stops (the left band at the trunk's disparity,
    // the right side) moves to a silhouette seen beyond it by intensity, or
    // to the image side.
    bool openToImageSides = true;
    // Tracking: a trunk found before and missed where detection fails (cut
    // by the image side, or close) is carried by prediction for at most this
    // many frames in a row; 0 = no tracking, frames.
    int maxCarriedFrames = 12;

    bool operator==(const TrunkParams&) const = default;
};

// Water: the thesis's four cues (polarization brightness difference at
// corresponding pixels, invalid disparity on ground, low texture, sky
// reflection colour) below the horizon, fused into a per-pixel evidence
// score with a confidence, persistence across frames and grouped into
// bodies (algo/water.h).
struct WaterParams {
    bool enabled = true;
    // Reference/(G * polarized) brightness ratio that on its own marks water
    // (G: the per-frame gain ratio estimated on dry ground). Fresnel: water
    // seen at 55-80 deg incidence gives Rs/Rp of 3-80 on the reflected part.
    double minPolarizationRatio = 1.08;
    double maxTextureStdDev = 4.0;  // grey levels: local std of the polarized image below which a
                                    // patch counts as smooth (thesis: 3x3 variance cue)
    double persistenceAlpha = 0.5;  // weight of the previous frame's evidence, [0, 1)
    int minBodyPixels = 150;        // a water component smaller than this is dropped, px
    double maxRangeM = 12.0;        // water is searched up to this forward distance, metres
    double fillGapM = 0.5;          // column fill: bridge non-water gaps up to this long on the
                                    // ground between two water pixels of a column, metres
    double minReflectionDepthM = 0.2;  // a disparity this far below the ground plane is a mirror
                                       // image (reflection cue), metres
    int windowPx = 5;                  // odd box for brightness means and texture, px

    bool operator==(const WaterParams&) const = default;
};

struct GridParams {
    double xMinM = 0.0;  // forward, vehicle frame
    double xMaxM = 20.0;
    double yMinM = -10.0;  // left positive
    double yMaxM = 10.0;
    double cellM = 0.1;
    int minObstaclePixels = 3;  // obstacle wins a cell over ground from this many pixels
    // Obstacle cell groups whose larger horizontal extent is below this are
    // specks, not hazards: left out of the ObstacleList, cells unknown, metres.
    double minObstacleSizeM = 0.25;
    double fillGapM = 1.0;  // fill ground between vertically adjacent ground pixels up to this far
                            // apart, m; 0 = off

    bool operator==(const GridParams&) const = default;
};

struct PipelineConfig {
    CameraModel camera;
    StereoCalibration calibration;  // empty: input already rectified
    bool referenceIsLeft = true;    // side with the 0 deg polarizer
    DisparityParams disparity;
    GroundParams ground;
    TrunkParams trunk;
    WaterParams water;
    GridParams grid;
};

// The pipeline's own stages, the kAlgo rows of the one stage table
// (canopy/common/stages.h), in order: names and indexes are the table's.
inline constexpr auto kPipelineStages = stagesOf<StageKind::kAlgo>();

// Per-frame ground estimate.
struct GroundEstimate {
    bool valid = false;
    double vdispSlope = 0.0;      // m in v = m*d + c (rows per px of disparity)
    double vdispIntercept = 0.0;  // c, rows: the horizon row
    double cameraHeightM = 0.0;
    double cameraPitchDeg = 0.0;  // negative = looking down
    int horizonRow = 0;
    int inlierCount = 0;
};

// A tree trunk found in one frame (image and vehicle frame, see
// ground_geometry.h for the frames). Bearing: angle from the x axis towards
// +y (left), degrees.
struct TrunkObject {
    int uMinPx = 0;  // image column span, inclusive, of the part inside the image
    int uMaxPx = 0;
    int vTopPx = 0;  // image row span, inclusive
    int vBottomPx = 0;
    double rangeM = 0.0;       // horizontal distance from the camera to the trunk axis
    double depthM = 0.0;       // camera depth f*B/d of the visible surface (canopy-eval scores it)
    double rangeSigmaM = 0.0;  // 1-sigma of rangeM from the disparity spread
    double bearingDeg = 0.0;
    double xM = 0.0;  // vehicle frame position of the axis at ground level
    double yM = 0.0;
    double diameterM = 0.0;
    double tiltDeg = 0.0;     // lean of the axis in the image from vertical; > 0: top leans left
    double confidence = 0.0;  // [0, 1]
};

// A water body: one connected water region of the label image.
struct WaterBody {
    int uMinPx = 0;  // image bounding box, inclusive
    int uMaxPx = 0;
    int vMinPx = 0;
    int vMaxPx = 0;
    int pixelCount = 0;
    double nearestRangeM = 0.0;  // forward distance of the nearest edge, metres
    double areaM2 = 0.0;         // ground-plane area of the outline
    double confidence = 0.0;     // [0, 1], mean pixel confidence
    int outlineCount = 0;        // vertices used in outlineXM/YM (convex hull on the ground)
    std::array<float, kMaxWaterOutline> outlineXM{};
    std::array<float, kMaxWaterOutline> outlineYM{};
};

// A group of obstacle cells (class obstacle) of the map: one 4-connected
// component of the grid (algo/obstacle_clusterer.h). Vehicle frame; float,
// the precision the wire publishes.
struct ObstacleGroup {
    float xM = 0.0f;  // centroid of the cell centres
    float yM = 0.0f;
    float minXM = 0.0f;  // outer cell edges
    float maxXM = 0.0f;
    float minYM = 0.0f;
    float maxYM = 0.0f;
    float maxHeightM = 0.0f;  // highest point of its cells above the ground
    uint32_t cellCount = 0;
};

// This frame's obstacle groups, in grid scan order (nearest row first).
struct ObstacleGroups {
    std::array<ObstacleGroup, kMaxObstacles> groups{};  // first count used
    int count = 0;
    uint32_t dropped = 0;  // groups beyond kMaxObstacles, only counted
    uint32_t specks = 0;   // groups under GridParams::minObstacleSizeM: no hazards, not listed
};

// Everything process() writes for one frame. Sized once by prepareResult().
struct FrameResult {
    cv::Mat labels;       // CV_8UC1, ClassId per pixel of the left image
    cv::Mat confidence;   // CV_8UC1, 0-255 per pixel
    cv::Mat disparityPx;  // CV_32FC1, left image, <= 0 = invalid
    TerrainGrid grid;     // vehicle-frame map
    GroundEstimate ground;
    std::array<TrunkObject, kMaxTrunks> trunks{};  // first trunkCount used, nearest first
    int trunkCount = 0;
    std::array<WaterBody, kMaxWaterBodies>
        waterBodies{};  // first waterBodyCount used, nearest first
    int waterBodyCount = 0;
    ObstacleGroups obstacles;       // obstacle cell groups of `grid`
    double polarizationGain = 1.0;  // estimated reference/polarized gain ratio G this frame
    // Wall time of each kPipelineStages stage this frame, by stageIndex();
    // the other stages' entries stay 0 (the daemon measures those).
    StageTimes stageNs{};
};

class Pipeline {
  public:
    // Validates the config and allocates every workspace. Errors name the param.
    static Result<std::unique_ptr<Pipeline>> create(const PipelineConfig& config);
    virtual ~Pipeline() = default;

    // Sizes a result slot for this configuration (start-up).
    virtual void prepareResult(FrameResult& result) const = 0;

    // Processes one stereo pair (CV_8UC3 BGR, camera size). Real-time: no
    // allocation after warm-up, no exceptions, no logging.
    virtual FrameStatus process(const cv::Mat& leftBgr, const cv::Mat& rightBgr,
                                FrameResult& result) = 0;

    virtual const PipelineConfig& config() const = 0;
};

}  // namespace canopy::algo
