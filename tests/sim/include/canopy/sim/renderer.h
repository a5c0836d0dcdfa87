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

    CameraPose cameraPose(int frameIndex) const;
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
