// The daemon's DDS writer side: one participant, the terrain_map, health,
// deadline_miss, obstacles, water_bodies and (optional) label_image writers,
// the ROS 2 OccupancyGrid (cost layer) and MarkerArray (obstacles) writers,
// and preallocated wire samples.
//
// Threads: create() and the destructor run on the start-up/shutdown thread;
// publishMap() and publishHealth() on the publish thread only (never on the
// capture or perception threads: dds_write serialises and sends in the
// caller and Cyclone allocates for large samples); stats() on any thread.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "canopy/algo/terrain_grid.h"
#include "canopy/common/result.h"
#include "canopy/dds/types.h"

namespace canopy::dds {

struct PublisherStats {
    uint64_t mapsWritten = 0;
    uint64_t mapsFailed = 0;    // dds_write returned an error (e.g. timeout)
    uint64_t mapsRejected = 0;  // grid larger than kMaxMapCells or inconsistent layers
    uint64_t healthWritten = 0;
    uint64_t healthFailed = 0;
    int64_t lastMapWriteNs = 0;  // duration of the last map dds_write call
    int64_t maxMapWriteNs = 0;
    uint64_t offeredDeadlineMissed = 0;  // map writer failed its own DEADLINE
    int32_t mapSubscribers = 0;          // currently matched readers
    int32_t healthSubscribers = 0;
    uint64_t rosGridsWritten = 0;  // nav_msgs/OccupancyGrid samples (0 when disabled)
    uint64_t rosGridsFailed = 0;
    int32_t rosGridSubscribers = 0;
    uint64_t deadlineMissesWritten = 0;
    uint64_t deadlineMissesFailed = 0;
    int32_t deadlineMissSubscribers = 0;
    uint64_t obstaclesWritten = 0;
    uint64_t obstaclesFailed = 0;
    int32_t obstacleSubscribers = 0;
    uint64_t waterWritten = 0;
    uint64_t waterFailed = 0;
    int32_t waterSubscribers = 0;
    uint64_t labelImagesWritten = 0;  // 0 unless DdsConfig::publishLabelImage
    uint64_t labelImagesFailed = 0;
    uint64_t labelImagesRejected = 0;  // empty or unusable image
    int32_t labelImageSubscribers = 0;
    uint64_t rosMarkersWritten = 0;  // MarkerArray samples (0 when disabled)
    uint64_t rosMarkersFailed = 0;
    int32_t rosMarkerSubscribers = 0;
};

// True if iceoryx's RouDi daemon (iox-roudi) is running on this machine,
// i.e. DdsConfig::sharedMemory would take effect. Any thread.
bool sharedMemoryDaemonRunning();

// The checks of `config` that need no participant (create() runs them
// too): frame id length against the wire, topic and frame names as ROS 2
// allows them, positive periods. Errors name the config key.
Status validateDdsConfig(const DdsConfig& config);

// Refuses a Cyclone configuration (the CYCLONEDDS_URI value: file URIs,
// paths or inline XML, comma-separated) that cannot work, such as DDS
// Security together with EnableTopicDiscoveryEndpoints (Cyclone aborts).
// Null or empty: Cyclone's defaults, accepted.
Status checkCycloneEnvironment(const char* cycloneUri);

class Publisher {
  public:
    static Result<std::unique_ptr<Publisher>> create(const DdsConfig& config);
    ~Publisher();
    Publisher(const Publisher&) = delete;
    Publisher& operator=(const Publisher&) = delete;

    // Publish thread only. Copies the grid into the preallocated sample and
    // writes it, then (unless DdsConfig::rosGridTopic is empty) writes the
    // cost layer as nav_msgs/OccupancyGrid. Returns false (and counts) if
    // the TerrainMap write failed; a slow reader makes it fail after
    // DdsConfig::writeMaxBlockingS instead of stalling. A failed ROS grid
    // write only counts (PublisherStats::rosGridsFailed).
    bool publishMap(const MapHeaderInfo& info, const algo::TerrainGrid& grid);
    // Publish thread only. One sample on <prefix>/deadline_miss.
    bool publishDeadlineMiss(const DeadlineMissInfo& miss);
    // Publish thread only. Stamped with health.stampRealtimeNs (0: now).
    bool publishHealth(const Health& health);

    // Publish thread only. One ObstacleList sample, stamped like the map of
    // the same frame (info.sequence = the map's), then (unless
    // DdsConfig::rosObstacleTopic is empty) the ROS 2 MarkerArray.
    bool publishObstacles(const MapHeaderInfo& info, const ObstacleListInfo& list);
    // Publish thread only. One WaterBodies sample, stamped like the map.
    bool publishWaterBodies(const MapHeaderInfo& info, const WaterBodiesInfo& water);
    // Publish thread only. One LabelImage sample (decimated if larger than
    // 640 x 480); false without writing when DdsConfig::publishLabelImage is off.
    bool publishLabelImage(const MapHeaderInfo& info, const LabelImageView& labels);
    bool labelImageEnabled() const;

    // Start-up/shutdown thread (never the publish thread: it blocks). Waits
    // until every matched reliable reader has acknowledged every sample
    // written so far on every topic, at most timeoutS in all. False on
    // timeout or a DDS error; timeoutS <= 0 (or NaN) only checks. An
    // acknowledged sample is in the reader's cache, so a reader that takes
    // later is sure to see it.
    bool waitForAcknowledgements(double timeoutS) const;

    PublisherStats stats() const;

    // Supervisor thread (never the publish thread's calls; it only reads its
    // own reader): takes the health samples other writers sent (our own are
    // ignored: the reader ignores its participant) and returns the writers
    // seen with our sensor_id that are still matched. Waits up to waitS for
    // the first one (0: no wait), returning early when one is seen; a
    // running canopyd's last health reaches us at once (TRANSIENT_LOCAL).
    DuplicateSensor checkDuplicateSensor(double waitS);
    // "" normally; why checkDuplicateSensor() always finds nothing when the
    // health reader could not be created (e.g. DDS Security permissions that
    // grant this identity publish only).
    const std::string& duplicateWatchNote() const;

    // True if the terrain_map writer delivers over iceoryx shared memory.
    bool sharedMemoryActive() const;
    // Why shared memory is off although DdsConfig::sharedMemory asked for it
    // ("" otherwise). The caller logs it (start-up thread).
    const std::string& transportNote() const;

    struct Impl;

  private:
    explicit Publisher(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace canopy::dds
