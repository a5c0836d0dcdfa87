// Plain data the daemon's threads exchange about frames and health: the map
// header, counters, deadline shares and deadline-miss events. The stages
// (canopy/common/stages.h) and the health sample (canopy/common/health.h)
// are defined in the bottom layer; the DDS adapter converts the sample.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

#include "canopy/common/health.h"
#include "canopy/common/stages.h"

namespace canopy::service {

// Each stage's share of service.deadline_ms, indexed by stageIndex()
// (kEndToEnd: the whole). A miss is blamed on the part whose time exceeds
// its share by the most; the shares of the parts sum to 1, so when the parts
// add up to more than the deadline at least one of them is over its share.
// Sized from the camera path at 640x480, 15 fps: exposure plus a full-speed
// Format7 transfer (~20-30 ms), block matching (~12 ms), the other
// perception stages (~13 ms: water ~5 ms, map ~2.5 ms, fill ~2.3 ms, trunks
// ~1.5 ms, labels ~0.8 ms on moderate-1), publish (~2 ms).
inline constexpr std::array<double, kStageCount> kDeadlineShare = {
    0.40,  // capture
    0.05,  // queue_wait
    0.05,  // rectify
    0.20,  // disparity
    0.03,  // vdisparity
    0.05,  // ground
    0.01,  // labels
    0.02,  // trunks
    0.04,  // water
    0.03,  // fill
    0.03,  // map
    0.01,  // obstacles
    0.03,  // publish_wait
    0.05,  // publish
    1.00,  // end_to_end
};

struct MapHeader {
    uint64_t sequence = 0;  // source frame number
    int64_t captureMonoNs = 0;
    int64_t captureRealtimeNs = 0;
    int64_t publishStartMonoNs = 0;  // filled by the publish thread before the write
};

// Monotonic counters of the frame path. Writers: the named thread only.
struct EngineCounters {
    std::atomic<uint64_t> captured{0};          // capture: frames read from the source
    std::atomic<uint64_t> dropsNoFrameSlot{0};  // capture: pool full, frame dropped
    std::atomic<uint64_t> dropsNoMapSlot{0};    // perception: publisher behind, frame dropped
    std::atomic<uint64_t> dropsStale{0};       // perception: older queued frame skipped for a newer
    std::atomic<uint64_t> processed{0};        // perception
    std::atomic<uint64_t> badFrames{0};        // perception: pipeline rejected the input
    std::atomic<uint64_t> published{0};        // publish: maps written
    std::atomic<uint64_t> publishFailures{0};  // publish: dds_write failed
    std::atomic<uint64_t> deadlineMisses{0};   // publish: end-to-end > frame period
    std::atomic<uint64_t> healthPublished{0};  // publish
    std::atomic<uint64_t> endOfStream{0};      // capture
};

// A deadline miss, as kept for the report.
struct MissEvent {
    uint64_t frameSequence = 0;
    int64_t captureMonoNs = 0;
    int64_t endToEndNs = 0;
    int64_t latenessNs = 0;              // endToEnd - deadline
    int64_t deadlineNs = 0;              // service.deadline_ms in effect
    Stage worstStage = Stage::kCapture;  // the part most over its share
    int64_t worstStageNs = 0;
    StageTimes partNs{};  // this frame's time in each part (kEndToEnd: the whole)
};

// The part of `partNs` (kEndToEnd excluded) most over its kDeadlineShare of
// `deadlineNs`.
Stage blamedPart(const StageTimes& partNs, int64_t deadlineNs);

// Ring entry written by the publish thread, read by the supervisor.
// Each field is atomic so a report taken mid-run is race-free.
struct MissEventSlot {
    std::atomic<uint64_t> frameSequence{0};
    std::atomic<int64_t> captureMonoNs{0};
    std::atomic<int64_t> endToEndNs{0};
    std::atomic<int64_t> latenessNs{0};
    std::atomic<uint8_t> worstStage{0};
    std::atomic<int64_t> worstStageNs{0};
    std::array<std::atomic<int64_t>, kStageCount> partNs{};
};

}  // namespace canopy::service
