// Readers of the generator's ground truth beside a sequence
// (shared/spec/sequence-format.md): scene.json's object lists and
// poses.txt's left-camera poses, in the world frame (ROS odom: x forward,
// y left at frame 0, z up, origin on the ground below the camera at frame 0).
//
// Offline code: allocates freely, never throws; every error names the file
// and the line or the JSON field.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/common/result.h"

namespace canopy::eval {

inline constexpr const char* kSceneJsonName = "scene.json";
inline constexpr const char* kPosesTxtName = "poses.txt";
inline constexpr const char* kSceneFormat = "terrain-scene/1";

// A standing trunk: axis foot at (x, y), leaning tiltDeg from vertical towards
// the world azimuth tiltDirDeg (from +x towards +y). The foot's height is not
// in the spec: baseZM is the optional "z" field, 0 when absent (the scorer
// searches the axis below it, see scene_objects.h).
struct SceneTrunk {
    double xM = 0.0;
    double yM = 0.0;
    double baseZM = 0.0;
    double diameterM = 0.0;
    double heightM = 0.0;
    double tiltDeg = 0.0;
    double tiltDirDeg = 0.0;
};

// An obstacle's box: base centre (x, y, z), extents along its own axes after a
// yaw of yawDeg about z. A negative obstacle (ditch) has z at its bottom and
// sizeZM its depth.
struct SceneObstacle {
    std::string kind;
    double xM = 0.0;
    double yM = 0.0;
    double zM = 0.0;
    double sizeXM = 0.0;
    double sizeYM = 0.0;
    double sizeZM = 0.0;
    double yawDeg = 0.0;

    // True for the kinds that are a drop below the ground (kNegativeKinds).
    bool isNegative() const;
};

// Obstacle kinds that are holes, not things (their box lies below the ground).
inline constexpr const char* kNegativeKinds[] = {"ditch", "drop-off", "dropoff",    "drop_off",
                                                 "bank",  "hole",     "stream-bank"};

struct Scene {
    std::vector<SceneTrunk> trunks;
    std::vector<SceneObstacle> obstacles;
};

// Reads and checks scene.json: "format" must be kSceneFormat; "trunks" and
// "obstacles" arrays with every spec field a finite number (kind a string),
// sizes and diameters > 0, heights >= 0.
Result<Scene> readScene(const std::filesystem::path& path);

// The left camera's pose: world point = rotation * camera point + centreM,
// camera axes OpenCV optical (x right, y down, z forward).
struct CameraPose {
    cv::Matx33d rotation = cv::Matx33d::eye();
    cv::Vec3d centreM;

    cv::Vec3d toCamera(const cv::Vec3d& worldM) const { return rotation.t() * (worldM - centreM); }
    cv::Vec3d toWorld(const cv::Vec3d& cameraM) const { return rotation * cameraM + centreM; }
};

// Rotation of the unit quaternion (x, y, z, w) (normalised first).
cv::Matx33d rotationOfQuaternion(double qx, double qy, double qz, double qw);

// Reads poses.txt, "<frame> x y z qx qy qz qw" a line, frames 0, 1, ... in
// order; exactly `frameCount` lines (blank lines are skipped). A quaternion
// whose norm is off 1 by more than kQuaternionNormTolerance is an error.
inline constexpr double kQuaternionNormTolerance = 1e-3;
Result<std::vector<CameraPose>> readPoses(const std::filesystem::path& path, int frameCount);

}  // namespace canopy::eval
