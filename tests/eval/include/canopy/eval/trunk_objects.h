// Trunk scoring as objects for canopy-eval: ground-truth trunks are connected
// components of GT class 2; detections come from canopy-replay's trunks.csv or
// from components of the result's class-2 pixels. Matching is by column-span
// overlap plus range agreement. Definitions in tests/eval/README.md.
//
// Offline code: allocates freely, never throws.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/common/result.h"
#include "canopy/eval/label_metrics.h"

namespace canopy::eval {

// A trunk seen in one frame. Depth and diameter are NaN when unknown.
struct TrunkObject {
    int uMinPx = 0;       // leftmost image column (inclusive)
    int uMaxPx = 0;       // rightmost image column (inclusive)
    double depthM = 0.0;  // camera depth Z = f*B/d of the visible surface (not the axis range)
    double diameterM = 0.0;
    double confidence = 1.0;
    int pixelCount = 0;  // component size; 0 for trunks.csv detections
    // Truth only: false for a trunk in view but hidden (scene.json truth with
    // too few visible pixels). It takes part in matching, so a detection of it
    // is no false trunk, but is itself neither counted nor missed.
    bool scored = true;
    // Truth only: the width seen in the image (m) when diameterM is the exact
    // one (scene.json); the narrow split uses it. NaN: diameterM is the seen width.
    double seenWidthM = std::numeric_limits<double>::quiet_NaN();
};

struct TrunkMatchConfig {
    // Components smaller than this (pixels) are dropped as noise, GT and result alike.
    int minComponentPixels = 30;
    // A detection matches a GT trunk when the IoU of their column spans is at least this...
    double minColumnIou = 0.3;
    // ...and |Z_det - Z_gt| <= this fraction of Z_gt (skipped when Z_det is unknown).
    double rangeToleranceFraction = 0.2;
    // Only objects with Z < maxRangeM are scored (a detection of unknown range counts).
    double maxRangeM = 10.0;
    // GT trunks seen narrower than this (their visible diameter: a sliver
    // beside a nearer trunk or at the image side) are also counted apart, so
    // that recall can be read without them. They stay in `recall`.
    double narrowDiameterM = 0.08;
};

// Depth-aware connected components of `labels == classId` with at least
// `minPixels` pixels: 8-neighbours join unless both have disparity and it
// jumps by more than 5 % + 0.5 px (trunks overlapping in the image at
// different depths are separate objects). Range: median disparity of the component's pixels with
// disparity > 0 -> Z = f*B/d; diameter: median pixel count per row of the
// component * Z / f. Both NaN without any valid disparity. `disparityPx` may be
// empty (range and diameter then NaN).
std::vector<TrunkObject> extractObjects(const cv::Mat& labels, const cv::Mat& disparityPx,
                                        const StereoGeometry& geometry, int minPixels,
                                        ClassId classId = ClassId::kTrunk);

// Column-span IoU of two objects (spans inclusive).
double columnIou(const TrunkObject& a, const TrunkObject& b);

// Per-frame detections from a trunks.csv (columns by header name:
// frame,u_min,u_max,depth_m,range_m,bearing_deg,diameter_m,confidence; depth_m
// and diameter_m may be empty or "nan"). depth_m is what is scored; range_m
// (the axis) is not read, and a file with range_m but no depth_m (the
// layout before depth_m existed, whose range_m held the depth) is refused
// rather than guessed. Errors name the file and line.
using TrunkDetections = std::map<int, std::vector<TrunkObject>>;
Result<TrunkDetections> readTrunksCsv(const std::filesystem::path& path);

// Totals over frames.
struct TrunkCounts {
    int64_t truthObjects = 0;        // GT trunks within range
    int64_t matchedTruth = 0;        // of those, matched by a detection
    int64_t narrowTruth = 0;         // of truthObjects, seen narrower than narrowDiameterM
    int64_t narrowMatchedTruth = 0;  // of those, matched
    int64_t detections = 0;          // detections within range (or of unknown range)
    int64_t matchedDetections = 0;   // of those, matched to any GT trunk
    int frames = 0;
    std::vector<double> diameterRelErrors;  // |D_det - D_gt| / D_gt per matched pair

    int64_t falseTrunks() const { return detections - matchedDetections; }
};

struct TrunkRates {
    double recall = 0.0;               // matchedTruth / truthObjects
    double recallWithoutNarrow = 0.0;  // the same over GT trunks not seen narrow
    double precision = 0.0;            // matchedDetections / detections
    double falseTrunksPerFrame = 0.0;
    double medianDiameterRelError = 0.0;  // NaN when no diameters on both sides
};

TrunkRates ratesOf(const TrunkCounts& counts);

class TrunkScorer {
  public:
    explicit TrunkScorer(TrunkMatchConfig config = {}) : config_(config) {}

    // Greedy one-to-one matching by descending column IoU over all GT and
    // detected objects, then counting only those within range.
    void addFrame(const std::vector<TrunkObject>& truth, const std::vector<TrunkObject>& detected);

    const TrunkCounts& counts() const { return counts_; }
    const TrunkMatchConfig& config() const { return config_; }

  private:
    bool compatible(const TrunkObject& truth, const TrunkObject& detected) const;
    bool inRange(const TrunkObject& object) const;

    TrunkMatchConfig config_;
    TrunkCounts counts_;
};

}  // namespace canopy::eval
