// V-disparity, ground fit, labels and map on analytic flat-ground scenes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "canopy/algo/grid_mapper.h"
#include "canopy/algo/ground_fit.h"
#include "canopy/algo/ground_geometry.h"
#include "canopy/algo/labeler.h"
#include "canopy/algo/vdisparity.h"
#include "canopy/common/class_ids.h"
#include "synthetic_scene.h"

namespace canopy::algo {
namespace {

constexpr int kNumDisparities = 64;
constexpr double kTrueHeightM = 1.22;    // differs from the 1.3 m prior on purpose
constexpr double kTruePitchDeg = -13.0;  // differs from the -15 deg prior on purpose
constexpr double kHeightToleranceM = 0.05;
constexpr double kPitchToleranceDeg = 0.5;
constexpr double kMinLabelAgreement = 0.95;
constexpr double kMinDisparityPx = 3.0;  // 20 m at f*B = 60 px*m: the map range

test::SceneSpec flatScene(bool withBox) {
    test::SceneSpec scene;
    scene.camera = test::scaledCamera(640, 480);
    scene.trueHeightM = kTrueHeightM;
    scene.truePitchDeg = kTruePitchDeg;
    scene.hasBox = withBox;
    return scene;
}

struct Histograms {
    cv::Mat vdisp, udisp;
};

Histograms histogramsOf(const cv::Mat& disparity) {
    Histograms h;
    allocateHistograms(disparity.size(), kNumDisparities, h.vdisp, h.udisp);
    computeUVDisparity(disparity, h.vdisp, h.udisp);
    return h;
}

TEST(VDisparity, FlatPlaneConcentratesOnAnalyticLine) {
    const test::SceneSpec scene = flatScene(false);
    const cv::Mat disparity = test::analyticDisparity(scene);
    const VDisparityLine line =
        GroundGeometry(scene.camera, kTrueHeightM, kTruePitchDeg * M_PI / 180.0).line();

    const Histograms sut = histogramsOf(disparity);

    int rowsChecked = 0;
    for (int v = 0; v < disparity.rows; ++v) {
        const double dAnalytic = (v - line.intercept) / line.slope;
        const int bin = static_cast<int>(std::lround(dAnalytic));
        if (bin < 1 || bin >= kNumDisparities || std::abs(dAnalytic - bin) > 0.45) continue;
        EXPECT_EQ(sut.vdisp.at<int>(v, bin), disparity.cols) << "row " << v;
        ++rowsChecked;
    }
    EXPECT_GT(rowsChecked, disparity.rows / 2);
    EXPECT_EQ(cv::sum(sut.vdisp)[0], cv::sum(sut.udisp)[0]);
}

class GroundScene : public ::testing::Test {
  protected:
    void SetUp() override {
        scene_ = flatScene(true);
        camera_ = scene_.camera;  // priors stay at 1.3 m / -15 deg
        disparity_ = test::analyticDisparity(scene_);
        truth_ = test::analyticLabels(scene_);
        hist_ = histogramsOf(disparity_);
    }

    GroundEstimate fit() {
        auto fitter = GroundFitter::create(GroundParams{}, camera_, kNumDisparities);
        EXPECT_TRUE(fitter.ok());
        return fitter->fit(hist_.vdisp);
    }

    // Fraction of truth pixels of a class that got that label, within the
    // map range (d >= kMinDisparityPx) and, for obstacles and trunks, clearly
    // above the ground tolerance and below maxObstacleHeightM.
    double agreement(const cv::Mat& labels, ClassId truthClass) const {
        const GroundGeometry truthGeometry(camera_, kTrueHeightM, kTruePitchDeg * M_PI / 180.0);
        const double minObstacleHeightM = 2.0 * GroundParams{}.maxHeightAboveGroundM;
        int agree = 0, total = 0;
        for (int v = 0; v < labels.rows; ++v)
            for (int u = 0; u < labels.cols; ++u) {
                const auto d = static_cast<double>(disparity_.at<float>(v, u));
                if (truth_.at<uint8_t>(v, u) != toByte(truthClass) || d < kMinDisparityPx) continue;
                const bool upright =
                    truthClass == ClassId::kObstacle || truthClass == ClassId::kTrunk;
                const double trueHeightM = truthGeometry.heightAboveGroundM(v, d);
                if (upright && (trueHeightM < minObstacleHeightM ||
                                trueHeightM > GroundParams{}.maxObstacleHeightM))
                    continue;  // by definition ground / unknown (canopy height)
                ++total;
                agree += labels.at<uint8_t>(v, u) == toByte(truthClass);
            }
        return total > 0 ? static_cast<double>(agree) / total : 0.0;
    }

