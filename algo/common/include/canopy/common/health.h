// The daemon's health, defined once: the supervisor fills one sample from
// the engine's counters and latency histograms, the deadline report and
// STATUS= read it, and the DDS adapter converts it to the wire's
// canopy::msg::Health (firmware_service/dds, the one conversion) and back
// into it on the planner side. Fixed size, no heap: it crosses threads in
// the engine's health slots.
#pragma once

#include <array>
#include <cstdint>
#include <limits>

#include "canopy/common/source_state.h"
#include "canopy/common/stages.h"

namespace canopy {

// Latency of one stage, as its histogram summarises it
// (service::LatencyHistogram::summary()), nanoseconds: over one health
// period in Health::stages of a published sample, since start in the
// deadline report's snapshot. The wire
// carries p50, p99 and max in microseconds; the other fields stay 0 on a
// received sample.
struct LatencySummary {
    uint64_t count = 0;
    int64_t p50Ns = 0;
    int64_t p90Ns = 0;
    int64_t p99Ns = 0;
    int64_t p999Ns = 0;
    int64_t maxNs = 0;
    double meanNs = 0.0;
};

// Capacity of Health::stalledStage, including the terminating NUL (the
// wire's STALLED_TEXT_CAPACITY).
inline constexpr int kStalledTextBytes = 32;

// One health sample (supervisor -> publish thread; subscriber on the planner side).
struct Health {
    uint64_t sequence = 0;  // health samples taken by this daemon (not on the wire)
    int64_t stampRealtimeNs = 0;
    double fps = 0.0;  // published maps per second over the last period
    uint64_t framesCaptured = 0;
    uint64_t framesProcessed = 0;
    uint64_t framesPublished = 0;
    // Frames dropped, by cause (the wire carries each, and drops_ring_full).
    uint64_t dropsNoFrameSlot = 0;
    uint64_t dropsNoMapSlot = 0;
    uint64_t dropsStale = 0;
    uint64_t sourceFaults = 0;
    uint64_t sourceTimeouts = 0;  // not on the wire
    uint64_t sourceSkipped = 0;   // not on the wire
    uint64_t deadlineMisses = 0;
    uint64_t publishFailures = 0;  // not on the wire
    // Indexed by stageIndex(); the period's on the wire (Engine::closeHealthPeriod).
    std::array<LatencySummary, kStageCount> stages{};
    SourceState sourceState = SourceState::kStarting;
    // Frame-path threads without progress ("perception", ...), comma-separated;
    // "" when none.
    std::array<char, kStalledTextBytes> stalledStage{};
    float cameraGainDb = std::numeric_limits<float>::quiet_NaN();
    float cameraShutterMs = std::numeric_limits<float>::quiet_NaN();
    float cameraTemperatureC = std::numeric_limits<float>::quiet_NaN();
    // Other writers publishing this daemon's sensor_id on its topics (the
    // wire's duplicate_writers): 0 unless two daemons share one sensor_id.
    uint32_t duplicateWriters = 0;

    // Frames dropped because a hand-off ring was full: the wire's drops_ring_full.
    uint64_t dropsRingFull() const { return dropsNoFrameSlot + dropsNoMapSlot; }
    // Frames dropped for any cause (STATUS= drops).
    uint64_t dropsTotal() const { return dropsRingFull() + dropsStale; }
};

}  // namespace canopy
