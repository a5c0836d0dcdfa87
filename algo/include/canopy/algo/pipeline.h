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

#include "canopy/algo/terrain_grid.h"
#include "canopy/common/result.h"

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

enum class DisparityAlgorithm { kBlockMatching, kSgbm, kSgbm3Way };

struct DisparityParams {
    DisparityAlgorithm algorithm = DisparityAlgorithm::kBlockMatching;
    int numDisparities = 64;      // px, multiple of 16
    int blockSizePx = 11;         // odd
    int textureThreshold = 10;    // BM: minimum summed texture in the block
    int uniquenessRatioPct = 10;  // best match must beat the 2nd by this %
    int lrMaxDiffPx = 1;          // left-right consistency tolerance; <0 disables
    int speckleWindowPx = 100;    // speckle filter region size; 0 disables
    int speckleRangePx = 2;
};

struct GroundParams {
    double maxHeightAboveGroundM = 0.15;  // ground tolerance, metres above the fitted plane
    double maxObstacleHeightM = 2.5;      // above this (canopy, sky) a pixel stays unknown, metres
    double maxSlopeDeviation = 0.35;      // allowed |m - m_prior| / m_prior of the V-disparity line
    int ransacIterations = 200;
    double ransacInlierPx = 1.5;  // V-disparity inlier band: px of disparity from the line, per row
    uint32_t ransacSeed = 12345;  // fixed seed: deterministic output
    int minGroundPoints = 200;
    int minInlierDisparities = 8;  // the ground line must be supported at this many disparity bins
    double smoothingAlpha = 0.0;   // weight of the previous frame's line, [0, 1); 0 = per-frame fit
};

// Trunks: obstacle pixels whose U-disparity column (of obstacle pixels)
// holds an upright structure at least minHeightM tall become trunk (2).
struct TrunkParams {
    bool enabled = true;
    double minHeightM = 1.5;  // visible upright extent that makes a trunk, metres
};

struct GridParams {
    double xMinM = 0.0;  // forward, vehicle frame
    double xMaxM = 20.0;
    double yMinM = -10.0;  // left positive
    double yMaxM = 10.0;
    double cellM = 0.1;
    int minObstaclePixels = 3;  // obstacle wins a cell over ground from this many pixels
    double fillGapM = 1.0;  // fill ground between vertically adjacent ground pixels up to this far
                            // apart, m; 0 = off
};

struct PipelineConfig {
    CameraModel camera;
    StereoCalibration calibration;  // empty: input already rectified
    bool referenceIsLeft = true;    // side with the 0 deg polarizer
    DisparityParams disparity;
    GroundParams ground;
    TrunkParams trunk;
    GridParams grid;
    // Test-only: busy-waits this long inside the ground stage of every frame
    // to simulate a stalled stage (integration tests of the watchdog).
    int64_t testStallNs = 0;
};

enum class Stage : uint8_t { kRectify, kDisparity, kVDisparity, kGround, kLabels, kMap, kCount };
inline constexpr int kStageCount = static_cast<int>(Stage::kCount);
const char* stageName(Stage stage);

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

// Everything process() writes for one frame. Sized once by prepareResult().
struct FrameResult {
    cv::Mat labels;       // CV_8UC1, ClassId per pixel of the left image
    cv::Mat confidence;   // CV_8UC1, 0-255 per pixel
    cv::Mat disparityPx;  // CV_32FC1, left image, <= 0 = invalid
    TerrainGrid grid;     // vehicle-frame map
    GroundEstimate ground;
    std::array<int64_t, kStageCount> stageNs{};  // wall time of each stage this frame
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
