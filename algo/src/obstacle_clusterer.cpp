// ObstacleClusterer (see obstacle_clusterer.h).
#include "canopy/algo/obstacle_clusterer.h"

#include <algorithm>
#include <cstring>
#include <limits>

#include "canopy/algo/grid_mapper.h"
#include "canopy/common/class_ids.h"

namespace canopy::algo {

// Running totals of one group of cells while it grows.
struct ObstacleClusterer::Group {
    int64_t rowSum = 0;
    int64_t colSum = 0;
    int minRow = std::numeric_limits<int>::max();
    int maxRow = -1;
    int minCol = std::numeric_limits<int>::max();
    int maxCol = -1;
    float maxHeightM = 0.0f;
    uint32_t cells = 0;
};

ObstacleClusterer::ObstacleClusterer(int maxCells, double minSizeM)
    : minSizeM_(minSizeM),
      taken_(static_cast<size_t>(std::max(maxCells, 0))),
      components_(static_cast<size_t>(std::max(maxCells, 0))) {}

bool ObstacleClusterer::extract(TerrainGrid& grid, ObstacleGroups& out) {
    out.count = 0;
    out.dropped = 0;
    out.specks = 0;
    const int64_t cells = static_cast<int64_t>(grid.widthCells) * grid.heightCells;
    if (cells <= 0 || cells > static_cast<int64_t>(taken_.size()) ||
        grid.classId.size() < static_cast<size_t>(cells) ||
        grid.heightM.size() < static_cast<size_t>(cells)) {
        return false;
    }
    std::memset(taken_.data(), 0, static_cast<size_t>(cells));
    const uint8_t obstacle = toByte(ClassId::kObstacle);
    const auto claim = [&](int cell) {
        const auto at = static_cast<size_t>(cell);
        if (taken_[at] != 0 || grid.classId[at] != obstacle) return false;
        taken_[at] = 1;
        return true;
    };
    for (int seed = 0; seed < static_cast<int>(cells); ++seed) {
        if (!claim(seed)) continue;
        Group group;
        components_.grow4(seed, grid.widthCells, 0, grid.heightCells, claim,
                          [&](int cell) { addCell(grid, cell, group); });
        if (isSpeck(grid, group)) {
            clearSpeck(grid);
            ++out.specks;
            continue;
        }
        if (out.count >= kMaxObstacles) {
            ++out.dropped;
            continue;
        }
        out.groups[static_cast<size_t>(out.count++)] = toObstacle(grid, group);
    }
    return true;
}

// The group's larger horizontal extent, cell edges to cell edges.
bool ObstacleClusterer::isSpeck(const TerrainGrid& grid, const Group& group) const {
    const int extentCells = std::max(group.maxRow - group.minRow, group.maxCol - group.minCol) + 1;
    return static_cast<double>(extentCells) * grid.cellM < minSizeM_;
}

// A speck is no hazard, and no ground either: its cells become unknown.
void ObstacleClusterer::clearSpeck(TerrainGrid& grid) const {
    for (const int cell : components_.members()) {
        const auto at = static_cast<size_t>(cell);
        grid.classId[at] = toByte(ClassId::kUnknown);
        grid.confidence[at] = 0;
        grid.cost[at] = kCostUnknown;
    }
}

void ObstacleClusterer::addCell(const TerrainGrid& grid, int cell, Group& group) const {
    const int row = grid.rowOf(cell);
    const int col = grid.colOf(cell);
    group.rowSum += row;
    group.colSum += col;
    group.minRow = std::min(group.minRow, row);
    group.maxRow = std::max(group.maxRow, row);
    group.minCol = std::min(group.minCol, col);
    group.maxCol = std::max(group.maxCol, col);
    group.maxHeightM = std::max(group.maxHeightM, grid.heightM[static_cast<size_t>(cell)]);
    ++group.cells;
}

// In the wire's float geometry (the grid as the planner receives it), so the
// groups sit exactly on the published cells.
ObstacleGroup ObstacleClusterer::toObstacle(const TerrainGrid& grid, const Group& group) {
    const auto cellM = static_cast<float>(grid.cellM);
    const auto originXM = static_cast<float>(grid.originXM);
    const auto originYM = static_cast<float>(grid.originYM);
    const auto cellMD = static_cast<double>(cellM);
    const auto n = static_cast<double>(group.cells);
    ObstacleGroup o;
    // Cell centres: + half a cell from the cell's lower edge.
    o.xM = originXM + static_cast<float>((static_cast<double>(group.rowSum) / n + 0.5) * cellMD);
    o.yM = originYM + static_cast<float>((static_cast<double>(group.colSum) / n + 0.5) * cellMD);
    o.minXM = originXM + static_cast<float>(group.minRow) * cellM;
    o.maxXM = originXM + static_cast<float>(group.maxRow + 1) * cellM;
    o.minYM = originYM + static_cast<float>(group.minCol) * cellM;
    o.maxYM = originYM + static_cast<float>(group.maxCol + 1) * cellM;
    o.maxHeightM = group.maxHeightM;
    o.cellCount = group.cells;
    return o;
}

}  // namespace canopy::algo
