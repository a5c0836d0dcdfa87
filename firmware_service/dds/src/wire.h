// Conversion between our C++ types and the idlc-generated wire samples
// (private to canopy_dds). No allocation on the write side.
#pragma once

#include <cstdint>
#include <string>

#include "canopy.h"
#include "canopy/algo/terrain_grid.h"
#include "canopy/dds/types.h"
#include "ros2_nav_msgs.h"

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
void copyHealth(const HealthInfo& health, canopy_msg_Health& sample);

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

void readHeader(const canopy_msg_Header& header, SampleHeader& out);
// False if the sample's width x height is out of range.
bool readMap(const canopy_msg_TerrainMap& sample, algo::TerrainGrid& grid);
void readHealth(const canopy_msg_Health& sample, HealthInfo& out);

}  // namespace canopy::dds::wire
