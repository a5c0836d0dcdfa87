// Groups the obstacle cells (class obstacle) of a TerrainGrid into
// 4-connected components (ComponentGrower): centroid, outer extent and
// highest point of each, in the grid's (vehicle) frame. The planner gets
// them beside the map (DDS ObstacleList). No specks: a group whose larger
// horizontal extent (cell edge to cell edge, along x or y) is under
// minSizeM (GridParams::minObstacleSizeM) is not a hazard: it is left out
// of the list and its cells become unknown (class, confidence 0, cost -1),
// so list and map agree. Only real groups count towards kMaxObstacles.
//
// Runs on the perception thread, in the pipeline after the map. The work
// buffers are sized once by create(); extract() does not allocate.
#pragma once

#include <cstdint>
#include <vector>

#include "canopy/algo/connected_components.h"
#include "canopy/algo/pipeline.h"
#include "canopy/algo/terrain_grid.h"

namespace canopy::algo {

class ObstacleClusterer {
  public:
    ObstacleClusterer() = default;
    // maxCells: the largest grid extract() will take; minSizeM: metres.
    ObstacleClusterer(int maxCells, double minSizeM);

    // Fills `out` in row-major scan order (nearest row first); groups beyond
    // kMaxObstacles are only counted, specks are counted and cleared from
    // the grid. False (out emptied) if the grid has more than maxCells
    // cells or its layers are short.
    bool extract(TerrainGrid& grid, ObstacleGroups& out);

  private:
    struct Group;
    bool isSpeck(const TerrainGrid& grid, const Group& group) const;
    void clearSpeck(TerrainGrid& grid) const;
    void addCell(const TerrainGrid& grid, int cell, Group& group) const;
    static ObstacleGroup toObstacle(const TerrainGrid& grid, const Group& group);

    double minSizeM_ = 0.0;
    std::vector<uint8_t> taken_;  // one flag per cell, cleared per frame
    ComponentGrower components_;
};

}  // namespace canopy::algo
