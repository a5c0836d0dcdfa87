// In-process polarized-stereo renderer with exact ground truth.
//
// Renders a rectified pinhole stereo pair of a procedural forest scene by
// ray casting every pixel of both views against the same world, plus the
// left view's class labels and disparity (f*B/Z from the ray hit). Output is
// a pure function of (config, preset, frame index): bit-exact for any thread
// count and call order. Offline/test tool: render() may run on any one
// thread at a time per Renderer.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/common/result.h"
#include "canopy/drivers/sequence.h"
#include "canopy/sim/sim_config.h"

namespace canopy::sim {

struct RenderedFrame {
    int frameIndex = 0;
    int64_t captureUs = 0;  // frameIndex / fps, microseconds
    cv::Mat left;           // CV_8UC3 BGR
    cv::Mat right;          // CV_8UC3 BGR
    cv::Mat labels;         // CV_8UC1 class ids (canopy::ClassId), left view
    cv::Mat disparityPx;    // CV_32FC1, left view, 0 = none
};

// Left-camera pose in the world (x forward, y left, z up; metres). Camera
// axes follow OpenCV: x right, y down, z along the optical axis.
struct CameraPose {
    double positionM[3] = {0.0, 0.0, 0.0};
    double xAxis[3] = {0.0, -1.0, 0.0};
    double yAxis[3] = {0.0, 0.0, -1.0};
    double zAxis[3] = {1.0, 0.0, 0.0};
};

// Ground-truth objects in the sequence's world frame (sequence-format.md:
// ROS odom, x forward and y left at frame 0, z up, origin on the ground
// below the left camera at frame 0), the scene.json "trunks" and
// "obstacles" fields. Field meanings: tests/sim/README.md.
struct TrunkTruth {
    double xM = 0.0;  // where the axis meets the ground
    double yM = 0.0;
    double zM = 0.0;
    double diameterM = 0.0;
    double heightM = 0.0;     // along the axis, from the ground to the top
    double tiltDeg = 0.0;     // axis from vertical
    double tiltDirDeg = 0.0;  // azimuth of the lean, from +x towards +y
};

struct ObstacleTruth {
    std::string kind;  // rock, bush, fern, log, ditch, drop-off
    double xM = 0.0;   // base centre
    double yM = 0.0;
    double zM = 0.0;      // height of the base centre (ditch: its bottom, negative)
    double sizeXM = 0.0;  // extent along the object's own x axis (yawed by yawDeg)
    double sizeYM = 0.0;
    double sizeZM = 0.0;  // height above its base (ditch: depth)
    double yawDeg = 0.0;  // object x axis from world +x towards +y
};

// One drawn scene parameter (scene.json "drawn").
struct DrawnValue {
    std::string name;
    double value = 0.0;
};

struct SceneTruth {
    double originM[3] = {0.0, 0.0, 0.0};  // the world frame's origin in the renderer's frame
    std::vector<TrunkTruth> trunks;
    std::vector<ObstacleTruth> obstacles;
    std::vector<DrawnValue> drawn;  // per-sequence draws beyond the preset's fields
};

// poses.txt line: left optical centre and orientation (camera axes OpenCV
// optical) in the sequence's world frame.
struct SequencePose {
    double positionM[3] = {0.0, 0.0, 0.0};
    double quaternion[4] = {0.0, 0.0, 0.0, 1.0};  // qx qy qz qw, camera -> world
};

class Renderer {
  public:
    // Validates the config and builds the world of `config.preset`.
    static Result<Renderer> create(const SimConfig& config);
    // Same with a caller-made scene (config.preset is ignored).
    static Result<Renderer> create(const SimConfig& config, const ScenePreset& scene);

    Renderer(Renderer&&) noexcept;
    Renderer& operator=(Renderer&&) noexcept;
    ~Renderer();

    // Renders frame `frameIndex` (>= 0) into `out`; buffers are allocated on
    // the first call and reused after.
    void render(int frameIndex, RenderedFrame& out);

    // sequence.yaml contents for a sequence of `frameCount` frames.
    drivers::SequenceInfo sequenceInfo(int frameCount) const;

    // Left-camera pose in the renderer's own frame (the world.h frame).
    CameraPose cameraPose(int frameIndex) const;
    // The same pose in the sequence's world frame (poses.txt).
    SequencePose sequencePose(int frameIndex) const;
    // Objects a sequence of `frameCount` frames can see (within the label
    // range of any of its poses), in the sequence's world frame.
    SceneTruth sceneTruth(int frameCount) const;
    // Right/left sensor gain ratio at this frame (1 when mismatch is off).
    double rightGain(int frameIndex) const;
    const SimConfig& config() const;
    const ScenePreset& scene() const;

  private:
    struct Impl;
    explicit Renderer(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace canopy::sim
