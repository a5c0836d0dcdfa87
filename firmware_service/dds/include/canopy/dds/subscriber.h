// The planner side of the contract, used by canopy-view and the tests: one
// participant, readers for terrain_map, health, deadline_miss, obstacles,
// water_bodies, label_image (and the ROS 2 grid and markers), QoS matching
// the publisher's, and event counters fed by DDS listener threads.
//
// Threads: take*() and waitForData() from one thread (the owner's);
// events() from any thread (atomics written by Cyclone's listener threads).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "canopy/common/result.h"
#include "canopy/dds/types.h"

namespace canopy::dds {

struct SubscriberConfig {
    uint32_t domainId = 0;
    std::string topicPrefix = "canopy";
    std::optional<uint32_t> sensorId;  // empty: every sensor on the domain
    double framePeriodS = 1.0 / 15;    // requested map DEADLINE is 2 frame periods
    double livelinessLeaseS = 1.0;     // requested lease; must be >= the publisher's
    // Also read the ROS 2 grid on "rt/" + rosGridTopic (ROS 2 default QoS,
    // XCDR1). Empty (default): not subscribed. Not filtered by sensorId
    // (the ROS message has no sensor id).
    std::string rosGridTopic;
    // Also read the ROS 2 MarkerArray on "rt/" + rosObstacleTopic. Empty: not read.
    std::string rosObstacleTopic;
    // Request the map DEADLINE (2 frame periods). Must be false to match a
    // daemon that uses shared memory (it offers no deadline).
    bool deadline = true;
    // Use iceoryx shared memory if iox-roudi runs (implies deadline = false);
    // without RouDi the network is used and transportNote() says why.
    bool sharedMemory = false;
};

struct SubscriberEvents {
    uint64_t deadlineMissed = 0;    // requested-deadline-missed events (per instance, cumulative)
    uint64_t livelinessLost = 0;    // map writers that went from alive to not alive / gone
    uint64_t livelinessGained = 0;  // map writers that became alive
    int32_t aliveMapWriters = 0;
    int32_t matchedMapWriters = 0;
    int32_t matchedHealthWriters = 0;
    int32_t matchedDeadlineMissWriters = 0;
    int32_t matchedRosGridWriters = 0;  // 0 unless SubscriberConfig::rosGridTopic is set
    int32_t matchedObstacleWriters = 0;
    int32_t matchedWaterWriters = 0;
    int32_t matchedLabelImageWriters = 0;
    int32_t matchedRosMarkerWriters = 0;  // 0 unless SubscriberConfig::rosObstacleTopic is set
    uint64_t obstacleDeadlineMissed = 0;  // requested-deadline-missed on obstacles
    // Writers seen but not matched because their QoS is incompatible with
    // ours (typically a longer DEADLINE: set framePeriodS >= the daemon's).
    uint64_t incompatibleQos = 0;
};

// What waitForData() waits for.
enum class WaitFor : uint8_t {
    kAny,
    kMap,
    kHealth,
    kDeadlineMiss,
    kRosGrid,
    kObstacles,
    kWaterBodies,
    kLabelImage,
    kRosMarkers,
};

class Subscriber {
  public:
    static Result<std::unique_ptr<Subscriber>> create(const SubscriberConfig& config);
    ~Subscriber();
    Subscriber(const Subscriber&) = delete;
    Subscriber& operator=(const Subscriber&) = delete;

    // Waits until a sample of the chosen kind is available, at most
    // timeoutNs. Returns false on timeout (or a DDS error, see lastError()).
    bool waitForData(int64_t timeoutNs, WaitFor what = WaitFor::kAny);
    // Takes the oldest available map into `out` (grid storage reused when
    // the size does not change). Returns false if none is available.
    bool takeMap(ReceivedMap& out);
    bool takeHealth(ReceivedHealth& out);
    // Takes the oldest deadline-miss event (KEEP_LAST 32 per sensor).
    bool takeDeadlineMiss(ReceivedDeadlineMiss& out);
    // Takes the oldest ROS 2 grid; false if none or not subscribed.
    bool takeRosGrid(ReceivedRosGrid& out);
    bool takeObstacles(ReceivedObstacles& out);
    bool takeWaterBodies(ReceivedWaterBodies& out);
    bool takeLabelImage(ReceivedLabelImage& out);
    // Takes the oldest ROS 2 MarkerArray; false if none or not subscribed.
    bool takeRosMarkers(ReceivedRosMarkers& out);

    // True if the terrain_map reader receives over iceoryx shared memory.
    bool sharedMemoryActive() const;
    const std::string& transportNote() const;

    SubscriberEvents events() const;
    // Set when waitForData()/take*() hit a DDS error; empty otherwise.
    const std::optional<Error>& lastError() const;

    struct Impl;

  private:
    explicit Subscriber(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace canopy::dds
