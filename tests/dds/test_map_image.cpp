// renderMap()/cellColour(): the canopy-view picture of a TerrainGrid.
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace canopy::dds
