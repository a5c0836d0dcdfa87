// renderMap()/cellColour()/annotateMap(): the canopy-view picture of a
// TerrainGrid and its colour key, scale bar and caption.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "canopy/common/class_ids.h"
#include "dds_test_util.h"
#include "map_image.h"

namespace canopy::dds {
namespace {

constexpr int8_t kUnknownCost = -1;
constexpr int8_t kFreeCost = 0;
constexpr int8_t kLethalCost = 100;
constexpr int kInsetPx = 3;  // inside the marker, clear of the edge
constexpr int kBlue = 0;
constexpr int kGreen = 1;
constexpr int kRed = 2;

algo::TerrainGrid unknownGrid() {
    algo::TerrainGrid grid;
    grid.allocate(test::kGridCells, test::kGridCells);
    grid.cellM = test::kCellM;
    grid.originXM = 0.0f;
    grid.originYM = -10.0f;
    return grid;
}

TEST(MapImage, UnknownCellsAreGrey) {
    const cv::Vec3b sut = cellColour(toByte(ClassId::kUnknown), kUnknownCost);
    EXPECT_EQ(sut[kBlue], sut[kGreen]);
    EXPECT_EQ(sut[kGreen], sut[kRed]);
}

TEST(MapImage, CostRunsFromGreenToRed) {
    const cv::Vec3b free = cellColour(toByte(ClassId::kGround), kFreeCost);
    const cv::Vec3b lethal = cellColour(toByte(ClassId::kObstacle), kLethalCost);
    EXPECT_GT(free[kGreen], free[kRed]);
    EXPECT_GT(lethal[kRed], lethal[kGreen]);
}

TEST(MapImage, WaterIsBlueWhateverItsCost) {
    const cv::Vec3b sut = cellColour(toByte(ClassId::kWater), kLethalCost);
    EXPECT_GT(sut[kBlue], sut[kRed]);
    EXPECT_GT(sut[kBlue], sut[kGreen]);
}

TEST(MapImage, ForwardIsUpAndLeftIsLeft) {
    // Arrange: mark the far-left corner (max x, max y) as lethal.
    algo::TerrainGrid grid = unknownGrid();
    const size_t farLeft = grid.cellCount() - 1;  // last row (max x), last column (max y)
    grid.cost[farLeft] = kLethalCost;
    grid.classId[farLeft] = toByte(ClassId::kObstacle);

    // Act
    const cv::Mat sut = renderMap(grid);

    // Assert: top-left pixel block (inside the grid lines) is red.
    ASSERT_EQ(sut.type(), CV_8UC3);
    EXPECT_EQ(sut.cols, test::kGridCells * kMapImagePxPerCell);
    const cv::Vec3b corner = sut.at<cv::Vec3b>(1, 1);
    EXPECT_EQ(corner, cellColour(toByte(ClassId::kObstacle), kLethalCost));
    const cv::Vec3b opposite = sut.at<cv::Vec3b>(sut.rows - 2, sut.cols - 2);
    EXPECT_EQ(opposite, cellColour(toByte(ClassId::kUnknown), kUnknownCost));
}

TEST(MapImage, VehicleMarkerSitsAtBottomCentre) {
    // Arrange
    const algo::TerrainGrid grid = unknownGrid();
    const cv::Vec3b kWhite{255, 255, 255};

    // Act
    const cv::Mat sut = renderMap(grid);

    // Assert: just above the bottom edge, in the middle column (y = 0).
    EXPECT_EQ(sut.at<cv::Vec3b>(sut.rows - kInsetPx, sut.cols / 2), kWhite);
    EXPECT_NE(sut.at<cv::Vec3b>(sut.rows - kInsetPx, kInsetPx), kWhite);
}

// --- annotateMap(): key, scale bar and caption beside and below the map ----

const cv::Vec3b kPaper{255, 255, 255};
const cv::Vec3b kInk{0, 0, 0};
constexpr int64_t kStampNs = 1'797'148'800'123'000'000;  // 2026-12-13 08:00:00.123 UTC
constexpr uint64_t kSequence = 42;
constexpr uint32_t kSensorId = 3;

SampleHeader header() {
    SampleHeader h;
    h.stampRealtimeNs = kStampNs;
    h.sequence = kSequence;
    h.sensorId = kSensorId;
    return h;
}

// Pixels of box equal to colour. Sequential on purpose: cv::Mat::forEach runs in parallel, and a
// captured counter there is a data race that can lose every hit (seen in CI).
int pixelsOf(const cv::Mat& image, const cv::Rect& box, const cv::Vec3b& colour) {
    const cv::Mat roi = image(box);
    return static_cast<int>(std::count(roi.begin<cv::Vec3b>(), roi.end<cv::Vec3b>(), colour));
}

int inkedPixels(const cv::Mat& image, const cv::Rect& box) {
    return box.area() - pixelsOf(image, box, kPaper);
}

TEST(MapImage, AnnotationLeavesTheMapPixelIdentical) {
    // Arrange: a patterned grid with objects drawn in, as canopy-view saves it.
    const algo::TerrainGrid grid = test::makeGrid();
    const cv::Mat map = renderMap(grid);

    // Act
    const cv::Mat sut = annotateMap(map, grid, header());

    // Assert
    const MapImageLayout layout = mapImageLayout(grid);
    ASSERT_EQ(sut.size(), layout.image);
    EXPECT_EQ(layout.map, cv::Rect(0, 0, map.cols, map.rows));
    EXPECT_EQ(cv::norm(sut(layout.map), map, cv::NORM_INF), 0.0);
}

TEST(MapImage, AnnotationBoxesLieOutsideTheMap) {
    const MapImageLayout sut = mapImageLayout(test::makeGrid());
    const cv::Rect image{{0, 0}, sut.image};
    for (const cv::Rect& box : {sut.legend, sut.scaleBar, sut.caption}) {
        EXPECT_TRUE((box & sut.map).empty());
        EXPECT_EQ(box & image, box);
    }
}

TEST(MapImage, LegendHasASwatchPerColour) {
    const algo::TerrainGrid grid = test::makeGrid();
    const cv::Mat sut = annotateMap(renderMap(grid), grid, header());

    const cv::Rect legend = mapImageLayout(grid).legend;
    ASSERT_GT(inkedPixels(sut, legend), 0);
    // Every class colour appears in the key.
    for (const ClassId id : {ClassId::kUnknown, ClassId::kWater, ClassId::kTrunk}) {
        const cv::Vec3b colour = cellColour(toByte(id), kLethalCost);
        EXPECT_GT(pixelsOf(sut, legend, colour), 0) << "class " << static_cast<int>(toByte(id));
    }
}

TEST(MapImage, ScaleBarIsItsMetresAtTheMapScale) {
    // Arrange: 200 cells of 0.1 m = 20 m wide; a fifth is 4 m, the nearest 1-2-5 is 5 m.
    const algo::TerrainGrid grid = test::makeGrid();
    constexpr double kExpectedBarM = 5.0;

    // Act
    const cv::Mat sut = annotateMap(renderMap(grid), grid, header());

    // Assert: the bar's middle row is ink for exactly metres / cell * px per cell.
    EXPECT_DOUBLE_EQ(scaleBarM(grid.widthCells * static_cast<double>(grid.cellM)), kExpectedBarM);
    const cv::Rect bar = mapImageLayout(grid).scaleBar;
    const int expectedPx = static_cast<int>(
        std::lround(kExpectedBarM / static_cast<double>(grid.cellM) * kMapImagePxPerCell));
    EXPECT_EQ(bar.width, expectedPx);
    const int row = bar.y + bar.height / 2;
    int start = 0;
    while (start < sut.cols && sut.at<cv::Vec3b>(row, start) != kInk) {
        ++start;
    }
    int end = start;
    while (end < sut.cols && sut.at<cv::Vec3b>(row, end) == kInk) {
        ++end;
    }
    EXPECT_EQ(start, bar.x);
    EXPECT_EQ(end - start, expectedPx);
}

TEST(MapImage, ScaleBarLengthIsARound125Value) {
    EXPECT_DOUBLE_EQ(scaleBarM(20.0), 5.0);
    EXPECT_DOUBLE_EQ(scaleBarM(8.0), 2.0);
    EXPECT_DOUBLE_EQ(scaleBarM(5.0), 1.0);
    EXPECT_DOUBLE_EQ(scaleBarM(100.0), 20.0);
}

TEST(MapImage, CaptionSaysTimeSequenceAndSensor) {
    const algo::TerrainGrid grid = test::makeGrid();

    const cv::Mat sut = annotateMap(renderMap(grid), grid, header());

    EXPECT_EQ(mapCaption(header()), "2026-12-13 08:00:00.123 UTC  seq 42  sensor 3");
    EXPECT_GT(inkedPixels(sut, mapImageLayout(grid).caption), 0);
}

TEST(MapImage, AnnotationIsDeterministic) {
    const algo::TerrainGrid grid = test::makeGrid();
    const cv::Mat map = renderMap(grid);

    const cv::Mat first = annotateMap(map, grid, header());
    const cv::Mat second = annotateMap(map, grid, header());

    EXPECT_EQ(cv::norm(first, second, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace canopy::dds
