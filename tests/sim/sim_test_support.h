// Shared helpers of the canopy-sim tests: small configs and pixel rays.
#pragma once

#include <cmath>

#include "canopy/sim/renderer.h"

namespace canopy::sim::testing {

inline constexpr int kSmallWidthPx = 160;
inline constexpr int kSmallHeightPx = 120;

// Small image, no jitter, no noise, no gain mismatch: geometry is analytic.
inline SimConfig cleanConfig(const char* preset) {
    SimConfig c;
    c.preset = preset;
    c.seed = 3;
    c.widthPx = kSmallWidthPx;
    c.heightPx = kSmallHeightPx;
    c.physics.poseJitter = false;
    c.physics.sensorNoise = false;
    c.physics.gainMismatch = false;
    return c;
}

// Flat, bump-free ground with nothing on it but the trunks placed by the test.
inline ScenePreset bareFlatScene() {
    ScenePreset s;
    s.name = "bare-flat";
    s.ground = GroundKind::kFlat;
    s.bumpAmplitudeM = 0.0;
    s.randomObjects = false;
    return s;
}

struct Ray {
    double d[3];  // unit world direction
};

// World direction of the ray through pixel (u, v) of the left camera.
inline Ray pixelRay(const CameraPose& pose, double focalPx, double cxPx, double cyPx, double u,
                    double v) {
    const double a = (u - cxPx) / focalPx;
    const double b = (v - cyPx) / focalPx;
    Ray r{};
    double n2 = 0.0;
    for (int i = 0; i < 3; ++i) {
        r.d[i] = pose.zAxis[i] + a * pose.xAxis[i] + b * pose.yAxis[i];
        n2 += r.d[i] * r.d[i];
    }
    for (double& x : r.d) x /= std::sqrt(n2);
    return r;
}

// 8-bit gamma-encoded value to linear.
inline double linearize(double value8, double gamma) {
    constexpr double kFullScale = 255.0;
    return std::pow(value8 / kFullScale, gamma);
}

}  // namespace canopy::sim::testing
