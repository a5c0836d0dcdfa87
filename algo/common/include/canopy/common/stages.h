// The stages of the frame path, defined once: each stage's name, its index
// (the wire's Health.stages / DeadlineMiss.stage_us order, the deadline
// report's and canopy-report's order) and its kind (who measures it).
// algo::Pipeline times the kAlgo stages, the daemon's engine the others;
// dds_idl/canopy.idl's STAGE_COUNT is checked against kStageCount.
// Header-only, any thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace canopy {

// The stages in wire order. The value is the index everywhere.
enum class Stage : uint8_t {
    kCapture,
    kQueueWait,
    kRectify,
    kDisparity,
    kVDisparity,
    kGround,
    kLabels,
    kTrunks,
    kWater,
    kFill,
    kMap,
    kObstacles,
    kPublishWait,
    kPublish,
    kEndToEnd,
    kCount
};
inline constexpr int kStageCount = static_cast<int>(Stage::kCount);

// Which part of the frame path a stage's time belongs to.
enum class StageKind : uint8_t {
    kSource,   // camera to perception: exposure, transfer, queueing (the engine measures)
    kAlgo,     // inside algo::Pipeline::process() (the pipeline measures)
    kPublish,  // the publish thread (the engine measures)
    kWhole,    // end_to_end: the whole path, not a part of it
};

struct StageInfo {
    Stage stage;
    const char* name;  // on the wire (at most 15 characters), in reports and CSV headers
    StageKind kind;
};

inline constexpr std::array<StageInfo, kStageCount> kStages = {{
    {Stage::kCapture, "capture", StageKind::kSource},       // exposure end -> queued for perception
    {Stage::kQueueWait, "queue_wait", StageKind::kSource},  // queued -> perception started on it
    {Stage::kRectify, "rectify", StageKind::kAlgo},
    {Stage::kDisparity, "disparity", StageKind::kAlgo},
    {Stage::kVDisparity, "vdisparity", StageKind::kAlgo},
    {Stage::kGround, "ground", StageKind::kAlgo},
    {Stage::kLabels, "labels", StageKind::kAlgo},        // per-pixel ground / obstacle labels
    {Stage::kTrunks, "trunks", StageKind::kAlgo},        // TrunkDetector
    {Stage::kWater, "water", StageKind::kAlgo},          // WaterDetector
    {Stage::kFill, "fill", StageKind::kAlgo},            // GroundFiller
    {Stage::kMap, "map", StageKind::kAlgo},              // GridMapper
    {Stage::kObstacles, "obstacles", StageKind::kAlgo},  // ObstacleClusterer
    {Stage::kPublishWait, "publish_wait", StageKind::kPublish},  // map done -> publish started
    {Stage::kPublish, "publish", StageKind::kPublish},           // the DDS writes
    {Stage::kEndToEnd, "end_to_end", StageKind::kWhole},         // exposure end -> map written
}};

constexpr size_t stageIndex(Stage stage) {
    return static_cast<size_t>(stage);
}

constexpr const StageInfo& stageInfo(Stage stage) {
    return kStages[stageIndex(stage)];
}

// The stage's name; "unknown" for kCount or a value off the table.
constexpr const char* stageName(Stage stage) {
    return stageIndex(stage) < kStages.size() ? kStages[stageIndex(stage)].name : "unknown";
}

constexpr int stageCountOf(StageKind kind) {
    int n = 0;
    for (const StageInfo& s : kStages) n += s.kind == kind ? 1 : 0;
    return n;
}

// The stages of one kind, in table order (e.g. the pipeline's own stages).
template <StageKind Kind>
constexpr std::array<Stage, stageCountOf(Kind)> stagesOf() {
    std::array<Stage, stageCountOf(Kind)> out{};
    size_t n = 0;
    for (const StageInfo& s : kStages) {
        if (s.kind == Kind) out[n++] = s.stage;
    }
    return out;
}

// One time per stage, indexed by stageIndex(), nanoseconds.
using StageTimes = std::array<int64_t, kStageCount>;

// True if every row of kStages sits at its own stage's index.
constexpr bool stageTableInOrder() {
    for (size_t i = 0; i < kStages.size(); ++i) {
        if (stageIndex(kStages[i].stage) != i) return false;
    }
    return true;
}
static_assert(stageTableInOrder(), "kStages lists every Stage at its own index");

}  // namespace canopy
