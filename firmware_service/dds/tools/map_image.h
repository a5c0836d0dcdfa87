// Colour rendering of a TerrainGrid for canopy-view (and anyone who wants a
// picture of a map): forward is up, left is left, the vehicle at the origin.
#pragma once

#include <opencv2/core.hpp>

#include "canopy/algo/terrain_grid.h"

namespace canopy::dds {

inline constexpr int kMapImagePxPerCell = 4;

// BGR image, kMapImagePxPerCell pixels per cell. Unknown cells grey, known
// cells green (cost 0) to red (cost 100), water blue and trunks brown
// whatever their cost, dark lines every metre, a white vehicle triangle at
// (x 0, y 0) pointing forward.
cv::Mat renderMap(const algo::TerrainGrid& grid);

// Colour of one cell (exposed for tests).
cv::Vec3b cellColour(uint8_t classId, int8_t cost);

}  // namespace canopy::dds
