// Projects labelled pixels into the vehicle-frame TerrainGrid (see
// terrain_grid.h for the frame and the cell layout).
//
// Per cell: class by majority, except that obstacle/trunk pixels win over
// ground from GridParams::minObstaclePixels on (a rock is small); confidence
// is the mean pixel confidence of the winning class; heightM the highest
// point above ground (the plane), except in an obstacle cell whose obstacle
// pixels all lie below it (a ditch bottom, the ground beyond a drop-off, see
// labeler.h): there the lowest, a negative height; cost 0 ground, 100 obstacle/trunk/water, -1
// unknown (nav_msgs/OccupancyGrid). Far away, consecutive image rows land several cells apart along
// x; the cells between two vertically adjacent ground pixels of one image column (at most fillGapM
// apart) get a ground vote so the map has no stripes. Such cells have class ground and cost 0 but
// observations 0.
//
// Frame path: create() and prepare() allocate; update() only writes.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/algo/ground_geometry.h"
#include "canopy/algo/pipeline.h"
#include "canopy/algo/terrain_grid.h"
#include "canopy/common/result.h"

namespace canopy::algo {

inline constexpr int8_t kCostFree = 0;
inline constexpr int8_t kCostLethal = 100;
inline constexpr int8_t kCostUnknown = -1;

class GridMapper {
  public:
    // imageWidthPx sizes the per-column state of the gap fill.
    static Result<GridMapper> create(const GridParams& params, int imageWidthPx);
    static Status validate(const GridParams& params);

    // Sizes a grid for these params (start-up).
    void prepare(TerrainGrid& grid) const;

    // Clears the grid and fills it from this frame's labels.
    void update(const cv::Mat& labels, const cv::Mat& confidence, const cv::Mat& disparityPx,
                const GroundGeometry& geometry, TerrainGrid& grid);

    int widthCells() const { return widthCells_; }
    int heightCells() const { return heightCells_; }

  private:
    GridMapper() = default;
    void clear(TerrainGrid& grid);
    void accumulate(int cell, uint8_t label, uint8_t confidence, float heightM, TerrainGrid& grid);
    void fillGroundGap(const TerrainGrid& grid, int fromCell, int toCell, uint8_t confidence);
    void finalize(TerrainGrid& grid) const;

    GridParams params_;
    int widthCells_ = 0;
    int heightCells_ = 0;
    // Per-cell scratch, indexed like the grid. Class slots: ground, trunk, water, obstacle.
    std::vector<std::array<uint16_t, 4>> classCount_;
    std::vector<std::array<uint32_t, 4>> confidenceSum_;
    // Heights of the obstacle-labelled pixels, metres: negative obstacles.
    struct HeightRange {
        float lowM = std::numeric_limits<float>::max();
        float highM = std::numeric_limits<float>::lowest();
    };
    std::vector<HeightRange> obstacleHeightM_;
    // Gap fill: per image column, the cell of the ground pixel one row up
    // (-1: that pixel was not mapped ground).
    std::vector<int> previousGroundCell_;
    int maxFillCells_ = 0;
};

}  // namespace canopy::algo
