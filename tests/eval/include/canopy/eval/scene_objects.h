// Object scoring from the generator's exact object lists (scene.json) and
// camera poses (poses.txt): true trunks projected into each frame for the
// trunk matcher, and obstacle objects found or missed by the result labels.
// Rules and constants are documented in tests/eval/README.md.
//
// Offline code: allocates freely, never throws.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/eval/label_metrics.h"
#include "canopy/eval/scene.h"
#include "canopy/eval/trunk_objects.h"

namespace canopy::eval {

// Rectified left camera of a sequence (sequence.yaml).
struct PinholeCamera {
    double focalPx = 0.0;
    double cxPx = 0.0;
    double cyPx = 0.0;
    int widthPx = 0;
    int heightPx = 0;
    double baselineM = 0.0;

    // Image point of a camera-frame point (Z > 0).
    cv::Point2d project(const cv::Vec3d& cameraM) const;
    // Camera-frame point of pixel (u, v) at disparity d > 0.
    cv::Vec3d backProject(double uPx, double vPx, double disparityPx) const;
};

// Truth trunks in one frame, as the trunk matcher takes them. Each scene trunk
// whose axis enters the image gives one object; its axis is sampled from
// kAxisSearchBelowM under its foot to its top (the foot's height on sloped
// ground is not in scene.json). A sample is seen when, in its image row, the
// truth labels hold trunk pixels within the axis +- radius whose truth depth
// lies within [Z_axis - radius - tol, Z_axis + tol] (tol =
// kSurfaceDepthFraction * Z_axis + kSurfaceDepthM). Span = the seen samples'
// columns +- radius; depth = median truth depth of those pixels (the visible
// surface, as trunks.csv's depth_m); diameter = the scene diameter (exact).
// A trunk with fewer than `minVisiblePixels` such pixels is hidden: kept for
// matching (a detection of it is no false trunk) but not scored.
inline constexpr double kAxisSearchBelowM = 3.0;  // 20 % slope over 15 m
inline constexpr double kAxisStepM = 0.02;
inline constexpr double kSurfaceDepthFraction = 0.05;
inline constexpr double kSurfaceDepthM = 0.05;
inline constexpr double kNearPlaneM = 0.1;
std::vector<TrunkObject> truthTrunksInFrame(const std::vector<SceneTrunk>& trunks,
                                            const CameraPose& pose, const PinholeCamera& camera,
                                            const cv::Mat& truthLabels,
                                            const cv::Mat& truthDisparityPx, int minVisiblePixels);

// Obstacle object rule. An obstacle's visible truth pixels in a frame are the
// truth-obstacle (class 4) pixels whose back-projected truth point lies in its
// box grown by kBoxMarginM. It is in view when it has at least
// kMinVisiblePixels of them; its range is the nearest of their camera depths.
// It is found when at least kFoundShare of them are labelled trunk or obstacle.
// Each (frame, obstacle) in view is one instance.
struct ObstacleRule {
    double boxMarginM = 0.05;
    int minVisiblePixels = 30;
    double foundShare = 0.5;
    double minHeightM = 0.3;         // positive obstacles scored: size_z_m >= this
    double minNegativeDepthM = 0.3;  // negative ones: size_z_m >= this ...
    double minNegativeWidthM = 0.5;  // ... and min(size_x_m, size_y_m) >= this
    std::vector<double> rangesM = {5.0, 7.0};
    std::vector<double> negativeRangesM = {5.0};
};

// One obstacle seen in one frame.
struct ObstacleSighting {
    int obstacleIndex = 0;  // in scene.obstacles
    int visiblePixels = 0;
    int hazardPixels = 0;  // of those, labelled trunk or obstacle
    double rangeM = 0.0;   // nearest visible camera depth
};

// Sightings of every obstacle in one frame (those with >= 1 visible pixel).
std::vector<ObstacleSighting> sightObstacles(const std::vector<SceneObstacle>& obstacles,
                                             const CameraPose& pose, const PinholeCamera& camera,
                                             const cv::Mat& truthLabels,
                                             const cv::Mat& truthDisparityPx,
                                             const cv::Mat& resultLabels, double boxMarginM);

struct ObstacleMiss {
    std::string sequence;
    int frame = 0;
    int obstacleIndex = 0;
    SceneObstacle obstacle;
    double rangeM = 0.0;
    int visiblePixels = 0;
    double hazardShare = 0.0;
};

struct ObjectRecall {
    double maxRangeM = 0.0;
    int64_t instances = 0;
    int64_t found = 0;
    double recall() const;  // NaN without instances
};

class ObstacleScorer {
  public:
    explicit ObstacleScorer(ObstacleRule rule = {});

    void addFrame(const std::string& sequence, int frame,
                  const std::vector<SceneObstacle>& obstacles,
                  const std::vector<ObstacleSighting>& sightings);

    const ObstacleRule& rule() const { return rule_; }
    const std::vector<ObjectRecall>& positive() const { return positive_; }
    const std::vector<ObjectRecall>& negative() const { return negative_; }
    // Misses within the largest range of their group.
    const std::vector<ObstacleMiss>& misses() const { return misses_; }
    int frames() const { return frames_; }

  private:
    bool scoredPositive(const SceneObstacle& obstacle) const;
    bool scoredNegative(const SceneObstacle& obstacle) const;

    ObstacleRule rule_;
    std::vector<ObjectRecall> positive_;
    std::vector<ObjectRecall> negative_;
    std::vector<ObstacleMiss> misses_;
    int frames_ = 0;
};

}  // namespace canopy::eval
