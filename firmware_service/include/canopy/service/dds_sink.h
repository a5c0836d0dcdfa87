// MapSink over the DDS adapter (firmware_service/dds): converts the engine's
// plain data to the wire mirrors and publishes, per frame, the map, the
// object lists (trunks + obstacle-cell groups, water bodies) and, if
// enabled, the label image. Publish thread only (after create()).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "canopy/algo/terrain_grid.h"
#include "canopy/common/result.h"
#include "canopy/dds/types.h"
#include "canopy/service/config.h"
#include "canopy/service/engine.h"

namespace canopy::service {

// Logs a warning (start-up thread) when dds.shared_memory is on but
// iox-roudi is not running, and falls back to the network.
// sourceFps: the source's frame rate, for the map writer's DEADLINE QoS.
Result<std::unique_ptr<MapSink>> makeDdsSink(const ServiceConfig& config, double sourceFps);

// What makeDdsSink checks before it opens a participant (canopyd
// --check-config runs it alone): the [dds] names, the grid against the wire's
// cell capacity, and the Cyclone configuration in $CYCLONEDDS_URI.
Status checkDdsSink(const ServiceConfig& config, double sourceFps);

// Groups the obstacle cells (class 4) of a TerrainGrid into 4-connected
// components: centroid, outer extent and highest point of each, in the
// grid's (vehicle) frame. Runs on the publish thread: the work buffers are
// sized once by the constructor, extract() does not allocate.
class ObstacleClusterer {
  public:
    explicit ObstacleClusterer(int maxCells);

    // Fills list.obstacles / obstacleCount / obstaclesDropped in row-major
    // scan order (nearest row first); groups beyond kMaxObstacles are only
    // counted. False (list emptied) if the grid has more than maxCells cells.
    bool extract(const algo::TerrainGrid& grid, dds::ObstacleListInfo& list);

  private:
    struct Group;
    void grow(const algo::TerrainGrid& grid, int seed, Group& group);

    std::vector<uint8_t> visited_;  // one flag per cell, cleared per frame
    std::vector<int32_t> stack_;    // cells still to visit (each pushed once)
};

}  // namespace canopy::service