    test::SceneSpec scene_;
    CameraModel camera_;
    cv::Mat disparity_, truth_;
    Histograms hist_;
};

TEST_F(GroundScene, FitRecoversHeightAndPitch) {
    const GroundEstimate sut = fit();

    ASSERT_TRUE(sut.valid);
    EXPECT_NEAR(sut.cameraHeightM, kTrueHeightM, kHeightToleranceM);
    EXPECT_NEAR(sut.cameraPitchDeg, kTruePitchDeg, kPitchToleranceDeg);
    EXPECT_GE(sut.inlierCount, GroundParams{}.minGroundPoints);
}

TEST_F(GroundScene, FitRejectsSlopeFarFromPrior) {
    camera_.mountHeightM = 3.0;  // prior slope about 2.5x the scene's

    const GroundEstimate sut = fit();

    EXPECT_FALSE(sut.valid);
}

TEST_F(GroundScene, LabelsGroundAndObstacle) {
    const GroundEstimate estimate = fit();
    ASSERT_TRUE(estimate.valid);
    const auto geometry =
        GroundGeometry::fromLine(camera_, {estimate.vdispSlope, estimate.vdispIntercept});
    cv::Mat labels(disparity_.size(), CV_8UC1), confidence(disparity_.size(), CV_8UC1);

    labelPixels(disparity_, geometry, GroundParams{}, labels, confidence);

    EXPECT_GT(agreement(labels, ClassId::kGround), kMinLabelAgreement);
    EXPECT_GT(agreement(labels, ClassId::kObstacle), kMinLabelAgreement);
    EXPECT_EQ(cv::countNonZero(labels.row(0)), 0) << "sky row must stay unknown";
}

TEST_F(GroundScene, MapPutsObstacleInItsCellWithLethalCost) {
    const GroundEstimate estimate = fit();
    ASSERT_TRUE(estimate.valid);
    const auto geometry =
        GroundGeometry::fromLine(camera_, {estimate.vdispSlope, estimate.vdispIntercept});
    cv::Mat labels(disparity_.size(), CV_8UC1), confidence(disparity_.size(), CV_8UC1);
    labelPixels(disparity_, geometry, GroundParams{}, labels, confidence);
    const GridParams gridParams;
    auto sut = GridMapper::create(gridParams, camera_.widthPx);
    ASSERT_TRUE(sut.ok());
    TerrainGrid grid;
    sut->prepare(grid);

    sut->update(labels, confidence, disparity_, geometry, grid);

    auto cellAt = [&](double xM, double yM) {
        const int row = static_cast<int>(std::floor((xM - gridParams.xMinM) / gridParams.cellM));
        const int col = static_cast<int>(std::floor((yM - gridParams.yMinM) / gridParams.cellM));
        return static_cast<size_t>(row) * static_cast<size_t>(grid.widthCells) +
               static_cast<size_t>(col);
    };
    const test::BoxObstacle& box = scene_.box;
    const double yMidM = (box.yMinM + box.yMaxM) / 2;
    const size_t frontCell = cellAt(box.xNearM - gridParams.cellM / 2, yMidM);
    const size_t behindFrontCell = cellAt(box.xNearM + gridParams.cellM / 2, yMidM);
    const bool frontIsObstacle = grid.classId[frontCell] == toByte(ClassId::kObstacle) ||
                                 grid.classId[behindFrontCell] == toByte(ClassId::kObstacle);
    EXPECT_TRUE(frontIsObstacle);
    EXPECT_EQ(std::max(grid.cost[frontCell], grid.cost[behindFrontCell]), kCostLethal);
    // Every obstacle cell lies on the box footprint (one cell of slack).
    int obstacleCells = 0;
    for (int row = 0; row < grid.heightCells; ++row)
        for (int col = 0; col < grid.widthCells; ++col) {
            const size_t cell = static_cast<size_t>(row) * static_cast<size_t>(grid.widthCells) +
                                static_cast<size_t>(col);
            if (grid.classId[cell] != toByte(ClassId::kObstacle)) continue;
            ++obstacleCells;
            const double xM = gridParams.xMinM + (row + 0.5) * gridParams.cellM;
            const double yM = gridParams.yMinM + (col + 0.5) * gridParams.cellM;
            EXPECT_NEAR(xM, box.xNearM + box.depthM / 2, box.depthM / 2 + gridParams.cellM)
                << "row " << row;
            EXPECT_NEAR(yM, yMidM, (box.yMaxM - box.yMinM) / 2 + gridParams.cellM) << "col " << col;
            EXPECT_LE(grid.heightM[cell], box.heightM + 0.05);
            EXPECT_EQ(grid.cost[cell], kCostLethal);
        }
    EXPECT_GT(obstacleCells, 0);
    const size_t groundCell = cellAt(3.0, 1.5);
    EXPECT_EQ(grid.classId[groundCell], toByte(ClassId::kGround));
    EXPECT_EQ(grid.cost[groundCell], kCostFree);
    const size_t shadowCell = cellAt(box.xNearM + 3.0, yMidM);  // hidden behind the box
    EXPECT_EQ(grid.cost[shadowCell], kCostUnknown);
    EXPECT_EQ(grid.observations[shadowCell], 0);
}

TEST_F(GroundScene, TallUprightStructureBecomesTrunkShortOneStaysObstacle) {
    scene_.hasTrunk = true;
    disparity_ = test::analyticDisparity(scene_);
    truth_ = test::analyticLabels(scene_);
    hist_ = histogramsOf(disparity_);
    const GroundEstimate estimate = fit();
    ASSERT_TRUE(estimate.valid);
    const auto geometry =
        GroundGeometry::fromLine(camera_, {estimate.vdispSlope, estimate.vdispIntercept});
    cv::Mat labels(disparity_.size(), CV_8UC1), confidence(disparity_.size(), CV_8UC1);
    labelPixels(disparity_, geometry, GroundParams{}, labels, confidence);
    cv::Mat scratch = hist_.udisp.clone();

    labelTrunks(disparity_, camera_.baselineM, TrunkParams{}, scratch, labels);

    // Under pitch, vertical edges slant in the image: columns at the trunk's
    // silhouette hold only part of its height and stay obstacle (about 9 %).
    constexpr double kMinTrunkAgreement = 0.85;
    EXPECT_GT(agreement(labels, ClassId::kTrunk), kMinTrunkAgreement);
    EXPECT_GT(agreement(labels, ClassId::kObstacle), kMinLabelAgreement);
}

// Far away consecutive image rows land several cells apart along x; the gap
// fill closes those stripes on flat ground, without it they stay unknown.
TEST(GridMapper, GapFillLeavesNoStripesOnFarGround) {
    const test::SceneSpec scene = flatScene(false);
    const cv::Mat disparity = test::analyticDisparity(scene);
    const GroundGeometry geometry(scene.camera, kTrueHeightM, kTruePitchDeg * M_PI / 180.0);
    cv::Mat labels(disparity.size(), CV_8UC1), confidence(disparity.size(), CV_8UC1);
    labelPixels(disparity, geometry, GroundParams{}, labels, confidence);
    auto unknownCellsAhead = [&](double fillGapM) {
        GridParams params;
        params.fillGapM = fillGapM;
        auto sut = GridMapper::create(params, scene.camera.widthPx);
        EXPECT_TRUE(sut.ok());
        TerrainGrid grid;
        sut->prepare(grid);
        sut->update(labels, confidence, disparity, geometry, grid);
        int unknown = 0;
        const int col = static_cast<int>(std::floor((0.05 - params.yMinM) / params.cellM));
        for (int row = 0; row < grid.heightCells; ++row) {
            const double xM = params.xMinM + (row + 0.5) * params.cellM;
            // Nearer rows are dense anyway; the last half metre borders pixels
            // beyond the grid, which do not take part in the fill.
            if (xM < 5.0 || xM > params.xMaxM - 0.5) continue;
            const size_t cell = static_cast<size_t>(row) * static_cast<size_t>(grid.widthCells) +
                                static_cast<size_t>(col);
            unknown += grid.cost[cell] == kCostUnknown;
            EXPECT_NE(grid.cost[cell], kCostLethal) << "x " << xM;
        }
        return unknown;
    };

    EXPECT_EQ(unknownCellsAhead(GridParams{}.fillGapM), 0);
    EXPECT_GT(unknownCellsAhead(0.0), 10);
}

// A small obstacle (a rock: few pixels) must win its cell over the ground
// pixels around it from minObstaclePixels on, and lose below that.
TEST(GridMapper, ObstacleWinsCellFromMinObstaclePixels) {
    const CameraModel camera = test::scaledCamera(640, 480);
    const auto geometry = GroundGeometry::fromPrior(camera);
    const GridParams params;
    auto sut = GridMapper::create(params, camera.widthPx);
    ASSERT_TRUE(sut.ok());
    TerrainGrid grid;
    sut->prepare(grid);
    // One image row of ground at about 5 m: pixels u0.. fall into the cell of u0.
    constexpr int kRow = 300;
    const double dGround = camera.baselineM * geometry.rowHeightFactor(kRow) / camera.mountHeightM;
    auto cellOf = [&](int u) {
        const double x = geometry.forwardM(kRow, dGround), y = geometry.lateralM(u, dGround);
        return static_cast<int>(std::floor((x - params.xMinM) / params.cellM)) * grid.widthCells +
               static_cast<int>(std::floor((y - params.yMinM) / params.cellM));
    };
    const int u0 =
        static_cast<int>(camera.cxPx) + 1;  // y just right of 0: a cell edge lies at u = cx
    int sameCell = 0;
    while (cellOf(u0 + sameCell) == cellOf(u0)) ++sameCell;
    ASSERT_GT(sameCell, params.minObstaclePixels + 1);
    for (int obstaclePixels : {params.minObstaclePixels - 1, params.minObstaclePixels}) {
        cv::Mat labels(camera.heightPx, camera.widthPx, CV_8UC1, cv::Scalar(0));
        cv::Mat confidence(labels.size(), CV_8UC1, cv::Scalar(200));
        cv::Mat disparity(labels.size(), CV_32FC1, cv::Scalar(dGround));
        for (int i = 0; i < sameCell; ++i)
            labels.at<uint8_t>(kRow, u0 + i) =
                toByte(i < obstaclePixels ? ClassId::kObstacle : ClassId::kGround);

        sut->update(labels, confidence, disparity, geometry, grid);

        const auto cell = static_cast<size_t>(cellOf(u0));
        const bool obstacleWins = obstaclePixels >= params.minObstaclePixels;
        EXPECT_EQ(grid.classId[cell], toByte(obstacleWins ? ClassId::kObstacle : ClassId::kGround))
            << obstaclePixels;
        EXPECT_EQ(grid.cost[cell], obstacleWins ? kCostLethal : kCostFree);
        EXPECT_EQ(grid.observations[cell], sameCell);
        EXPECT_EQ(grid.confidence[cell], 200);
    }
}

TEST(GroundGeometry, LineRoundTrip) {
    const CameraModel camera;
    const GroundGeometry sut(camera, kTrueHeightM, kTruePitchDeg * M_PI / 180.0);

    const GroundGeometry back = GroundGeometry::fromLine(camera, sut.line());

    EXPECT_NEAR(back.heightM(), kTrueHeightM, 1e-9);
    EXPECT_NEAR(back.pitchRad(), sut.pitchRad(), 1e-9);
    EXPECT_LT(back.horizonRow(), camera.cyPx) << "looking down puts the horizon above the centre";
}

}  // namespace
}  // namespace canopy::algo
