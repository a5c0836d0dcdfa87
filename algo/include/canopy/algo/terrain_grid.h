// The vehicle-frame terrain grid: what the planner receives.
//
// Frame: x forward, y left, z up, origin on the ground below the camera.
// Cell (row, col): row along x from xMinM, col along y from yMinM; index
// = row * widthCells + col, as nav_msgs/OccupancyGrid (row-major, origin at
// the cell with the smallest x and y).
// Storage is allocated once by allocate(); per-frame code only writes into it.
#pragma once

#include <cstdint>
#include <vector>

namespace canopy::algo {

struct TerrainGrid {
    int widthCells = 0;   // along y
    int heightCells = 0;  // along x
    float cellM = 0.1f;
    float originXM = 0.0f;    // x of the cell edge at row 0
    float originYM = -10.0f;  // y of the cell edge at col 0

    std::vector<uint8_t> classId;        // ClassId of the cell (majority of its pixels)
    std::vector<uint8_t> confidence;     // 0-255
    std::vector<float> heightM;          // max height above the fitted ground, metres
    std::vector<uint16_t> observations;  // pixels that fell in the cell this frame
    std::vector<int8_t> cost;            // 0-100 traversal cost, -1 unknown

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
};

}  // namespace canopy::algo
