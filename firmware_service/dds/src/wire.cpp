// Conversion between our C++ types and the wire samples.
#include "wire.h"

#include <algorithm>
#include <cstring>
#include <limits>

#include "canopy/common/clock.h"

namespace canopy::dds::wire {

namespace {

static_assert(kMaxMapCells == canopy_msg_MAX_MAP_CELLS, "types.h and canopy.idl disagree");
static_assert(kStageCount == canopy_msg_STAGE_COUNT, "types.h and canopy.idl disagree");

template <size_t N>
void copyName(char (&dst)[N], const char* src) {
    std::memset(dst, 0, N);
    std::strncpy(dst, src, N - 1);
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
    switch (state) {
        case SourceState::kStarting:
            return canopy_msg_SOURCE_STARTING;
        case SourceState::kRunning:
            return canopy_msg_SOURCE_RUNNING;
        case SourceState::kLost:
            return canopy_msg_SOURCE_LOST;
        case SourceState::kRecovering:
            return canopy_msg_SOURCE_RECOVERING;
        case SourceState::kEnded:
            return canopy_msg_SOURCE_ENDED;
    }
    return canopy_msg_SOURCE_STARTING;
}

SourceState fromWire(canopy_msg_SourceState state) {
    switch (state) {
        case canopy_msg_SOURCE_STARTING:
            return SourceState::kStarting;
        case canopy_msg_SOURCE_RUNNING:
            return SourceState::kRunning;
        case canopy_msg_SOURCE_LOST:
            return SourceState::kLost;
        case canopy_msg_SOURCE_RECOVERING:
            return SourceState::kRecovering;
        case canopy_msg_SOURCE_ENDED:
            return SourceState::kEnded;
    }
    return SourceState::kStarting;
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
    for (int i = 0; i < kStageCount; ++i) {
        copyName(sample.stages[i].name, kStageNames[static_cast<size_t>(i)]);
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
    sample.info.resolution_m = grid.cellM;
    sample.info.width = static_cast<uint32_t>(grid.widthCells);
    sample.info.height = static_cast<uint32_t>(grid.heightCells);
    sample.info.origin_x_m = grid.originXM;
    sample.info.origin_y_m = grid.originYM;
    const auto used = static_cast<size_t>(grid.widthCells) * static_cast<size_t>(grid.heightCells);
    const auto previous = static_cast<size_t>(std::max(previousCells, 0));
    copyLayer(grid.classId, sample.class_id, used, previous);
    copyLayer(grid.confidence, sample.confidence, used, previous);
    copyLayer(grid.heightM, sample.height_m, used, previous);
    copyLayer(grid.cost, sample.cost, used, previous);
}

void copyHealth(const HealthInfo& health, canopy_msg_Health& sample) {
    sample.fps = health.fps;
    sample.frames_captured = health.framesCaptured;
    sample.frames_processed = health.framesProcessed;
    sample.frames_published = health.framesPublished;
    sample.drops_ring_full = health.dropsRingFull;
    sample.source_faults = health.sourceFaults;
    sample.deadline_misses = health.deadlineMisses;
    for (int i = 0; i < kStageCount; ++i) {
        const StageLatency& stage = health.stages[static_cast<size_t>(i)];
        sample.stages[i].p50_us = stage.p50Us;
        sample.stages[i].p99_us = stage.p99Us;
        sample.stages[i].max_us = stage.maxUs;
    }
    sample.source_state = toWire(health.sourceState);
    copyName(sample.stalled_stage, health.stalledStage.c_str());
    sample.camera_gain_db = health.cameraGainDb;
    sample.camera_shutter_ms = health.cameraShutterMs;
    sample.camera_temperature_c = health.cameraTemperatureC;
}

void copyDeadlineMiss(const DeadlineMissInfo& miss, canopy_msg_DeadlineMiss& sample) {
    sample.frame_sequence = miss.frameSequence;
    copyName(sample.stage, toString(miss.stage));
    sample.lateness_us = toClampedUs(miss.latenessNs);
    sample.end_to_end_us = toClampedUs(miss.endToEndNs);
}

void readDeadlineMiss(const canopy_msg_DeadlineMiss& sample, ReceivedDeadlineMiss& out) {
    readHeader(sample.header, out.header);
    out.frameSequence = sample.frame_sequence;
    out.stage = readName(sample.stage);
    out.latenessNs = static_cast<int64_t>(sample.lateness_us) * kNsPerUs;
    out.endToEndNs = static_cast<int64_t>(sample.end_to_end_us) * kNsPerUs;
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
    sample.info.resolution = grid.cellM;
    sample.info.width = static_cast<uint32_t>(grid.heightCells);
    sample.info.height = static_cast<uint32_t>(grid.widthCells);
    sample.info.origin.position.x = static_cast<double>(grid.originXM);
    sample.info.origin.position.y = static_cast<double>(grid.originYM);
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
    grid.cellM = sample.info.resolution_m;
    grid.originXM = sample.info.origin_x_m;
    grid.originYM = sample.info.origin_y_m;
    // assign() reuses the vectors' capacity: no allocation for a same-size grid.
    grid.classId.assign(sample.class_id, sample.class_id + cells);
    grid.confidence.assign(sample.confidence, sample.confidence + cells);
    grid.heightM.assign(sample.height_m, sample.height_m + cells);
    grid.cost.assign(sample.cost, sample.cost + cells);
    grid.observations.clear();
    return true;
}

void readHealth(const canopy_msg_Health& sample, HealthInfo& out) {
    out.fps = sample.fps;
    out.framesCaptured = sample.frames_captured;
    out.framesProcessed = sample.frames_processed;
    out.framesPublished = sample.frames_published;
    out.dropsRingFull = sample.drops_ring_full;
    out.sourceFaults = sample.source_faults;
    out.deadlineMisses = sample.deadline_misses;
    for (int i = 0; i < kStageCount; ++i) {
        StageLatency& stage = out.stages[static_cast<size_t>(i)];
        stage.p50Us = sample.stages[i].p50_us;
        stage.p99Us = sample.stages[i].p99_us;
        stage.maxUs = sample.stages[i].max_us;
    }
    out.sourceState = fromWire(sample.source_state);
    out.stalledStage = readName(sample.stalled_stage);
    out.cameraGainDb = sample.camera_gain_db;
    out.cameraShutterMs = sample.camera_shutter_ms;
    out.cameraTemperatureC = sample.camera_temperature_c;
}

}  // namespace canopy::dds::wire
