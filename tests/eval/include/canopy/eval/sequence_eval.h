// Scores canopy-replay output folders against ground-truth sequences
// (terrain-sequence/1): labels per class and range bin, trunks as objects,
// disparity bad-pixel rates. Aggregates over any number of pairs.
//
// Result folder layout (written by canopy-replay):
//   OUT/labels/NNNNNN.png     8-bit class ids (required, one per truth frame)
//   OUT/disparity/NNNNNN.png  16-bit KITTI disparity (optional)
//   OUT/trunks.csv            trunk detections (optional; else class-2 components)
// A truth sequence with scene.json (and then poses.txt) is scored against its
// exact object lists: trunks projected per frame, obstacle objects.
// Offline code: never throws; errors name the path.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "canopy/common/result.h"
#include "canopy/eval/disparity_metrics.h"
#include "canopy/eval/label_metrics.h"
#include "canopy/eval/scene_objects.h"
#include "canopy/eval/trunk_objects.h"

namespace canopy::eval {

inline constexpr double kDefaultMaxRangeM = 10.0;
inline constexpr const char* kTrunksCsvName = "trunks.csv";

struct EvalConfig {
    double maxRangeM = kDefaultMaxRangeM;  // --max-range: extra summary + trunk/disparity limit
    TrunkMatchConfig trunks;               // its maxRangeM is overwritten by maxRangeM
    ObstacleRule obstacles;                // obstacle objects (truth with scene.json only)
};

// What one truth/result pair contributed.
struct PairSummary {
    std::string truthDir;
    std::string resultDir;
    int frames = 0;
    bool hasResultDisparity = false;
    bool trunksFromCsv = false;
    // Truth objects from scene.json + poses.txt (else trunks from GT label
    // components, and no obstacle objects).
    bool objectsFromScene = false;
};

class SequenceEvaluator {
  public:
    explicit SequenceEvaluator(EvalConfig config = {});

    // Scores every frame of one pair. On error nothing of this pair is kept
    // half-way meaningful: treat the evaluator as failed.
    // `onFrameScored(done, frameCount)` runs after each frame (the caller's
    // thread; canopy-eval draws its progress line from it).
    using FramesScored = std::function<void(int framesScored, int frameCount)>;
    Status addSequence(const std::filesystem::path& truthDir,
                       const std::filesystem::path& resultDir,
                       const FramesScored& onFrameScored = {});

    const EvalConfig& config() const { return config_; }
    const LabelScorer& labels() const { return labels_; }
    const TrunkScorer& trunks() const { return trunks_; }
    const ObstacleScorer& obstacles() const { return obstacles_; }
    // True when at least one pair had scene.json truth.
    bool hasSceneObjects() const;
    const DisparityCounts& disparityAll() const { return disparityAll_; }
    const DisparityCounts& disparityWithinRange() const { return disparityWithinRange_; }
    const std::vector<PairSummary>& pairs() const { return pairs_; }
    // True when at least one pair had a result disparity folder.
    bool hasDisparity() const;

  private:
    struct PairInputs;
    Status scoreFrame(const PairInputs& inputs, int frameIndex);

    EvalConfig config_;
    LabelScorer labels_;
    TrunkScorer trunks_;
    ObstacleScorer obstacles_;
    DisparityCounts disparityAll_;
    DisparityCounts disparityWithinRange_;
    std::vector<PairSummary> pairs_;
};

}  // namespace canopy::eval
