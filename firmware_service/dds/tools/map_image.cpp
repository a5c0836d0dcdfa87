// Colour rendering of a TerrainGrid.
#include "map_image.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <ctime>
#include <opencv2/imgproc.hpp>

#include "canopy/common/class_ids.h"
#include "canopy/common/clock.h"

namespace canopy::dds {

namespace {

const cv::Vec3b kUnknownBgr{128, 128, 128};
const cv::Vec3b kWaterBgr{220, 120, 30};
const cv::Vec3b kTrunkBgr{19, 69, 139};
const cv::Scalar kGridLineBgr{50, 50, 50};
const cv::Scalar kVehicleBgr{255, 255, 255};
constexpr double kFreeGreen = 200.0;  // G channel at cost 0
constexpr double kLethalRed = 255.0;  // R channel at cost 100
constexpr double kMaxCost = 100.0;
constexpr double kGridLineSpacingM = 1.0;
constexpr int kVehicleHalfWidthPx = 8;
constexpr int kVehicleLengthPx = 16;
const cv::Scalar kTrunkMarkBgr{0, 200, 255};     // yellow-orange: stands out on brown cells
const cv::Scalar kObstacleMarkBgr{255, 0, 255};  // magenta
const cv::Scalar kWaterMarkBgr{255, 255, 0};     // cyan
constexpr int kMinTrunkRadiusPx = 3;
constexpr int kOutlineThicknessPx = 2;
const cv::Vec3b kGroundBgr{0, 200, 0};
const cv::Vec3b kObstacleBgr{0, 0, 255};

// Image pixel of a vehicle-frame point: rows grow towards -x, columns towards -y.
cv::Point toPixel(const algo::TerrainGrid& grid, double xM, double yM) {
    const double row = (xM - grid.originXM) / grid.cellM;
    const double col = (yM - grid.originYM) / grid.cellM;
    return {static_cast<int>(std::lround((grid.widthCells - col) * kMapImagePxPerCell)),
            static_cast<int>(std::lround((grid.heightCells - row) * kMapImagePxPerCell))};
}

// Positions on the wire are float; the conversion to double is exact.
cv::Point toPixel(const algo::TerrainGrid& grid, float xM, float yM) {
    return toPixel(grid, static_cast<double>(xM), static_cast<double>(yM));
}

// One pixel per cell, flipped so forward is up and left is left, then scaled.
cv::Mat drawCells(const algo::TerrainGrid& grid) {
    cv::Mat cells(grid.heightCells, grid.widthCells, CV_8UC3);
    for (int row = 0; row < grid.heightCells; ++row) {
        auto* out = cells.ptr<cv::Vec3b>(grid.heightCells - 1 - row);
        for (int col = 0; col < grid.widthCells; ++col) {
            const auto i = static_cast<size_t>(grid.cellIndex(row, col));
            out[grid.widthCells - 1 - col] = cellColour(grid.classId[i], grid.cost[i]);
        }
    }
    cv::Mat image;
    cv::resize(cells, image, {}, kMapImagePxPerCell, kMapImagePxPerCell, cv::INTER_NEAREST);
    return image;
}

void drawGridLines(const algo::TerrainGrid& grid, cv::Mat& image) {
    const double cellM = grid.cellM;
    const double xMinM = grid.originXM;
    const double yMinM = grid.originYM;
    const double xMaxM = xMinM + grid.heightCells * cellM;
    const double yMaxM = yMinM + grid.widthCells * cellM;
    for (double x = std::ceil(xMinM / kGridLineSpacingM) * kGridLineSpacingM; x <= xMaxM;
         x += kGridLineSpacingM) {
        const int py = toPixel(grid, x, 0.0).y;
        cv::line(image, {0, py}, {image.cols - 1, py}, kGridLineBgr);
    }
    for (double y = std::ceil(yMinM / kGridLineSpacingM) * kGridLineSpacingM; y <= yMaxM;
         y += kGridLineSpacingM) {
        const int px = toPixel(grid, 0.0, y).x;
        cv::line(image, {px, 0}, {px, image.rows - 1}, kGridLineBgr);
    }
}

void drawVehicle(const algo::TerrainGrid& grid, cv::Mat& image) {
    const cv::Point origin = toPixel(grid, 0.0, 0.0);
    const std::vector<cv::Point> triangle = {{origin.x, origin.y - kVehicleLengthPx},
                                             {origin.x - kVehicleHalfWidthPx, origin.y},
                                             {origin.x + kVehicleHalfWidthPx, origin.y}};
    cv::fillConvexPoly(image, triangle, kVehicleBgr);
}

// --- annotation: colour key, scale bar, caption (annotateMap) ---------------

const cv::Scalar kPaperBgr{255, 255, 255};
const cv::Scalar kInkBgr{0, 0, 0};
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kFontScale = 0.45;
constexpr int kPadPx = 10;           // between the map, the key, the strip and the edges
constexpr int kLegendWidthPx = 190;  // fits "obstacle group (box)" at kFontScale
constexpr int kLegendRowPx = 20;
constexpr int kSwatchPx = 14;
constexpr int kTextBaselineInsetPx = 5;  // from a row's bottom to the text baseline
constexpr int kScaleBarHeightPx = 6;
constexpr int kCaptionHeightPx = 16;
constexpr double kScaleBarShareOfWidth = 0.2;  // issue 19: about a fifth of the map
constexpr int8_t kMidCost = 50;

cv::Scalar toScalar(const cv::Vec3b& bgr) {
    return {static_cast<double>(bgr[0]), static_cast<double>(bgr[1]), static_cast<double>(bgr[2])};
}

struct LegendEntry {
    cv::Scalar bgr;
    const char* name;
};

// Every colour renderMap() and drawObjects() draw, in that order.
std::array<LegendEntry, 11> legendEntries() {
    const auto cell = [](ClassId id, int8_t cost) {
        return toScalar(cellColour(toByte(id), cost));
    };
    return {{{cell(ClassId::kUnknown, -1), "unknown"},
             {cell(ClassId::kGround, 0), "free (cost 0)"},
             {cell(ClassId::kGround, kMidCost), "cost 50"},
             {cell(ClassId::kObstacle, static_cast<int8_t>(kMaxCost)), "lethal (cost 100)"},
             {toScalar(kWaterBgr), "water cell"},
             {toScalar(kTrunkBgr), "trunk cell"},
             {kGridLineBgr, "grid line (1 m)"},
             {kVehicleBgr, "vehicle (forward up)"},
             {kObstacleMarkBgr, "obstacle group (box)"},
             {kTrunkMarkBgr, "trunk (disc)"},
             {kWaterMarkBgr, "water body outline"}}};
}

int scaleBarPx(const algo::TerrainGrid& grid) {
    const double widthM = grid.widthCells * grid.cellM;
    return static_cast<int>(std::lround(scaleBarM(widthM) / grid.cellM * kMapImagePxPerCell));
}

// The longest caption mapCaption() writes (20-digit sequence, 10-digit sensor).
int captionWidthPx() {
    int baseline = 0;
    return cv::getTextSize(
               "0000-00-00 00:00:00.000 UTC  seq 00000000000000000000  sensor "
               "0000000000",
               kFont, kFontScale, 1, &baseline)
        .width;
}

MapImageLayout layoutFor(cv::Size mapPx, const algo::TerrainGrid& grid) {
    MapImageLayout l;
    l.map = {0, 0, mapPx.width, mapPx.height};
    const int legendRows = static_cast<int>(legendEntries().size());
    l.legend = {l.map.br().x + kPadPx, kPadPx, kLegendWidthPx, legendRows * kLegendRowPx};
    const int stripY = std::max(l.map.br().y, l.legend.br().y) + kPadPx;
    l.scaleBar = {kPadPx, stripY, scaleBarPx(grid), kScaleBarHeightPx};
    const int widthPx = std::max(l.legend.br().x, kPadPx + captionWidthPx()) + kPadPx;
    l.caption = {kPadPx, l.scaleBar.br().y + kPadPx, widthPx - 2 * kPadPx, kCaptionHeightPx};
    l.image = {widthPx, l.caption.br().y + kPadPx};
    return l;
}

void drawText(cv::Mat& image, const std::string& text, cv::Point baseline) {
    cv::putText(image, text, baseline, kFont, kFontScale, kInkBgr, 1, cv::LINE_AA);
}

void drawLegend(const cv::Rect& box, cv::Mat& image) {
    int y = box.y;
    for (const LegendEntry& e : legendEntries()) {
        const cv::Rect swatch{box.x, y + (kLegendRowPx - kSwatchPx) / 2, kSwatchPx, kSwatchPx};
        cv::rectangle(image, swatch, e.bgr, cv::FILLED);
        cv::rectangle(image, swatch, kInkBgr);  // outline: the white vehicle on white paper
        drawText(image, e.name,
                 {swatch.br().x + kPadPx / 2, y + kLegendRowPx - kTextBaselineInsetPx});
        y += kLegendRowPx;
    }
}

void drawScaleBar(const cv::Rect& bar, double metres, cv::Mat& image) {
    cv::rectangle(image, bar, kInkBgr, cv::FILLED);
    char label[32];
    std::snprintf(label, sizeof(label), "%g m", metres);
    drawText(image, label, {bar.br().x + kPadPx / 2, bar.br().y});
}

}  // namespace

cv::Vec3b cellColour(uint8_t classId, int8_t cost) {
    if (classId == toByte(ClassId::kWater)) {
        return kWaterBgr;
    }
    if (classId == toByte(ClassId::kTrunk)) {
        return kTrunkBgr;
    }
    if (cost < 0) {
        return kUnknownBgr;
    }
    const double t = std::min(static_cast<double>(cost), kMaxCost) / kMaxCost;
    return {0, cv::saturate_cast<uchar>(kFreeGreen * (1.0 - t)),
            cv::saturate_cast<uchar>(kLethalRed * t)};
}

void drawObjects(const algo::TerrainGrid& grid, const ObstacleListInfo* obstacles,
                 const WaterBodiesInfo* water, cv::Mat& image) {
    const double pxPerM = kMapImagePxPerCell / grid.cellM;
    if (obstacles != nullptr) {
        for (int i = 0; i < obstacles->obstacleCount; ++i) {
            const ObstacleInfo& o = obstacles->obstacles[static_cast<size_t>(i)];
            cv::rectangle(image, toPixel(grid, o.minXM, o.minYM), toPixel(grid, o.maxXM, o.maxYM),
                          kObstacleMarkBgr, kOutlineThicknessPx);
        }
        for (int i = 0; i < obstacles->trunkCount; ++i) {
            const TrunkInfo& t = obstacles->trunks[static_cast<size_t>(i)];
            const int radiusPx = std::max(
                kMinTrunkRadiusPx,
                static_cast<int>(std::lround(static_cast<double>(t.diameterM) / 2.0 * pxPerM)));
            cv::circle(image, toPixel(grid, t.xM, t.yM), radiusPx, kTrunkMarkBgr, cv::FILLED);
        }
    }
    if (water != nullptr) {
        for (int i = 0; i < water->bodyCount; ++i) {
            const WaterBodyInfo& body = water->bodies[static_cast<size_t>(i)];
            std::vector<cv::Point> outline;
            outline.reserve(static_cast<size_t>(body.outlineCount));
            for (int v = 0; v < body.outlineCount; ++v) {
                outline.push_back(toPixel(grid, body.outlineXM[static_cast<size_t>(v)],
                                          body.outlineYM[static_cast<size_t>(v)]));
            }
            if (!outline.empty()) {
                cv::polylines(image, outline, /*isClosed=*/true, kWaterMarkBgr,
                              kOutlineThicknessPx);
            }
        }
    }
}

cv::Mat renderLabels(const ReceivedLabelImage& labels) {
    const auto w = static_cast<int>(labels.widthPx);
    const auto h = static_cast<int>(labels.heightPx);
    cv::Mat image(h, w, CV_8UC3, cv::Scalar(kUnknownBgr[0], kUnknownBgr[1], kUnknownBgr[2]));
    for (int v = 0; v < h; ++v) {
        auto* out = image.ptr<cv::Vec3b>(v);
        for (int u = 0; u < w; ++u) {
            const uint8_t id =
                labels.classId[static_cast<size_t>(v) * labels.widthPx + static_cast<size_t>(u)];
            out[u] = id == toByte(ClassId::kGround)     ? kGroundBgr
                     : id == toByte(ClassId::kObstacle) ? kObstacleBgr
                     : id == toByte(ClassId::kWater)    ? kWaterBgr
                     : id == toByte(ClassId::kTrunk)    ? kTrunkBgr
                                                        : kUnknownBgr;
        }
    }
    if (labels.decimation > 1) {
        const auto scale = static_cast<double>(labels.decimation);
        cv::resize(image, image, {}, scale, scale, cv::INTER_NEAREST);
    }
    return image;
}

double scaleBarM(double widthM) {
    const double target = widthM * kScaleBarShareOfWidth;
    if (!(target > 0.0)) {
        return 1.0;
    }
    const double decade = std::pow(10.0, std::floor(std::log10(target)));
    double best = decade;
    for (const double step : {1.0, 2.0, 5.0, 10.0}) {
        if (std::abs(std::log(step * decade / target)) < std::abs(std::log(best / target))) {
            best = step * decade;
        }
    }
    return best;
}

MapImageLayout mapImageLayout(const algo::TerrainGrid& grid) {
    return layoutFor({grid.widthCells * kMapImagePxPerCell, grid.heightCells * kMapImagePxPerCell},
                     grid);
}

std::string mapCaption(const SampleHeader& header) {
    const int64_t ns = header.stampRealtimeNs;
    const int64_t flooredS = (ns >= 0 ? ns : ns - (kNsPerS - 1)) / kNsPerS;
    const auto ms = static_cast<int>((ns - flooredS * kNsPerS) / kNsPerMs);
    const auto seconds = static_cast<std::time_t>(flooredS);
    std::tm utc{};
    gmtime_r(&seconds, &utc);
    char stamp[32];
    std::strftime(stamp, sizeof(stamp), "%Y-%m-%d %H:%M:%S", &utc);
    char caption[128];
    std::snprintf(caption, sizeof(caption), "%s.%03d UTC  seq %llu  sensor %u", stamp, ms,
                  static_cast<unsigned long long>(header.sequence),
                  static_cast<unsigned>(header.sensorId));
    return caption;
}

cv::Mat annotateMap(const cv::Mat& map, const algo::TerrainGrid& grid, const SampleHeader& header) {
    const MapImageLayout layout = layoutFor(map.size(), grid);
    cv::Mat image(layout.image, CV_8UC3, kPaperBgr);
    map.copyTo(image(layout.map));
    drawLegend(layout.legend, image);
    drawScaleBar(layout.scaleBar, scaleBarM(grid.widthCells * grid.cellM), image);
    drawText(image, mapCaption(header), {layout.caption.x, layout.caption.br().y - 3});
    return image;
}

cv::Mat renderMap(const algo::TerrainGrid& grid) {
    cv::Mat image = drawCells(grid);
    drawGridLines(grid, image);
    drawVehicle(grid, image);
    return image;
}

}  // namespace canopy::dds
