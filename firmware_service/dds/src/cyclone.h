// The one place Cyclone DDS calls are wrapped (private to canopy_dds).
// Every entity-creating dds_* call goes through a function here that maps a
// negative return code to canopy::Error with context (dds_strretcode).
#pragma once

#include <dds/dds.h>

#include <memory>
#include <string>
#include <string_view>

#include "canopy.h"  // idlc output of dds_idl/canopy.idl
#include "canopy/common/result.h"
#include "ros2_nav_msgs.h"            // idlc output of dds_idl/ros2_nav_msgs.idl
#include "ros2_visualization_msgs.h"  // idlc output of dds_idl/ros2_visualization_msgs.idl

namespace canopy::dds::cyclone {

Error makeError(std::string_view what, dds_return_t rc);

// Owns a participant; dds_delete removes every child entity with it and
// waits for listener callbacks in progress to return.
class Participant {
  public:
    Participant() = default;
    explicit Participant(dds_entity_t handle) : handle_(handle) {}
    ~Participant();
    Participant(Participant&& other) noexcept : handle_(other.handle_) { other.handle_ = 0; }
    Participant& operator=(Participant&& other) noexcept;
    Participant(const Participant&) = delete;
    Participant& operator=(const Participant&) = delete;

    dds_entity_t get() const { return handle_; }
    void reset();

  private:
    dds_entity_t handle_ = 0;
};

struct QosDeleter {
    void operator()(dds_qos_t* qos) const { dds_delete_qos(qos); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

struct ListenerDeleter {
    void operator()(dds_listener_t* listener) const { dds_delete_listener(listener); }
};
using ListenerPtr = std::unique_ptr<dds_listener_t, ListenerDeleter>;

dds_duration_t toDuration(double seconds);

// Map QoS (TerrainMap, ObstacleList, WaterBodies, LabelImage), shared by
// writer and reader so they always match: RELIABLE (max_blocking_time as
// given), KEEP_LAST 1, VOLATILE, DEADLINE 2 frame periods (infinite when
// `deadline` is false: Cyclone's shared-memory path requires it),
// LIVELINESS AUTOMATIC with the given lease.
QosPtr mapQos(double framePeriodS, double livelinessLeaseS, double maxBlockingS,
              bool deadline = true);
// Health QoS: RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 (late joiners get the last one).
QosPtr healthQos(double maxBlockingS);

// Deadline-miss events: RELIABLE, VOLATILE, KEEP_LAST 32 (a burst of late
// frames is kept until the reader takes it).
QosPtr deadlineMissQos(double maxBlockingS);
// ROS 2 default QoS (rmw_qos_profile_default): RELIABLE, VOLATILE,
// KEEP_LAST 10, no deadline or lease; data representation XCDR1 only.
QosPtr rosDefaultQos(double maxBlockingS);
// A latched ROS 2 topic, as nav2's map_server writes /map: RELIABLE,
// TRANSIENT_LOCAL, KEEP_LAST 1, XCDR1. Matches readers with the ROS 2
// default QoS and the transient-local ones of nav2's static layer and rviz,
// and hands a late joiner the newest sample.
QosPtr rosLatchedQos(double maxBlockingS);

std::string mapTopicName(const std::string& prefix);
std::string deadlineMissTopicName(const std::string& prefix);
// "rt/" + name: the DDS topic of the ROS 2 topic /name ("/name" works too).
std::string rosTopicName(const std::string& name);
std::string healthTopicName(const std::string& prefix);
std::string obstaclesTopicName(const std::string& prefix);
std::string waterTopicName(const std::string& prefix);
std::string labelImageTopicName(const std::string& prefix);

// True if an iox-roudi daemon is running on this machine: its unix datagram
// socket (/tmp/roudi) accepts a connection. A stale socket file left by a
// killed RouDi refuses it.
bool roudiRunning();

// How a participant was opened: whether shared memory was asked for and is
// in use, and a warning when it was asked for but is not.
struct Transport {
    bool sharedMemory = false;
    std::string note;  // "" unless shared memory was requested and is off
};

// sharedMemory false: the domain as CYCLONEDDS_URI configures it.
// sharedMemory true: the domain is created with CYCLONEDDS_URI plus
// <SharedMemory><Enable>true</Enable> if RouDi runs, or plus Enable false
// (never blocking on a missing RouDi) if it does not; `transport` says which.
// A domain already created in this process is reused as it is.
Result<Participant> createParticipant(uint32_t domainId, bool sharedMemory = false,
                                      Transport* transport = nullptr);
Result<dds_entity_t> createTopic(dds_entity_t participant, const dds_topic_descriptor_t* descriptor,
                                 const std::string& name);
Result<dds_entity_t> createWriter(dds_entity_t participant, dds_entity_t topic,
                                  const dds_qos_t* qos, const dds_listener_t* listener);
Result<dds_entity_t> createReader(dds_entity_t participant, dds_entity_t topic,
                                  const dds_qos_t* qos, const dds_listener_t* listener);
Result<dds_entity_t> createWaitset(dds_entity_t participant);
// Read condition on any sample state, attached to `waitset`.
Status attachReadCondition(dds_entity_t waitset, dds_entity_t reader);

}  // namespace canopy::dds::cyclone
