// Plain C++ mirrors of the DDS wire types (dds_idl/canopy.idl) and the
// configuration of the DDS adapter. No Cyclone type appears here: the daemon,
// canopy-view and the tests only see these.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "canopy/algo/frame_capacities.h"
#include "canopy/algo/terrain_grid.h"
#include "canopy/common/health.h"
#include "canopy/common/source_state.h"
#include "canopy/common/stages.h"

namespace canopy::dds {

// The stages (canopy/common/stages.h), the source state
// (canopy/common/source_state.h) and the health sample (canopy/common/health.h)
// are the bottom layer's; wire.cpp maps them to the IDL types.
using canopy::Health;
using canopy::SourceState;
using canopy::Stage;

// Capacities of the wire samples. The object lists carry what one frame
// reports, so they are algo's (canopy/algo/frame_capacities.h); the grid and
// the label image are limits of the wire itself. wire.cpp checks each
// against the IDL's MAX_* constant.
// Largest grid a TerrainMap sample carries (IDL MAX_MAP_CELLS): 200 x 200.
inline constexpr int kMaxMapCells = 40000;
// Largest label image (IDL MAX_LABEL_PIXELS): 640 x 480; larger ones go decimated.
inline constexpr int kMaxLabelPixels = 640 * 480;
using algo::kMaxObstacles;
using algo::kMaxTrunks;
using algo::kMaxWaterBodies;
using algo::kMaxWaterOutline;

struct DdsConfig {
    uint32_t domainId = 0;
    uint32_t sensorId = 0;  // the instance key of every sample we write
    // Topics <prefix>/terrain_map, <prefix>/health, <prefix>/deadline_miss.
    std::string topicPrefix = "canopy";
    // The cost layer as ROS 2 nav_msgs/msg/OccupancyGrid on DDS topic
    // "rt/" + rosGridTopic (ROS 2 name /canopy/costmap; a leading '/' is
    // accepted). Empty: not published.
    std::string rosGridTopic = "canopy/costmap";
    // The grid writer latched (RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1), as
    // nav2's static layer and rviz subscribe by default; false: the ROS 2
    // default QoS (VOLATILE, KEEP_LAST 10).
    bool rosGridTransientLocal = false;
    std::string frameId = "base_link";  // at most 31 characters
    double framePeriodS = 1.0 / 15;     // map DEADLINE is 2 frame periods
    double livelinessLeaseS = 1.0;      // AUTOMATIC liveliness lease of the map writer
    double writeMaxBlockingS = 0.005;   // RELIABLE max_blocking_time: bound on a dds_write stall
    // The obstacle list as ROS 2 visualization_msgs/msg/MarkerArray on
    // "rt/" + rosObstacleTopic. Empty: not published.
    std::string rosObstacleTopic = "canopy/obstacle_markers";
    // Also write <prefix>/label_image (about 300 KB a frame). Off by default.
    bool publishLabelImage = false;
    // Use Cyclone's iceoryx shared-memory transport for the topics that
    // qualify (docs/dds.md): requires iox-roudi; without it create() falls
    // back to the network and says so in Publisher::transportNote().
    // DEADLINE is off on the map topics when shared memory is in use.
    bool sharedMemory = false;
};

// Other DDS writers publishing this publisher's sensor_id on its health
// topic: another canopyd (or any writer) with the same sensor_id on the same
// domain, whose samples would interleave with ours.
struct DuplicateSensor {
    uint32_t writers = 0;    // such writers currently matched
    std::string writerGuid;  // the first one's DDS GUID (32 hex digits), "" if none
};

// One tree trunk, as canopy::msg::Trunk (vehicle frame, metres).
struct TrunkInfo {
    float xM = 0.0f;
    float yM = 0.0f;
    float diameterM = 0.0f;
    float rangeM = 0.0f;
    float rangeSigmaM = 0.0f;
    float bearingDeg = 0.0f;
    float tiltDeg = 0.0f;
    float confidence = 0.0f;  // 0..1
};

// One group of obstacle cells, as canopy::msg::Obstacle.
struct ObstacleInfo {
    float xM = 0.0f;  // centroid
    float yM = 0.0f;
    float minXM = 0.0f;  // outer cell edges
    float maxXM = 0.0f;
    float minYM = 0.0f;
    float maxYM = 0.0f;
    float maxHeightM = 0.0f;
    uint32_t cellCount = 0;
};

// The objects of one frame (fixed size: filled on the publish thread
// without allocation).
struct ObstacleListInfo {
    std::array<TrunkInfo, kMaxTrunks> trunks{};
    int trunkCount = 0;
    std::array<ObstacleInfo, kMaxObstacles> obstacles{};
    int obstacleCount = 0;
    uint32_t obstaclesDropped = 0;  // groups beyond kMaxObstacles
};

struct WaterBodyInfo {
    float nearestRangeM = 0.0f;
    float areaM2 = 0.0f;
    float confidence = 0.0f;
    int outlineCount = 0;
    std::array<float, kMaxWaterOutline> outlineXM{};
    std::array<float, kMaxWaterOutline> outlineYM{};
};

struct WaterBodiesInfo {
    std::array<WaterBodyInfo, kMaxWaterBodies> bodies{};
    int bodyCount = 0;
};

// A label image to publish: row-major class ids, `rowStrideBytes` apart.
struct LabelImageView {
    const uint8_t* classId = nullptr;
    int widthPx = 0;
    int heightPx = 0;
    int rowStrideBytes = 0;
};

// What the publish thread knows about the frame a map came from.
struct MapHeaderInfo {
    int64_t captureRealtimeNs = 0;   // CLOCK_REALTIME capture time of the left image
    uint64_t sequence = 0;           // map counter of this daemon
    int64_t captureToPublishNs = 0;  // capture to the publish call, ns (clamped to uint32 us)
};

// One frame that missed its deadline, as canopy::msg::DeadlineMiss.
struct DeadlineMissInfo {
    int64_t captureRealtimeNs = 0;   // CLOCK_REALTIME capture time of the late frame
    uint64_t frameSequence = 0;      // MapHeaderInfo::sequence of that frame
    Stage stage = Stage::kEndToEnd;  // the part that overran its share of the deadline most
    int64_t latenessNs = 0;          // end-to-end time minus the deadline (clamped to uint32 us)
    int64_t endToEndNs = 0;          // exposure to dds_write returned
    int64_t deadlineNs = 0;
    StageTimes stageNs{};  // this frame's time per part, by stageIndex()
};

// The header of a received sample, in our units.
struct SampleHeader {
    int64_t stampRealtimeNs = 0;
    std::string frameId;
    uint32_t sensorId = 0;
    uint64_t sequence = 0;
    int64_t captureToPublishNs = 0;
};

struct ReceivedMap {
    SampleHeader header;
    int64_t sourceTimestampNs = 0;  // writer's CLOCK_REALTIME at dds_write (DDS sample info)
    int64_t receiveRealtimeNs = 0;  // our CLOCK_REALTIME when the sample was taken
    algo::TerrainGrid grid;         // observations layer is not on the wire (left empty)
    // The DDS writer's instance handle (sample info publication_handle): tells
    // two writers of one sensor_id apart (two daemons with one id).
    uint64_t writerHandle = 0;
};

struct ReceivedDeadlineMiss {
    SampleHeader header;  // stamp = capture time of the late frame
    int64_t sourceTimestampNs = 0;
    int64_t receiveRealtimeNs = 0;
    uint64_t frameSequence = 0;
    std::string stage;  // a kStages name (not parsed: a newer daemon may add stages)
    int64_t latenessNs = 0;
    int64_t endToEndNs = 0;
    int64_t deadlineNs = 0;
    StageTimes stageNs{};  // this frame's time per part, by stageIndex()
};

// A received ROS 2 nav_msgs/OccupancyGrid, in ROS terms: map x = vehicle
// forward, width cells along x, data[ix + iy * width].
struct ReceivedRosGrid {
    int64_t stampRealtimeNs = 0;
    std::string frameId;
    int64_t sourceTimestampNs = 0;
    int64_t receiveRealtimeNs = 0;
    float resolutionM = 0.0f;
    uint32_t width = 0;
    uint32_t height = 0;
    double originXM = 0.0;
    double originYM = 0.0;
    std::vector<int8_t> data;  // capacity reused across takes
};

struct ReceivedObstacles {
    SampleHeader header;
    int64_t sourceTimestampNs = 0;
    int64_t receiveRealtimeNs = 0;
    ObstacleListInfo list;
};

struct ReceivedWaterBodies {
    SampleHeader header;
    int64_t sourceTimestampNs = 0;
    int64_t receiveRealtimeNs = 0;
    WaterBodiesInfo water;
};

struct ReceivedLabelImage {
    SampleHeader header;
    int64_t sourceTimestampNs = 0;
    int64_t receiveRealtimeNs = 0;
    uint32_t widthPx = 0;
    uint32_t heightPx = 0;
    uint32_t decimation = 1;
    std::vector<uint8_t> classId;  // widthPx * heightPx, capacity reused
};

// One received ROS 2 visualization_msgs/Marker (the fields Canopy sets).
struct RosMarker {
    std::string ns;
    int32_t id = 0;
    int32_t type = 0;    // 1 CUBE, 3 CYLINDER
    int32_t action = 0;  // 0 ADD, 3 DELETEALL
    double position[3] = {};
    double orientationW = 0.0;
    double scale[3] = {};
    float color[4] = {};  // r, g, b, a
    int64_t lifetimeNs = 0;
};

struct ReceivedRosMarkers {
    int64_t stampRealtimeNs = 0;  // header of the first marker
    std::string frameId;
    int64_t sourceTimestampNs = 0;
    int64_t receiveRealtimeNs = 0;
    std::vector<RosMarker> markers;
};

struct ReceivedHealth {
    SampleHeader header;
    int64_t sourceTimestampNs = 0;
    int64_t receiveRealtimeNs = 0;
    Health health;  // the fields the wire carries (canopy/common/health.h says which)
};

}  // namespace canopy::dds
