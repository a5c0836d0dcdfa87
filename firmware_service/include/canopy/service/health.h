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
    kCapture,  // exposure end -> frame queued for perception
    kRectify,
    kDisparity,
    kVDisparity,
    kGround,
    kLabels,
    kMap,
    kPublish,   // dds_write duration
    kEndToEnd,  // exposure end -> dds_write returned
    kCount
};
inline constexpr int kMetricStageCount = static_cast<int>(MetricStage::kCount);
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
    int64_t latenessNs = 0;                           // endToEnd - period
    MetricStage worstStage = MetricStage::kEndToEnd;  // the stage that took longest
    int64_t worstStageNs = 0;
};

// Ring entry written by the publish thread, read by the supervisor.
// Each field is atomic so a report taken mid-run is race-free.
struct MissEventSlot {
    std::atomic<uint64_t> frameSequence{0};
    std::atomic<int64_t> captureMonoNs{0};
    std::atomic<int64_t> endToEndNs{0};
    std::atomic<int64_t> latenessNs{0};
    std::atomic<uint8_t> worstStage{0};
    std::atomic<int64_t> worstStageNs{0};
};

}  // namespace canopy::service
