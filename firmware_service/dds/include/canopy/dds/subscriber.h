// The planner side of the contract, used by canopy-view and the tests: one
// participant, readers for terrain_map, health and deadline_miss, QoS matching the
// publisher's, and event counters fed by DDS listener threads.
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
    // Writers seen but not matched because their QoS is incompatible with
    // ours (typically a longer DEADLINE: set framePeriodS >= the daemon's).
    uint64_t incompatibleQos = 0;
};

// What waitForData() waits for.
enum class WaitFor : uint8_t { kAny, kMap, kHealth, kDeadlineMiss, kRosGrid };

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

    SubscriberEvents events() const;
    // Set when waitForData()/take*() hit a DDS error; empty otherwise.
    const std::optional<Error>& lastError() const;

    struct Impl;

  private:
    explicit Subscriber(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace canopy::dds
