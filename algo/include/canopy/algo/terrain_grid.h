// The vehicle-frame terrain grid: what the planner receives.
//
// Frame: x forward, y left, z up, origin on the ground below the camera.
// Cell (row, col): row along x from originXM, col along y from originYM;
// index = row * widthCells + col, as nav_msgs/OccupancyGrid (row-major,
// origin at the cell with the smallest x and y). cellAt(), cellIndex() and
// cellCentre() are the one place that arithmetic is written.
// The geometry is held in double, the precision the mapper indexes in; the
// wire narrows it to float once, in the DDS adapter.
// Storage is allocated once by allocate(); per-frame code only writes into it.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

namespace canopy::algo {

struct TerrainGrid {
    int widthCells = 0;   // along y
    int heightCells = 0;  // along x
    double cellM = 0.1;
    double originXM = 0.0;    // x of the cell edge at row 0
    double originYM = -10.0;  // y of the cell edge at col 0

    std::vector<uint8_t> classId;        // ClassId of the cell (majority of its pixels)
    std::vector<uint8_t> confidence;     // 0-255
    std::vector<float> heightM;          // max height above the fitted ground, metres
    std::vector<uint16_t> observations;  // pixels that fell in the cell this frame
    std::vector<int8_t> cost;            // 0-100 traversal cost, -1 unknown

    struct Point {
        double xM = 0.0;
        double yM = 0.0;
    };

    void allocate(int width, int height) {
        widthCells = width;
        heightCells = height;
        const auto n = static_cast<size_t>(width) * static_cast<size_t>(height);
        classId.assign(n, 0);
        confidence.assign(n, 0);
        heightM.assign(n, 0.0f);
        observations.assign(n, 0);
        cost.assign(n, -1);
    }
    size_t cellCount() const { return classId.size(); }

    // The cell holding the point (cell edges belong to the cell above
    // them), or nothing outside the grid. Frame path: no allocation.
    std::optional<int> cellAt(double xM, double yM) const {
        const double inverseCell = 1.0 / cellM;
        const double row = (xM - originXM) * inverseCell;
        const double col = (yM - originYM) * inverseCell;
        if (!(row >= 0.0 && row < heightCells && col >= 0.0 && col < widthCells))
            return std::nullopt;
        return cellIndex(static_cast<int>(row), static_cast<int>(col));  // >= 0: truncation = floor
    }
    int cellIndex(int row, int col) const { return row * widthCells + col; }
    int rowOf(int cell) const { return cell / widthCells; }
    int colOf(int cell) const { return cell % widthCells; }
    Point cellCentre(int cell) const {
        return {originXM + (rowOf(cell) + 0.5) * cellM, originYM + (colOf(cell) + 0.5) * cellM};
    }
};

}  // namespace canopy::algo
