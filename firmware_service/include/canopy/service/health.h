// Plain data the daemon's threads exchange about frames and health: the map
// header, counters, the health snapshot and deadline-miss events. No DDS
// types here; the DDS adapter converts.
#pragma once

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>

#include "canopy/drivers/frame_source.h"

namespace canopy::service {

// Latency metrics kept per frame. Names match the health topic's stage list.
enum class MetricStage : uint8_t {
    kCapture,    // exposure end -> frame queued for perception (exposure + transfer)
    kQueueWait,  // queued -> perception started on it
    kRectify,
    kDisparity,
    kVDisparity,
    kGround,
    kLabels,
    kMap,
    kPublishWait,  // map done -> the publish thread started writing it
    kPublish,      // dds_write duration
    kEndToEnd,     // exposure end -> dds_write returned
    kCount
};
inline constexpr int kMetricStageCount = static_cast<int>(MetricStage::kCount);
using StageTimes = std::array<int64_t, kMetricStageCount>;

// Each part's share of service.deadline_ms (kEndToEnd: the whole). A miss is
// blamed on the part whose time exceeds its share by the most; the shares
// sum to 1, so when the parts add up to more than the deadline at least one
// of them is over its share. Sized from the camera path at 640x480, 15 fps:
// exposure plus a full-speed Format7 transfer (~20-30 ms), block matching
// (~12 ms), the other perception stages (~10 ms), publish (~2 ms).
inline constexpr std::array<double, kMetricStageCount> kDeadlineShare = {
    0.40,  // capture
    0.05,  // queue_wait
    0.05,  // rectify
    0.20,  // disparity
    0.03,  // vdisparity
    0.05,  // ground
    0.10,  // labels
    0.04,  // map
    0.03,  // publish_wait
    0.05,  // publish
    1.00,  // end_to_end
};
const char* metricStageName(MetricStage stage);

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

struct StageLatency {
    int64_t p50Ns = 0;
    int64_t p99Ns = 0;
    int64_t p999Ns = 0;
    int64_t maxNs = 0;
    uint64_t count = 0;
};

inline constexpr int kStateTextBytes = 32;

// One health sample (supervisor -> publish thread). Fixed size, no heap.
struct HealthSnapshot {
    uint64_t sequence = 0;
    int64_t stampRealtimeNs = 0;
    double fps = 0.0;  // published maps per second over the last interval
    uint64_t framesCaptured = 0;
    uint64_t framesProcessed = 0;
    uint64_t framesPublished = 0;
    uint64_t dropsNoFrameSlot = 0;
    uint64_t dropsNoMapSlot = 0;
    uint64_t dropsStale = 0;
    uint64_t sourceFaults = 0;
    uint64_t sourceTimeouts = 0;
    uint64_t sourceSkipped = 0;
    uint64_t deadlineMisses = 0;
    uint64_t publishFailures = 0;
    std::array<StageLatency, kMetricStageCount> stages{};
    std::array<char, kStateTextBytes> sourceState{};  // "running", "lost", ...
    // The same state as the enum: the DDS sink maps it to the wire enum (no text round trip).
    drivers::SourceState sourceStateCode = drivers::SourceState::kStarting;
    std::array<char, kStateTextBytes> stalledStage{};  // "" or a thread name
    float cameraGainDb = std::numeric_limits<float>::quiet_NaN();
    float cameraShutterMs = std::numeric_limits<float>::quiet_NaN();
    float cameraTemperatureC = std::numeric_limits<float>::quiet_NaN();
};

// A deadline miss, as kept for the report.
struct MissEvent {
    uint64_t frameSequence = 0;
    int64_t captureMonoNs = 0;
    int64_t endToEndNs = 0;
    int64_t latenessNs = 0;                          // endToEnd - deadline
    int64_t deadlineNs = 0;                          // service.deadline_ms in effect
    MetricStage worstStage = MetricStage::kCapture;  // the part most over its share
    int64_t worstStageNs = 0;
    StageTimes partNs{};  // this frame's time in each part (kEndToEnd: the whole)
};

// The part of `partNs` (kEndToEnd excluded) most over its kDeadlineShare of
// `deadlineNs`.
MetricStage blamedPart(const StageTimes& partNs, int64_t deadlineNs);

// Ring entry written by the publish thread, read by the supervisor.
// Each field is atomic so a report taken mid-run is race-free.
struct MissEventSlot {
    std::atomic<uint64_t> frameSequence{0};
    std::atomic<int64_t> captureMonoNs{0};
    std::atomic<int64_t> endToEndNs{0};
    std::atomic<int64_t> latenessNs{0};
    std::atomic<uint8_t> worstStage{0};
    std::atomic<int64_t> worstStageNs{0};
    std::array<std::atomic<int64_t>, kMetricStageCount> partNs{};
};

}  // namespace canopy::service
