// Colour rendering of a TerrainGrid for canopy-view (and anyone who wants a
// picture of a map): forward is up, left is left, the vehicle at the origin.
#pragma once

#include <opencv2/core.hpp>

#include "canopy/algo/terrain_grid.h"
#include "canopy/dds/types.h"

namespace canopy::dds {

inline constexpr int kMapImagePxPerCell = 4;

// BGR image, kMapImagePxPerCell pixels per cell. Unknown cells grey, known
// cells green (cost 0) to red (cost 100), water blue and trunks brown
// whatever their cost, dark lines every metre, a white vehicle triangle at
// (x 0, y 0) pointing forward.
cv::Mat renderMap(const algo::TerrainGrid& grid);

// Draws the objects of one frame over an image from renderMap(): trunks as
// filled circles of their diameter (at least a few pixels), obstacle groups
// as their extent's rectangle, water outlines as closed polylines.
void drawObjects(const algo::TerrainGrid& grid, const ObstacleListInfo* obstacles,
                 const WaterBodiesInfo* water, cv::Mat& image);

// BGR picture of a label image: each class in its map colour (unknown grey,
// ground green, obstacle red), scaled back up by its decimation.
cv::Mat renderLabels(const ReceivedLabelImage& labels);

// Colour of one cell (exposed for tests).
cv::Vec3b cellColour(uint8_t classId, int8_t cost);

}  // namespace canopy::dds
