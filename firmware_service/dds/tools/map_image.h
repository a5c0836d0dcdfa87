// Colour rendering of a TerrainGrid for canopy-view (and anyone who wants a
// picture of a map): forward is up, left is left, the vehicle at the origin.
#pragma once

#include <string>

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

// Where annotateMap() puts things, in pixels of its output. The map keeps
// its pixels at the top left; the colour key is a column to its right; the
// scale bar and the caption are a strip below both, so nothing covers the map.
struct MapImageLayout {
    cv::Size image;
    cv::Rect map;       // the renderMap() image, pixel for pixel
    cv::Rect legend;    // colour key: one swatch and name per colour drawn
    cv::Rect scaleBar;  // the bar itself: scaleBarM() long at the map's scale
    cv::Rect caption;   // UTC time of the map, sequence number, sensor id
};
MapImageLayout mapImageLayout(const algo::TerrainGrid& grid);

// Scale bar length in metres for a map `widthM` wide: the 1-2-5 value
// nearest (in ratio) to a fifth of the width.
double scaleBarM(double widthM);

// "2026-12-13 08:00:00.123 UTC  seq 42  sensor 3": the caption's text.
std::string mapCaption(const SampleHeader& header);

// The operator's picture: `map` (renderMap(), maybe with drawObjects())
// on a white canvas with a colour key, a scale bar in metres and the
// caption, laid out as mapImageLayout(grid). Deterministic.
cv::Mat annotateMap(const cv::Mat& map, const algo::TerrainGrid& grid, const SampleHeader& header);

}  // namespace canopy::dds
