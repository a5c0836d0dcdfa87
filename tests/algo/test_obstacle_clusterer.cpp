// ObstacleClusterer (algo/obstacle_clusterer.h): the obstacle cells of a
// TerrainGrid grouped into the "other obstacles" of canopy/obstacles.
#include "canopy/algo/obstacle_clusterer.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "canopy/algo/grid_mapper.h"
#include "canopy/common/class_ids.h"

namespace canopy::algo {
namespace {

constexpr int kWidth = 20;   // cells along y
constexpr int kHeight = 30;  // cells along x
constexpr float kCellM = 0.5f;
constexpr float kOriginXM = 1.0f;
constexpr float kOriginYM = -5.0f;
constexpr double kNoMinSizeM = 0.0;  // every group is listed

TerrainGrid makeGround() {
    TerrainGrid grid;
    grid.allocate(kWidth, kHeight);
    grid.cellM = kCellM;
    grid.originXM = kOriginXM;
    grid.originYM = kOriginYM;
    std::fill(grid.classId.begin(), grid.classId.end(), toByte(ClassId::kGround));
    return grid;
}

void setCell(TerrainGrid& grid, int row, int col, ClassId id, float heightM = 0.0f) {
    const auto i = static_cast<size_t>(grid.cellIndex(row, col));
    grid.classId[i] = toByte(id);
    grid.heightM[i] = heightM;
}

TEST(ObstacleClusterer, LShapedGroupGivesCentroidExtentAndMaxHeight) {
    // Arrange: cells (row, col) (4,6) (5,6) (6,6) (6,7)
    ObstacleClusterer sut(kWidth * kHeight, kNoMinSizeM);
    auto grid = makeGround();
    setCell(grid, 4, 6, ClassId::kObstacle, 0.2f);
    setCell(grid, 5, 6, ClassId::kObstacle, 0.9f);
    setCell(grid, 6, 6, ClassId::kObstacle, 0.4f);
    setCell(grid, 6, 7, ClassId::kObstacle, 0.1f);
    ObstacleGroups list;

    // Act
    ASSERT_TRUE(sut.extract(grid, list));

    // Assert
    ASSERT_EQ(list.count, 1);
    const ObstacleGroup& o = list.groups[0];
    EXPECT_EQ(o.cellCount, 4u);
    const float meanRow = (4 + 5 + 6 + 6) / 4.0f;
    const float meanCol = (6 + 6 + 6 + 7) / 4.0f;
    EXPECT_FLOAT_EQ(o.xM, kOriginXM + (meanRow + 0.5f) * kCellM);
    EXPECT_FLOAT_EQ(o.yM, kOriginYM + (meanCol + 0.5f) * kCellM);
    EXPECT_FLOAT_EQ(o.minXM, kOriginXM + 4 * kCellM);
    EXPECT_FLOAT_EQ(o.maxXM, kOriginXM + 7 * kCellM);
    EXPECT_FLOAT_EQ(o.minYM, kOriginYM + 6 * kCellM);
    EXPECT_FLOAT_EQ(o.maxYM, kOriginYM + 8 * kCellM);
    EXPECT_FLOAT_EQ(o.maxHeightM, 0.9f);
    EXPECT_EQ(list.dropped, 0u);
}

TEST(ObstacleClusterer, DiagonalNeighboursAndOtherClassesAreSeparate) {
    // Arrange: 4-connectivity, trunk and water cells are not "other obstacles"
    ObstacleClusterer sut(kWidth * kHeight, kNoMinSizeM);
    auto grid = makeGround();
    setCell(grid, 2, 2, ClassId::kObstacle);
    setCell(grid, 3, 3, ClassId::kObstacle);  // diagonal to (2,2)
    setCell(grid, 2, 3, ClassId::kTrunk);     // would bridge them if counted
    setCell(grid, 10, 10, ClassId::kWater);
    ObstacleGroups list;

    // Act
    ASSERT_TRUE(sut.extract(grid, list));

    // Assert: scan order, nearest row first
    ASSERT_EQ(list.count, 2);
    EXPECT_EQ(list.groups[0].cellCount, 1u);
    EXPECT_LT(list.groups[0].xM, list.groups[1].xM);
}

TEST(ObstacleClusterer, GroupsBeyondTheListCapacityAreCounted) {
    // Arrange: isolated cells on every other row and column
    ObstacleClusterer sut(kWidth * kHeight, kNoMinSizeM);
    auto grid = makeGround();
    int groups = 0;
    for (int row = 0; row < kHeight; row += 2) {
        for (int col = 0; col < kWidth; col += 2) {
            setCell(grid, row, col, ClassId::kObstacle);
            ++groups;
        }
    }
    ObstacleGroups list;

    // Act
    ASSERT_TRUE(sut.extract(grid, list));

    // Assert
    ASSERT_GT(groups, kMaxObstacles);
    EXPECT_EQ(list.count, kMaxObstacles);
    EXPECT_EQ(list.dropped, static_cast<uint32_t>(groups - kMaxObstacles));
}

TEST(ObstacleClusterer, WholeGridObstacleIsOneGroupAndTheNextFrameStartsClean) {
    // Arrange
    ObstacleClusterer sut(kWidth * kHeight, kNoMinSizeM);
    auto grid = makeGround();
    std::fill(grid.classId.begin(), grid.classId.end(), toByte(ClassId::kObstacle));
    ObstacleGroups list;
    ASSERT_TRUE(sut.extract(grid, list));
    ASSERT_EQ(list.count, 1);
    EXPECT_EQ(list.groups[0].cellCount, static_cast<uint32_t>(kWidth * kHeight));

    // Act: an empty frame after a full one
    auto empty = makeGround();
    ASSERT_TRUE(sut.extract(empty, list));

    // Assert
    EXPECT_EQ(list.count, 0);
}

TEST(ObstacleClusterer, GridLargerThanItsBuffersIsRefused) {
    // Arrange
    ObstacleClusterer sut(kWidth * kHeight - 1, kNoMinSizeM);
    auto grid = makeGround();
    ObstacleGroups list;
    list.count = 3;  // stale content must not survive

    // Act
    const bool extracted = sut.extract(grid, list);

    // Assert
    EXPECT_FALSE(extracted);
    EXPECT_EQ(list.count, 0);
}

TEST(ObstacleClusterer, SpecksUnderTheMinimumSizeAreNotListedAndLeaveTheMap) {
    // Arrange: the default map cell and minimum size; a 2-cell speck (0.2 m)
    // and a 3-cell row (0.3 m) at the default 0.1 m cells
    const GridParams params;
    ObstacleClusterer sut(kWidth * kHeight, params.minObstacleSizeM);
    auto grid = makeGround();
    grid.cellM = params.cellM;
    setCell(grid, 2, 2, ClassId::kObstacle);
    setCell(grid, 2, 3, ClassId::kObstacle);
    setCell(grid, 10, 4, ClassId::kObstacle);
    setCell(grid, 10, 5, ClassId::kObstacle);
    setCell(grid, 10, 6, ClassId::kObstacle);
    ObstacleGroups list;

    // Act
    ASSERT_TRUE(sut.extract(grid, list));

    // Assert
    ASSERT_EQ(list.count, 1);
    EXPECT_EQ(list.groups[0].cellCount, 3u);
    EXPECT_EQ(list.specks, 1u);
    EXPECT_EQ(list.dropped, 0u);
    const auto speck = static_cast<size_t>(grid.cellIndex(2, 2));
    EXPECT_EQ(grid.classId[speck], toByte(ClassId::kUnknown));
    EXPECT_EQ(grid.cost[speck], kCostUnknown);
    EXPECT_EQ(grid.classId[static_cast<size_t>(grid.cellIndex(10, 5))], toByte(ClassId::kObstacle));
}

}  // namespace
}  // namespace canopy::algo
