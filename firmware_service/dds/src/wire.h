// Conversion between our C++ types and the idlc-generated wire samples
// (private to canopy_dds). No allocation on the write side.
#pragma once

#include <cstdint>
#include <string>

#include "canopy.h"
#include "canopy/algo/terrain_grid.h"
#include "canopy/dds/types.h"
#include "ros2_nav_msgs.h"
#include "ros2_visualization_msgs.h"

namespace canopy::dds::wire {

// Fields of the header that never change for one publisher (key, frame id).
void initHeader(canopy_msg_Header& header, uint32_t sensorId, const std::string& frameId);
// Stage names never change either.
void initHealth(canopy_msg_Health& sample);

void setStamp(canopy_msg_Header& header, int64_t realtimeNs, uint64_t sequence,
              int64_t captureToPublishNs);

// True if the grid fits a sample and its layers are consistently sized.
bool fits(const algo::TerrainGrid& grid);
// Copies the grid into `sample`; cells beyond the used area (up to
// previousCells) are cleared so the sample never carries stale data.
void copyGrid(const algo::TerrainGrid& grid, canopy_msg_TerrainMap& sample, int previousCells);
// The one conversion of the daemon's health to the wire: nanoseconds to
// clamped microseconds, the ring drops summed, the state enum cast.
void copyHealth(const Health& health, canopy_msg_Health& sample);

void copyDeadlineMiss(const DeadlineMissInfo& miss, canopy_msg_DeadlineMiss& sample);
void readDeadlineMiss(const canopy_msg_DeadlineMiss& sample, ReceivedDeadlineMiss& out);

// Points the ROS 2 grid sample at storage we own (frame id, a data buffer
// of `capacity` cells) and sets the identity orientation. Cyclone never
// frees them (_release false); they must outlive the sample.
void initRosGrid(nav_msgs_msg_dds__OccupancyGrid_& sample, char* frameId, int8_t* data,
                 uint32_t capacity);
// Fills the ROS 2 grid from the cost layer, no allocation. ROS rows run
// along the map frame's y, so the grid is transposed: ROS width = our
// heightCells (cells along x), data[ix + iy * width] = cost[ix * widthCells + iy].
void copyRosGrid(const algo::TerrainGrid& grid, int64_t stampRealtimeNs,
                 nav_msgs_msg_dds__OccupancyGrid_& sample);

void readRosGrid(const nav_msgs_msg_dds__OccupancyGrid_& sample, ReceivedRosGrid& out);

void copyObstacles(const ObstacleListInfo& list, canopy_msg_ObstacleList& sample);
void readObstacles(const canopy_msg_ObstacleList& sample, ObstacleListInfo& out);
void copyWaterBodies(const WaterBodiesInfo& water, canopy_msg_WaterBodies& sample);
void readWaterBodies(const canopy_msg_WaterBodies& sample, WaterBodiesInfo& out);

// Decimation that makes a width x height image fit MAX_LABEL_PIXELS; 0 if
// the size is not positive.
uint32_t labelDecimation(int widthPx, int heightPx);
// Copies (decimated) class ids; entries up to previousPixels beyond the
// used area are cleared. False (sample untouched) if the view is empty.
bool copyLabelImage(const LabelImageView& view, canopy_msg_LabelImage& sample,
                    uint32_t previousPixels);
// False if width x height is out of range.
bool readLabelImage(const canopy_msg_LabelImage& sample, ReceivedLabelImage& out);

// ROS 2 visualization_msgs/Marker constants (Marker.msg).
inline constexpr int32_t kMarkerCube = 1;
inline constexpr int32_t kMarkerCylinder = 3;
inline constexpr int32_t kMarkerAdd = 0;
inline constexpr int32_t kMarkerDeleteAll = 3;
// One DELETEALL, then every trunk and obstacle.
inline constexpr uint32_t kMaxMarkers = 1 + kMaxTrunks + kMaxObstacles;

// The strings the MarkerArray sample points at (Cyclone never frees them).
struct MarkerStrings {
    char empty[1] = {'\0'};
    char trunks[7] = {'t', 'r', 'u', 'n', 'k', 's', '\0'};
    char obstacles[10] = {'o', 'b', 's', 't', 'a', 'c', 'l', 'e', 's', '\0'};
};
// Points every string of `markers[0, capacity)` at `strings`/`frameId`,
// every sequence at nothing, and the array at `markers`.
void initMarkerArray(visualization_msgs_msg_dds__MarkerArray_& sample,
                     visualization_msgs_msg_dds__Marker_* markers, uint32_t capacity, char* frameId,
                     MarkerStrings& strings);
// DELETEALL + one CYLINDER per trunk + one CUBE per obstacle, no allocation.
void copyMarkers(const ObstacleListInfo& list, int64_t stampRealtimeNs, int64_t lifetimeNs,
                 MarkerStrings& strings, visualization_msgs_msg_dds__MarkerArray_& sample);
void readMarkers(const visualization_msgs_msg_dds__MarkerArray_& sample, ReceivedRosMarkers& out);

void readHeader(const canopy_msg_Header& header, SampleHeader& out);
// False if the sample's width x height is out of range.
bool readMap(const canopy_msg_TerrainMap& sample, algo::TerrainGrid& grid);
// The wire's fields into `out`; what the wire does not carry stays 0
// (canopy/common/health.h says which).
void readHealth(const canopy_msg_Health& sample, Health& out);

}  // namespace canopy::dds::wire
