// Conversion between our C++ types and the wire samples.
#include "wire.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>

#include "canopy/common/clock.h"

namespace canopy::dds::wire {

namespace {

// The IDL's capacities against their one C++ definition each.
static_assert(algo::kMaxTrunks == canopy_msg_MAX_TRUNKS &&
                  algo::kMaxObstacles == canopy_msg_MAX_OBSTACLES &&
                  algo::kMaxWaterBodies == canopy_msg_MAX_WATER_BODIES &&
                  algo::kMaxWaterOutline == canopy_msg_MAX_WATER_OUTLINE,
              "canopy/algo/frame_capacities.h and canopy.idl disagree");
static_assert(kMaxMapCells == canopy_msg_MAX_MAP_CELLS &&
                  kMaxLabelPixels == canopy_msg_MAX_LABEL_PIXELS,
              "canopy/dds/types.h and canopy.idl disagree");
// The stage table (canopy/common/stages.h) against Health.stages and
// DeadlineMiss.stage_us, the health text against stalled_stage.
static_assert(kStageCount == canopy_msg_STAGE_COUNT,
              "canopy/common/stages.h and canopy.idl disagree");
constexpr bool stageNamesFit() {
    for (const StageInfo& s : kStages) {
        size_t n = 0;
        while (s.name[n] != '\0') ++n;
        if (n + 1 > canopy_msg_STAGE_NAME_CAPACITY) return false;
    }
    return true;
}
static_assert(stageNamesFit(), "a stage name is longer than canopy.idl's STAGE_NAME_CAPACITY");
static_assert(kStalledTextBytes == canopy_msg_STALLED_TEXT_CAPACITY,
              "canopy/common/health.h and canopy.idl disagree");

// canopy::SourceState lists the states in the IDL enum's order, so the
// conversion is a cast.
constexpr bool sameState(canopy_msg_SourceState wire, SourceState ours) {
    return static_cast<int>(wire) == static_cast<int>(ours);
}
static_assert(sameState(canopy_msg_SOURCE_STARTING, SourceState::kStarting) &&
                  sameState(canopy_msg_SOURCE_RUNNING, SourceState::kRunning) &&
                  sameState(canopy_msg_SOURCE_LOST, SourceState::kLost) &&
                  sameState(canopy_msg_SOURCE_RECOVERING, SourceState::kRecovering) &&
                  sameState(canopy_msg_SOURCE_ENDED, SourceState::kEnded),
              "canopy/common/source_state.h and canopy.idl disagree");

// Marker display: trunk height is not measured, so cylinders get a nominal
// height; flat obstacles still get a visible box.
constexpr double kTrunkMarkerHeightM = 2.0;
constexpr double kMinObstacleMarkerHeightM = 0.05;
constexpr float kTrunkColour[4] = {0.55f, 0.35f, 0.15f, 0.9f};  // brown
constexpr float kObstacleColour[4] = {0.9f, 0.1f, 0.1f, 0.8f};  // red

void setRosStamp(builtin_interfaces_msg_dds__Time_& stamp, int64_t realtimeNs) {
    const int64_t clampedNs = std::max<int64_t>(realtimeNs, 0);
    stamp.sec = static_cast<int32_t>(clampedNs / kNsPerS);
    stamp.nanosec = static_cast<uint32_t>(clampedNs % kNsPerS);
}

int clampCount(int count, int capacity) {
    return std::clamp(count, 0, capacity);
}

template <size_t N>
void copyName(char (&dst)[N], const char* src) {
    std::memset(dst, 0, N);
    std::strncpy(dst, src, N - 1);
}

// Fixed text buffer to fixed text buffer of the same capacity, always
// NUL-terminated (whatever a remote sender wrote).
template <size_t N>
void copyText(const char* src, char* dst) {
    std::memset(dst, 0, N);
    std::memcpy(dst, src, strnlen(src, N - 1));
}
template <size_t N>
void copyName(char (&dst)[N], const std::array<char, N>& src) {
    copyText<N>(src.data(), dst);
}
template <size_t N>
void copyName(std::array<char, N>& dst, const char (&src)[N]) {
    copyText<N>(src, dst.data());
}

template <size_t N>
std::string readName(const char (&src)[N]) {
    return std::string(src, strnlen(src, N));
}

uint32_t toClampedUs(int64_t ns) {
    const int64_t us = std::clamp<int64_t>(ns / kNsPerUs, 0, std::numeric_limits<uint32_t>::max());
    return static_cast<uint32_t>(us);
}

canopy_msg_SourceState toWire(SourceState state) {
    return static_cast<canopy_msg_SourceState>(state);
}

// A value off the enum (a newer daemon) reads as starting.
SourceState fromWire(canopy_msg_SourceState state) {
    const auto value = static_cast<int>(state);
    return value >= 0 && value < kSourceStateCount ? static_cast<SourceState>(value)
                                                   : SourceState::kStarting;
}

uint64_t nsFromUs(uint32_t us) {
    return static_cast<uint64_t>(us) * kNsPerUs;
}

template <typename T>
void copyLayer(const std::vector<T>& src, T* dst, size_t used, size_t previous) {
    std::memcpy(dst, src.data(), used * sizeof(T));
    if (previous > used) {
        std::memset(dst + used, 0, (previous - used) * sizeof(T));
    }
}

}  // namespace

void initHeader(canopy_msg_Header& header, uint32_t sensorId, const std::string& frameId) {
    std::memset(&header, 0, sizeof(header));
    header.sensor_id = sensorId;
    copyName(header.frame_id, frameId.c_str());
}

void initHealth(canopy_msg_Health& sample) {
    for (const StageInfo& stage : kStages) {
        copyName(sample.stages[stageIndex(stage.stage)].name, stage.name);
    }
}

void setStamp(canopy_msg_Header& header, int64_t realtimeNs, uint64_t sequence,
              int64_t captureToPublishNs) {
    const int64_t clampedNs = std::max<int64_t>(realtimeNs, 0);
    header.stamp.sec = static_cast<int32_t>(clampedNs / kNsPerS);
    header.stamp.nanosec = static_cast<uint32_t>(clampedNs % kNsPerS);
    header.sequence_number = sequence;
    header.capture_to_publish_us = toClampedUs(captureToPublishNs);
}

bool fits(const algo::TerrainGrid& grid) {
    if (grid.widthCells <= 0 || grid.heightCells <= 0) {
        return false;
    }
    const auto cells = static_cast<int64_t>(grid.widthCells) * grid.heightCells;
    const auto n = static_cast<size_t>(cells);
    return cells <= kMaxMapCells && grid.classId.size() >= n && grid.confidence.size() >= n &&
           grid.heightM.size() >= n && grid.cost.size() >= n;
}

void copyGrid(const algo::TerrainGrid& grid, canopy_msg_TerrainMap& sample, int previousCells) {
    sample.info.resolution_m = static_cast<float>(grid.cellM);
    sample.info.width = static_cast<uint32_t>(grid.widthCells);
    sample.info.height = static_cast<uint32_t>(grid.heightCells);
    sample.info.origin_x_m = static_cast<float>(grid.originXM);
    sample.info.origin_y_m = static_cast<float>(grid.originYM);
    const auto used = static_cast<size_t>(grid.widthCells) * static_cast<size_t>(grid.heightCells);
    const auto previous = static_cast<size_t>(std::max(previousCells, 0));
    copyLayer(grid.classId, sample.class_id, used, previous);
    copyLayer(grid.confidence, sample.confidence, used, previous);
    copyLayer(grid.heightM, sample.height_m, used, previous);
    copyLayer(grid.cost, sample.cost, used, previous);
}

void copyHealth(const Health& health, canopy_msg_Health& sample) {
    sample.fps = static_cast<float>(health.fps);
    sample.frames_captured = health.framesCaptured;
    sample.frames_processed = health.framesProcessed;
    sample.frames_published = health.framesPublished;
    sample.drops_ring_full = health.dropsRingFull();
    sample.drops_no_frame_slot = health.dropsNoFrameSlot;
    sample.drops_no_map_slot = health.dropsNoMapSlot;
    sample.drops_stale = health.dropsStale;
    sample.duplicate_writers = health.duplicateWriters;
    sample.source_faults = health.sourceFaults;
    sample.deadline_misses = health.deadlineMisses;
    for (size_t i = 0; i < health.stages.size(); ++i) {
        const LatencySummary& stage = health.stages[i];
        sample.stages[i].p50_us = toClampedUs(stage.p50Ns);
        sample.stages[i].p99_us = toClampedUs(stage.p99Ns);
        sample.stages[i].max_us = toClampedUs(stage.maxNs);
    }
    sample.source_state = toWire(health.sourceState);
    copyName(sample.stalled_stage, health.stalledStage);
    sample.camera_gain_db = health.cameraGainDb;
    sample.camera_shutter_ms = health.cameraShutterMs;
    sample.camera_temperature_c = health.cameraTemperatureC;
}

void copyDeadlineMiss(const DeadlineMissInfo& miss, canopy_msg_DeadlineMiss& sample) {
    sample.frame_sequence = miss.frameSequence;
    copyName(sample.stage, stageName(miss.stage));
    sample.lateness_us = toClampedUs(miss.latenessNs);
    sample.end_to_end_us = toClampedUs(miss.endToEndNs);
    sample.deadline_us = toClampedUs(miss.deadlineNs);
    for (int i = 0; i < kStageCount; ++i) {
        sample.stage_us[i] = toClampedUs(miss.stageNs[static_cast<size_t>(i)]);
    }
}

void readDeadlineMiss(const canopy_msg_DeadlineMiss& sample, ReceivedDeadlineMiss& out) {
    readHeader(sample.header, out.header);
    out.frameSequence = sample.frame_sequence;
    out.stage = readName(sample.stage);
    out.latenessNs = static_cast<int64_t>(sample.lateness_us) * kNsPerUs;
    out.endToEndNs = static_cast<int64_t>(sample.end_to_end_us) * kNsPerUs;
    out.deadlineNs = static_cast<int64_t>(sample.deadline_us) * kNsPerUs;
    for (int i = 0; i < kStageCount; ++i) {
        out.stageNs[static_cast<size_t>(i)] = static_cast<int64_t>(sample.stage_us[i]) * kNsPerUs;
    }
}

void initRosGrid(nav_msgs_msg_dds__OccupancyGrid_& sample, char* frameId, int8_t* data,
                 uint32_t capacity) {
    std::memset(&sample, 0, sizeof(sample));
    sample.header.frame_id = frameId;
    sample.info.origin.orientation.w = 1.0;  // identity: map axes are the vehicle's
    sample.data._buffer = data;
    sample.data._maximum = capacity;
    sample.data._release = false;
}

void copyRosGrid(const algo::TerrainGrid& grid, int64_t stampRealtimeNs,
                 nav_msgs_msg_dds__OccupancyGrid_& sample) {
    const int64_t clampedNs = std::max<int64_t>(stampRealtimeNs, 0);
    sample.header.stamp.sec = static_cast<int32_t>(clampedNs / kNsPerS);
    sample.header.stamp.nanosec = static_cast<uint32_t>(clampedNs % kNsPerS);
    sample.info.map_load_time = sample.header.stamp;  // the map is rebuilt every frame
    // The TerrainMap's float geometry, so both topics place the grid alike.
    sample.info.resolution = static_cast<float>(grid.cellM);
    sample.info.width = static_cast<uint32_t>(grid.heightCells);
    sample.info.height = static_cast<uint32_t>(grid.widthCells);
    sample.info.origin.position.x = static_cast<double>(static_cast<float>(grid.originXM));
    sample.info.origin.position.y = static_cast<double>(static_cast<float>(grid.originYM));
    sample.info.origin.position.z = 0.0;
    const auto rows = static_cast<size_t>(grid.heightCells);  // ours, along x
    const auto cols = static_cast<size_t>(grid.widthCells);   // ours, along y
    int8_t* out = sample.data._buffer;
    for (size_t row = 0; row < rows; ++row) {
        const int8_t* in = grid.cost.data() + row * cols;
        for (size_t col = 0; col < cols; ++col) {
            out[row + col * rows] = in[col];
        }
    }
    sample.data._length = static_cast<uint32_t>(rows * cols);
}

void readRosGrid(const nav_msgs_msg_dds__OccupancyGrid_& sample, ReceivedRosGrid& out) {
    out.stampRealtimeNs =
        static_cast<int64_t>(sample.header.stamp.sec) * kNsPerS + sample.header.stamp.nanosec;
    out.frameId = sample.header.frame_id != nullptr ? sample.header.frame_id : "";
    out.resolutionM = sample.info.resolution;
    out.width = sample.info.width;
    out.height = sample.info.height;
    out.originXM = sample.info.origin.position.x;
    out.originYM = sample.info.origin.position.y;
    out.data.assign(sample.data._buffer, sample.data._buffer + sample.data._length);
}

void copyObstacles(const ObstacleListInfo& list, canopy_msg_ObstacleList& sample) {
    const int trunks = clampCount(list.trunkCount, kMaxTrunks);
    sample.trunk_count = static_cast<uint32_t>(trunks);
    for (int i = 0; i < kMaxTrunks; ++i) {
        const TrunkInfo t = i < trunks ? list.trunks[static_cast<size_t>(i)] : TrunkInfo{};
        sample.trunks[i] = {t.xM,          t.yM,         t.diameterM, t.rangeM,
                            t.rangeSigmaM, t.bearingDeg, t.tiltDeg,   t.confidence};
    }
    const int obstacles = clampCount(list.obstacleCount, kMaxObstacles);
    sample.obstacle_count = static_cast<uint32_t>(obstacles);
    sample.obstacles_dropped = list.obstaclesDropped;
    for (int i = 0; i < kMaxObstacles; ++i) {
        const ObstacleInfo o =
            i < obstacles ? list.obstacles[static_cast<size_t>(i)] : ObstacleInfo{};
        sample.obstacles[i] = {o.xM,    o.yM,    o.minXM,      o.maxXM,
                               o.minYM, o.maxYM, o.maxHeightM, o.cellCount};
    }
}

void readObstacles(const canopy_msg_ObstacleList& sample, ObstacleListInfo& out) {
    out.trunkCount = static_cast<int>(std::min<uint32_t>(sample.trunk_count, kMaxTrunks));
    for (int i = 0; i < out.trunkCount; ++i) {
        const canopy_msg_Trunk& t = sample.trunks[i];
        out.trunks[static_cast<size_t>(i)] = {t.x_m,      t.y_m,           t.diameter_m,
                                              t.range_m,  t.range_sigma_m, t.bearing_deg,
                                              t.tilt_deg, t.confidence};
    }
    out.obstacleCount = static_cast<int>(std::min<uint32_t>(sample.obstacle_count, kMaxObstacles));
    out.obstaclesDropped = sample.obstacles_dropped;
    for (int i = 0; i < out.obstacleCount; ++i) {
        const canopy_msg_Obstacle& o = sample.obstacles[i];
        out.obstacles[static_cast<size_t>(i)] = {
            o.x_m, o.y_m, o.min_x_m, o.max_x_m, o.min_y_m, o.max_y_m, o.max_height_m, o.cell_count};
    }
}

void copyWaterBodies(const WaterBodiesInfo& water, canopy_msg_WaterBodies& sample) {
    const int bodies = clampCount(water.bodyCount, kMaxWaterBodies);
    sample.body_count = static_cast<uint32_t>(bodies);
    for (int i = 0; i < kMaxWaterBodies; ++i) {
        const WaterBodyInfo b = i < bodies ? water.bodies[static_cast<size_t>(i)] : WaterBodyInfo{};
        canopy_msg_WaterBody& out = sample.bodies[i];
        out.nearest_range_m = b.nearestRangeM;
        out.area_m2 = b.areaM2;
        out.confidence = b.confidence;
        const int vertices = clampCount(b.outlineCount, kMaxWaterOutline);
        out.outline_count = static_cast<uint32_t>(vertices);
        for (int v = 0; v < kMaxWaterOutline; ++v) {
            const bool used = v < vertices;
            out.outline_x_m[v] = used ? b.outlineXM[static_cast<size_t>(v)] : 0.0f;
            out.outline_y_m[v] = used ? b.outlineYM[static_cast<size_t>(v)] : 0.0f;
        }
    }
}

void readWaterBodies(const canopy_msg_WaterBodies& sample, WaterBodiesInfo& out) {
    out.bodyCount = static_cast<int>(std::min<uint32_t>(sample.body_count, kMaxWaterBodies));
    for (int i = 0; i < out.bodyCount; ++i) {
        const canopy_msg_WaterBody& b = sample.bodies[i];
        WaterBodyInfo& body = out.bodies[static_cast<size_t>(i)];
        body.nearestRangeM = b.nearest_range_m;
        body.areaM2 = b.area_m2;
        body.confidence = b.confidence;
        body.outlineCount = static_cast<int>(std::min<uint32_t>(b.outline_count, kMaxWaterOutline));
        for (int v = 0; v < body.outlineCount; ++v) {
            body.outlineXM[static_cast<size_t>(v)] = b.outline_x_m[v];
            body.outlineYM[static_cast<size_t>(v)] = b.outline_y_m[v];
        }
    }
}

uint32_t labelDecimation(int widthPx, int heightPx) {
    if (widthPx <= 0 || heightPx <= 0) {
        return 0;
    }
    for (int64_t d = 1;; ++d) {
        const int64_t w = (widthPx + d - 1) / d;
        const int64_t h = (heightPx + d - 1) / d;
        if (w * h <= kMaxLabelPixels) {
            return static_cast<uint32_t>(d);
        }
    }
}

bool copyLabelImage(const LabelImageView& view, canopy_msg_LabelImage& sample,
                    uint32_t previousPixels) {
    const uint32_t d = labelDecimation(view.widthPx, view.heightPx);
    if (d == 0 || view.classId == nullptr || view.rowStrideBytes < view.widthPx) {
        return false;
    }
    const auto w = static_cast<uint32_t>(view.widthPx + static_cast<int>(d) - 1) / d;
    const auto h = static_cast<uint32_t>(view.heightPx + static_cast<int>(d) - 1) / d;
    sample.width = w;
    sample.height = h;
    sample.decimation = d;
    for (uint32_t v = 0; v < h; ++v) {
        const uint8_t* row =
            view.classId + static_cast<size_t>(v * d) * static_cast<size_t>(view.rowStrideBytes);
        uint8_t* out = sample.class_id + static_cast<size_t>(v) * w;
        if (d == 1) {
            std::memcpy(out, row, w);
            continue;
        }
        for (uint32_t u = 0; u < w; ++u) {
            out[u] = row[static_cast<size_t>(u) * d];
        }
    }
    const size_t used = static_cast<size_t>(w) * h;
    if (previousPixels > used) {
        std::memset(sample.class_id + used, 0, previousPixels - used);
    }
    return true;
}

bool readLabelImage(const canopy_msg_LabelImage& sample, ReceivedLabelImage& out) {
    const uint64_t pixels = static_cast<uint64_t>(sample.width) * sample.height;
    if (pixels == 0 || pixels > static_cast<uint64_t>(kMaxLabelPixels)) {
        return false;
    }
    out.widthPx = sample.width;
    out.heightPx = sample.height;
    out.decimation = sample.decimation;
    out.classId.assign(sample.class_id, sample.class_id + pixels);
    return true;
}

void initMarkerArray(visualization_msgs_msg_dds__MarkerArray_& sample,
                     visualization_msgs_msg_dds__Marker_* markers, uint32_t capacity, char* frameId,
                     MarkerStrings& strings) {
    for (uint32_t i = 0; i < capacity; ++i) {
        visualization_msgs_msg_dds__Marker_& m = markers[i];
        std::memset(&m, 0, sizeof(m));
        m.header.frame_id = frameId;
        m.ns = strings.empty;
        m.pose.orientation.w = 1.0;
        m.texture_resource = strings.empty;
        m.texture.header.frame_id = strings.empty;
        m.texture.format = strings.empty;
        m.text = strings.empty;
        m.mesh_resource = strings.empty;
        m.mesh_file.filename = strings.empty;
    }
    std::memset(&sample, 0, sizeof(sample));
    sample.markers._buffer = markers;
    sample.markers._maximum = capacity;
    sample.markers._release = false;
}

namespace {

void setMarker(visualization_msgs_msg_dds__Marker_& m,
               const builtin_interfaces_msg_dds__Time_& stamp, int64_t lifetimeNs, char* ns,
               int32_t id, int32_t type) {
    m.header.stamp = stamp;
    m.ns = ns;
    m.id = id;
    m.type = type;
    m.action = kMarkerAdd;
    m.lifetime.sec = static_cast<int32_t>(lifetimeNs / kNsPerS);
    m.lifetime.nanosec = static_cast<uint32_t>(lifetimeNs % kNsPerS);
}

void setColour(std_msgs_msg_dds__ColorRGBA_& colour, const float (&rgba)[4]) {
    colour = {rgba[0], rgba[1], rgba[2], rgba[3]};
}

}  // namespace

void copyMarkers(const ObstacleListInfo& list, int64_t stampRealtimeNs, int64_t lifetimeNs,
                 MarkerStrings& strings, visualization_msgs_msg_dds__MarkerArray_& sample) {
    visualization_msgs_msg_dds__Marker_* markers = sample.markers._buffer;
    builtin_interfaces_msg_dds__Time_ stamp{};
    setRosStamp(stamp, stampRealtimeNs);
    setMarker(markers[0], stamp, 0, strings.empty, 0, 0);
    markers[0].action = kMarkerDeleteAll;  // markers of the previous frame go
    uint32_t n = 1;
    for (int i = 0; i < clampCount(list.trunkCount, kMaxTrunks); ++i, ++n) {
        const TrunkInfo& t = list.trunks[static_cast<size_t>(i)];
        visualization_msgs_msg_dds__Marker_& m = markers[n];
        setMarker(m, stamp, lifetimeNs, strings.trunks, i, kMarkerCylinder);
        const auto diameterM = static_cast<double>(t.diameterM);
        m.pose.position = {static_cast<double>(t.xM), static_cast<double>(t.yM),
                           kTrunkMarkerHeightM / 2.0};
        m.scale = {diameterM, diameterM, kTrunkMarkerHeightM};
        setColour(m.color, kTrunkColour);
    }
    for (int i = 0; i < clampCount(list.obstacleCount, kMaxObstacles); ++i, ++n) {
        const ObstacleInfo& o = list.obstacles[static_cast<size_t>(i)];
        visualization_msgs_msg_dds__Marker_& m = markers[n];
        setMarker(m, stamp, lifetimeNs, strings.obstacles, i, kMarkerCube);
        const double heightM =
            std::max(static_cast<double>(o.maxHeightM), kMinObstacleMarkerHeightM);
        m.pose.position = {static_cast<double>(o.minXM + o.maxXM) / 2.0,
                           static_cast<double>(o.minYM + o.maxYM) / 2.0, heightM / 2.0};
        m.scale = {static_cast<double>(o.maxXM - o.minXM), static_cast<double>(o.maxYM - o.minYM),
                   heightM};
        setColour(m.color, kObstacleColour);
    }
    sample.markers._length = n;
}

void readMarkers(const visualization_msgs_msg_dds__MarkerArray_& sample, ReceivedRosMarkers& out) {
    out.markers.resize(sample.markers._length);
    for (uint32_t i = 0; i < sample.markers._length; ++i) {
        const visualization_msgs_msg_dds__Marker_& m = sample.markers._buffer[i];
        RosMarker& r = out.markers[i];
        r.ns = m.ns != nullptr ? m.ns : "";
        r.id = m.id;
        r.type = m.type;
        r.action = m.action;
        r.position[0] = m.pose.position.x;
        r.position[1] = m.pose.position.y;
        r.position[2] = m.pose.position.z;
        r.orientationW = m.pose.orientation.w;
        r.scale[0] = m.scale.x;
        r.scale[1] = m.scale.y;
        r.scale[2] = m.scale.z;
        r.color[0] = m.color.r;
        r.color[1] = m.color.g;
        r.color[2] = m.color.b;
        r.color[3] = m.color.a;
        r.lifetimeNs = static_cast<int64_t>(m.lifetime.sec) * kNsPerS + m.lifetime.nanosec;
    }
    out.stampRealtimeNs = 0;
    out.frameId.clear();
    if (sample.markers._length > 0) {
        const auto& header = sample.markers._buffer[0].header;
        out.stampRealtimeNs =
            static_cast<int64_t>(header.stamp.sec) * kNsPerS + header.stamp.nanosec;
        out.frameId = header.frame_id != nullptr ? header.frame_id : "";
    }
}

void readHeader(const canopy_msg_Header& header, SampleHeader& out) {
    out.stampRealtimeNs = static_cast<int64_t>(header.stamp.sec) * kNsPerS + header.stamp.nanosec;
    out.frameId = readName(header.frame_id);
    out.sensorId = header.sensor_id;
    out.sequence = header.sequence_number;
    out.captureToPublishNs = static_cast<int64_t>(header.capture_to_publish_us) * kNsPerUs;
}

bool readMap(const canopy_msg_TerrainMap& sample, algo::TerrainGrid& grid) {
    const uint64_t cells = static_cast<uint64_t>(sample.info.width) * sample.info.height;
    if (cells == 0 || cells > static_cast<uint64_t>(kMaxMapCells)) {
        return false;
    }
    grid.widthCells = static_cast<int>(sample.info.width);
    grid.heightCells = static_cast<int>(sample.info.height);
    grid.cellM = static_cast<double>(sample.info.resolution_m);
    grid.originXM = static_cast<double>(sample.info.origin_x_m);
    grid.originYM = static_cast<double>(sample.info.origin_y_m);
    // assign() reuses the vectors' capacity: no allocation for a same-size grid.
    grid.classId.assign(sample.class_id, sample.class_id + cells);
    grid.confidence.assign(sample.confidence, sample.confidence + cells);
    grid.heightM.assign(sample.height_m, sample.height_m + cells);
    grid.cost.assign(sample.cost, sample.cost + cells);
    grid.observations.clear();
    return true;
}

void readHealth(const canopy_msg_Health& sample, Health& out) {
    out = Health{};
    out.fps = static_cast<double>(sample.fps);
    out.framesCaptured = sample.frames_captured;
    out.framesProcessed = sample.frames_processed;
    out.framesPublished = sample.frames_published;
    out.dropsNoFrameSlot = sample.drops_no_frame_slot;
    out.dropsNoMapSlot = sample.drops_no_map_slot;
    out.dropsStale = sample.drops_stale;
    out.duplicateWriters = sample.duplicate_writers;
    out.sourceFaults = sample.source_faults;
    out.deadlineMisses = sample.deadline_misses;
    for (size_t i = 0; i < out.stages.size(); ++i) {
        LatencySummary& stage = out.stages[i];
        stage.p50Ns = static_cast<int64_t>(nsFromUs(sample.stages[i].p50_us));
        stage.p99Ns = static_cast<int64_t>(nsFromUs(sample.stages[i].p99_us));
        stage.maxNs = static_cast<int64_t>(nsFromUs(sample.stages[i].max_us));
    }
    out.sourceState = fromWire(sample.source_state);
    copyName(out.stalledStage, sample.stalled_stage);
    out.cameraGainDb = sample.camera_gain_db;
    out.cameraShutterMs = sample.camera_shutter_ms;
    out.cameraTemperatureC = sample.camera_temperature_c;
}

}  // namespace canopy::dds::wire
