// Synthetic scenes for algo tests and canopy-bench: flat ground seen by a
// pitched stereo camera, with an optional box obstacle. Gives both the
// analytic left disparity and a rendered textured BGR pair of the same
// scene, plus random-dot pairs with a known constant shift.
//
// Test/bench code only (allocates freely).
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

#include "canopy/algo/pipeline.h"

namespace canopy::test {

// Axis-aligned box on the ground, vehicle frame (x forward, y left), metres.
struct BoxObstacle {
    double xNearM = 6.0;  // front face
    double depthM = 0.5;  // along x
    double yMinM = -0.5;
    double yMaxM = 0.5;
    double heightM = 0.8;
};

struct SceneSpec {
    algo::CameraModel camera;  // intrinsics + baseline; mount* = priors
    double trueHeightM = 1.3;  // actual camera height of the scene
    double truePitchDeg = -15.0;
    bool hasBox = true;
    BoxObstacle box;
    // Optional tall narrow box standing in for a tree trunk.
    bool hasTrunk = false;
    BoxObstacle trunk{8.0, 0.4, 1.8, 2.2, 4.0};
};

// Camera model at a reduced size (same field of view as 640x480, f = 500).
algo::CameraModel scaledCamera(int widthPx, int heightPx);

// What a left pixel sees: the ray parameter zc (camera-frame depth, m;
// <= 0 = sky) and whether it hit the box.
struct RayHit {
    double depthM = 0.0;
    bool onBox = false;
    bool onTrunk = false;
    double texU = 0.0;  // surface coordinates for texturing, metres
    double texV = 0.0;
};

// cameraOffsetXM: 0 for the left camera, +baseline for the right.
RayHit traceRay(const SceneSpec& scene, double uPx, double vPx, double cameraOffsetXM);

// CV_32FC1 analytic left disparity, -1 where the ray sees sky.
cv::Mat analyticDisparity(const SceneSpec& scene);

// CV_8UC1 ground truth of the analytic scene: 1 ground, 4 box, 2 trunk, 0 sky.
cv::Mat analyticLabels(const SceneSpec& scene);

// Textured BGR pair (value-noise texture fixed to the surfaces, 2x2
// supersampled), deterministic for a given seed. rightGain scales the right
// image brightness (the 90 deg polarizer side is darker).
void renderStereoPair(const SceneSpec& scene, uint32_t seed, cv::Mat& leftBgr, cv::Mat& rightBgr,
                      double rightGain = 1.0);

// Smoothed random-dot CV_8UC1 pair; right(x) = left(x + shiftPx), so the
// true left disparity is shiftPx everywhere.
void randomDotPair(cv::Size sizePx, int shiftPx, uint32_t seed, cv::Mat& leftGray,
                   cv::Mat& rightGray);

}  // namespace canopy::test
