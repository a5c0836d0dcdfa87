// Conversion between our C++ types and the idlc-generated wire samples
// (private to canopy_dds). No allocation on the write side.
#pragma once

#include <cstdint>
#include <string>

#include "canopy.h"
#include "canopy/algo/terrain_grid.h"
#include "canopy/dds/types.h"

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

void readHeader(const canopy_msg_Header& header, SampleHeader& out);
// False if the sample's width x height is out of range.
bool readMap(const canopy_msg_TerrainMap& sample, algo::TerrainGrid& grid);
void readHealth(const canopy_msg_Health& sample, HealthInfo& out);

}  // namespace canopy::dds::wire
