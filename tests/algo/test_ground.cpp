// V-disparity, ground fit, labels and map on analytic flat-ground scenes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "canopy/algo/grid_mapper.h"
#include "canopy/algo/ground_fill.h"
#include "canopy/algo/ground_fit.h"
#include "canopy/algo/ground_geometry.h"
#include "canopy/algo/ground_kmeans.h"
#include "canopy/algo/ground_profile.h"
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
        return static_cast<size_t>(grid.cellAt(xM, yM).value());  // the points lie on the grid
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
    for (int cell = 0; cell < static_cast<int>(grid.cellCount()); ++cell) {
        if (grid.classId[static_cast<size_t>(cell)] != toByte(ClassId::kObstacle)) continue;
        ++obstacleCells;
        const TerrainGrid::Point centre = grid.cellCentre(cell);
        EXPECT_NEAR(centre.xM, box.xNearM + box.depthM / 2, box.depthM / 2 + gridParams.cellM)
            << "cell " << cell;
        EXPECT_NEAR(centre.yM, yMidM, (box.yMaxM - box.yMinM) / 2 + gridParams.cellM)
            << "cell " << cell;
        EXPECT_LE(grid.heightM[static_cast<size_t>(cell)], box.heightM + 0.05);
        EXPECT_EQ(grid.cost[static_cast<size_t>(cell)], kCostLethal);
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
        const int col = grid.colOf(grid.cellAt(params.xMinM, 0.05).value());
        for (int row = 0; row < grid.heightCells; ++row) {
            const int cellIndex = grid.cellIndex(row, col);
            const double xM = grid.cellCentre(cellIndex).xM;
            // Nearer rows are dense anyway; the last half metre borders pixels
            // beyond the grid, which do not take part in the fill.
            if (xM < 5.0 || xM > params.xMaxM - 0.5) continue;
            const auto cell = static_cast<size_t>(cellIndex);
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
        return grid.cellAt(x, y).value();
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

// ---- piecewise profile ------------------------------------------------------

constexpr int kProfileRows = 480;
constexpr int kProfileColumns = 200;  // pixels per row put into the V-disparity

// V-disparity of a ground whose disparity per row is groundPx(v) (pixels
// spread over the two bins around it, as subpixel matching does), plus an
// optional upright obstacle: a vertical segment at obstacleDisparityPx.
template <typename Profile>
cv::Mat profileVdisp(Profile&& groundPx, int obstacleTopRow = -1, int obstacleBottomRow = -1,
                     int obstacleDisparityPx = 0) {
    cv::Mat vdisp(kProfileRows, kNumDisparities, CV_32SC1, cv::Scalar(0));
    for (int v = 0; v < kProfileRows; ++v) {
        const double d = groundPx(v);
        if (d <= 0.5 || d >= kNumDisparities - 1) continue;
        const int lo = static_cast<int>(std::floor(d));
        const double fraction = d - lo;
        vdisp.at<int>(v, lo) += static_cast<int>(std::lround((1.0 - fraction) * kProfileColumns));
        vdisp.at<int>(v, lo + 1) += static_cast<int>(std::lround(fraction * kProfileColumns));
    }
    // A trunk covers a third of the ground's columns in these rows.
    for (int v = std::max(obstacleTopRow, 0); v <= obstacleBottomRow; ++v)
        vdisp.at<int>(v, obstacleDisparityPx) += kProfileColumns / 3;
    return vdisp;
}

// Downhill beyond a crest: the near ground follows the fitted line, the far
// ground drops away (the V-disparity bends towards smaller disparity).
TEST(GroundProfile, FollowsDownhillBeyondTheCrest) {
    const VDisparityLine line{11.0, 100.0};
    constexpr int kCrestRow = 300;
    constexpr double kFarStepFactor = 1.3;  // far ground: 30 % more disparity per row
    auto truth = [&](int v) {
        const double atCrest = (kCrestRow - line.intercept) / line.slope;
        if (v >= kCrestRow) return (v - line.intercept) / line.slope;
        return atCrest - kFarStepFactor * (kCrestRow - v) / line.slope;
    };
    const cv::Mat vdisp = profileVdisp(truth);
    auto sut = GroundProfile::create(GroundParams{}, kProfileRows);
    ASSERT_TRUE(sut.ok());

    sut->build(vdisp, line, true);

    constexpr double kTolerancePx = 0.3;
    constexpr double kFarRowLineErrorPx = 1.0;  // the straight line is this wrong or worse
    int checked = 0;
    for (int v = 0; v < kProfileRows; ++v) {
        const double t = truth(v);
        if (t < 2.0) continue;
        EXPECT_NEAR(sut->groundDisparityPx(v), t, kTolerancePx) << "row " << v;
        checked += std::abs((v - line.intercept) / line.slope - t) > kFarRowLineErrorPx;
    }
    EXPECT_GT(checked, 20) << "the scene must bend away from the line";
    EXPECT_GT(sut->horizonRow(), static_cast<int>(line.intercept))
        << "downhill moves the horizon down";
}

TEST(GroundProfile, UprightObstacleDoesNotPullTheProfile) {
    const VDisparityLine line{11.0, 100.0};
    auto flat = [&](int v) { return (v - line.intercept) / line.slope; };
    constexpr int kObstacleDisparityPx = 20;
    const int footRow = static_cast<int>(line.intercept + line.slope * kObstacleDisparityPx);
    const cv::Mat vdisp = profileVdisp(flat, footRow - 150, footRow, kObstacleDisparityPx);
    auto sut = GroundProfile::create(GroundParams{}, kProfileRows);
    ASSERT_TRUE(sut.ok());

    sut->build(vdisp, line, true);

    for (int v = footRow - 150; v <= footRow; ++v)
        EXPECT_NEAR(sut->groundDisparityPx(v), flat(v), 0.35) << "row " << v;
}

TEST(GroundProfile, DisabledIsTheLine) {
    const VDisparityLine line{11.0, 100.0};
    const cv::Mat vdisp = profileVdisp([](int) { return 0.0; });
    auto sut = GroundProfile::create(GroundParams{}, kProfileRows);
    ASSERT_TRUE(sut.ok());

    sut->build(vdisp, line, false);

    EXPECT_FLOAT_EQ(sut->groundDisparityPx(400), static_cast<float>((400 - 100.0) / 11.0));
    EXPECT_EQ(sut->groundDisparityPx(50), 0.0f);
    EXPECT_EQ(sut->horizonRow(), 100);
}

TEST(GroundProfile, RejectsEvenWindow) {
    GroundParams params;
    params.profileWindowRows = 8;

    const auto sut = GroundProfile::create(params, kProfileRows);

    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find("ground.profile_window_rows"), std::string::npos);
}

// ---- tracking through pitch vibration -----------------------------------------

TEST(GroundTracker, FiltersSlopeAndFollowsPitch) {
    const CameraModel camera = test::scaledCamera(640, 480);
    const GroundParams params;
    GroundTracker sut(params, camera);
    constexpr double kTrueSlope = 11.0;
    constexpr double kSlopeNoise = 0.8;       // rows per px, alternating sign
    constexpr double kPitchSwingRows = 15.0;  // intercept swing from the vibration
    constexpr double kPivotDisparityPx = 15.0;
    constexpr int kFrames = 40;
    double rawSpread = 0.0, trackedSpread = 0.0;
    for (int i = 0; i < kFrames; ++i) {
        const double slope = kTrueSlope + (i % 2 == 0 ? kSlopeNoise : -kSlopeNoise);
        const double intercept = 100.0 + kPitchSwingRows * std::sin(i * 0.7);
        GroundEstimate estimate = estimateFromLine(camera, {slope, intercept}, 1000);
        const double pivotRow = intercept + slope * kPivotDisparityPx;

        sut.update(estimate, pivotRow, kPivotDisparityPx);

        if (i < 10) continue;  // filter settling
        rawSpread = std::max(rawSpread, std::abs(slope - kTrueSlope));
        trackedSpread = std::max(trackedSpread, std::abs(estimate.vdispSlope - kTrueSlope));
        // The line still passes through this frame's pivot: pitch is followed.
        EXPECT_NEAR(estimate.vdispIntercept + estimate.vdispSlope * kPivotDisparityPx, pivotRow,
                    1e-6);
    }
    EXPECT_LT(trackedSpread, 0.3 * rawSpread);
}

TEST(GroundTracker, HoldsTheLastEstimateForAFewFrames) {
    const CameraModel camera = test::scaledCamera(640, 480);
    GroundParams params;
    params.trackHoldFrames = 2;
    GroundTracker sut(params, camera);
    GroundEstimate good = estimateFromLine(camera, {11.0, 100.0}, 1000);
    sut.update(good, 265.0, 15.0);

    std::vector<bool> valid;
    for (int i = 0; i < 3; ++i) {
        GroundEstimate failed;
        sut.update(failed, 0.0, 0.0);
        valid.push_back(failed.valid);
        if (failed.valid) {
            EXPECT_DOUBLE_EQ(failed.vdispSlope, good.vdispSlope);
        }
    }

    EXPECT_EQ(valid, (std::vector<bool>{true, true, false}));
}

// ---- K-means ------------------------------------------------------------------

std::vector<float> threeBlobs() {
    std::vector<float> points;
    const float centres[3][3] = {{20, 200, 10}, {120, 40, 60}, {170, 120, 200}};
    uint32_t state = 7;
    for (int i = 0; i < 300; ++i) {
        const float* c = centres[i % 3];
        for (int j = 0; j < KMeans::kDims; ++j) {
            state = state * 1664525u + 1013904223u;  // LCG: fixed spread around the centre
            points.push_back(c[j] + static_cast<float>(state >> 24) / 32.0f - 4.0f);
        }
    }
    return points;
}

TEST(KMeans, SameSeedGivesIdenticalClusters) {
    const std::vector<float> points = threeBlobs();
    const int n = static_cast<int>(points.size()) / KMeans::kDims;
    KMeans a, b;
    a.allocate(n, 5);
    b.allocate(n, 5);

    a.run(points.data(), n, 5, 10, 1.0, 99);
    b.run(points.data(), n, 5, 10, 1.0, 99);

    for (int i = 0; i < n; ++i) ASSERT_EQ(a.assignment(i), b.assignment(i)) << "point " << i;
    for (int c = 0; c < 5; ++c)
        for (int j = 0; j < KMeans::kDims; ++j) EXPECT_EQ(a.centre(c)[j], b.centre(c)[j]);
}

TEST(KMeans, SeparatesWellSeparatedBlobs) {
    const std::vector<float> points = threeBlobs();
    const int n = static_cast<int>(points.size()) / KMeans::kDims;
    KMeans sut;
    sut.allocate(n, 3);

    const int iterations = sut.run(points.data(), n, 3, 10, 0.01, 1);

    EXPECT_GE(iterations, 1);
    for (int i = 3; i < n; ++i)  // points i and i % 3 come from the same blob
        EXPECT_EQ(sut.assignment(i), sut.assignment(i % 3)) << "point " << i;
    EXPECT_NE(sut.assignment(0), sut.assignment(1));
    EXPECT_NE(sut.assignment(1), sut.assignment(2));
    EXPECT_NE(sut.assignment(0), sut.assignment(2));
}

TEST_F(GroundScene, KmeansMethodRecoversHeightAndPitch) {
    GroundParams params;
    params.method = GroundMethod::kKmeans;
    auto refiner = GroundFitter::create(params, camera_, kNumDisparities);
    auto sut = KmeansGroundFitter::create(params, camera_, kNumDisparities);
    ASSERT_TRUE(refiner.ok() && sut.ok());
    cv::Mat colour(disparity_.size(), CV_8UC3, cv::Scalar(60, 110, 150));  // brown everywhere

    const GroundEstimate estimate =
        sut->fit(colour, disparity_, hist_.vdisp, hist_.udisp, *refiner);

    ASSERT_TRUE(estimate.valid);
    EXPECT_NEAR(estimate.cameraHeightM, kTrueHeightM, kHeightToleranceM);
    EXPECT_NEAR(estimate.cameraPitchDeg, kTruePitchDeg, kPitchToleranceDeg);
    EXPECT_GT(sut->featureCount(), 0);
}

// ---- densification ------------------------------------------------------------

class GroundFill : public ::testing::Test {
  protected:
    static constexpr int kSize = 40;
    static constexpr int kHorizonRow = 5;
    void SetUp() override {
        labels_.create(kSize, kSize, CV_8UC1);
        labels_.setTo(toByte(ClassId::kGround));
        confidence_.create(kSize, kSize, CV_8UC1);
        confidence_.setTo(255);
        disparity_.create(kSize, kSize, CV_32FC1);
        disparity_.setTo(10.0);
        colour_.create(kSize, kSize, CV_8UC3);
        colour_.setTo(cv::Scalar(60, 110, 150));
    }
    // An invalid-disparity, unlabelled hole.
    void hole(const cv::Rect& r) {
        labels_(r).setTo(toByte(ClassId::kUnknown));
        disparity_(r).setTo(-1.0);
    }
    int fill(const cv::Mat& colour, GroundParams params = {}) {
        auto sut = GroundFiller::create(params, labels_.size());
        EXPECT_TRUE(sut.ok());
        return sut->fill(colour, disparity_, kHorizonRow, labels_, confidence_);
    }
    int labelled(const cv::Rect& r, ClassId id) const {
        return cv::countNonZero(labels_(r) == toByte(id));
    }
    cv::Mat labels_, confidence_, disparity_, colour_;
};

TEST_F(GroundFill, HoleInsideGroundBecomesGround) {
    const cv::Rect h(10, 15, 12, 8);
    hole(h);

    const int filled = fill(colour_);

    EXPECT_EQ(filled, h.area());
    EXPECT_EQ(labelled(h, ClassId::kGround), h.area());
    EXPECT_EQ(confidence_.at<uint8_t>(18, 15), GroundParams{}.fillConfidence);
}

TEST_F(GroundFill, LeftBorderStripBecomesGround) {
    const cv::Rect strip(0, kHorizonRow + 1, 8, kSize - kHorizonRow - 1);  // no search range
    hole(strip);

    fill(cv::Mat());

    EXPECT_EQ(labelled(strip, ClassId::kGround), strip.area());
}

TEST_F(GroundFill, HoleBoundedByObstacleAndWaterStays) {
    const cv::Rect h(10, 15, 12, 8);
    hole(h);
    labels_(cv::Rect(9, 15, 1, 8)).setTo(toByte(ClassId::kObstacle));    // left
    labels_(cv::Rect(22, 15, 1, 8)).setTo(toByte(ClassId::kWater));      // right
    labels_(cv::Rect(10, 14, 12, 1)).setTo(toByte(ClassId::kObstacle));  // above

    fill(colour_);

    EXPECT_EQ(labelled(h, ClassId::kGround), 0);
    EXPECT_EQ(labelled(cv::Rect(22, 15, 1, 8), ClassId::kWater), 8) << "water is never overwritten";
}

TEST_F(GroundFill, HoleOfAnotherColourStays) {
    const cv::Rect h(10, 15, 12, 8);
    hole(h);
    colour_(h).setTo(cv::Scalar(60, 160, 60));  // green bush on brown ground

    fill(colour_);

    EXPECT_EQ(labelled(h, ClassId::kGround), 0);
}

TEST_F(GroundFill, NothingAboveTheHorizon) {
    const cv::Rect h(10, 0, 12, kHorizonRow + 1);
    hole(h);

    fill(colour_);

    EXPECT_EQ(labelled(h, ClassId::kGround), 0);
}

// ---- foot of upright objects -----------------------------------------------------

TEST_F(GroundScene, TrunkFootStaysObstacleWithTheFootRule) {
    scene_.hasTrunk = true;
    disparity_ = test::analyticDisparity(scene_);
    truth_ = test::analyticLabels(scene_);
    hist_ = histogramsOf(disparity_);
    const GroundGeometry geometry(camera_, kTrueHeightM, kTruePitchDeg * M_PI / 180.0);
    auto profile = GroundProfile::create(GroundParams{}, camera_.heightPx);
    ASSERT_TRUE(profile.ok());
    profile->build(hist_.vdisp, geometry.line(), false);
    cv::Mat plain(disparity_.size(), CV_8UC1), withFoot(disparity_.size(), CV_8UC1);
    cv::Mat confidence(disparity_.size(), CV_8UC1);
    labelPixels(disparity_, geometry, GroundParams{}, plain, confidence);
    auto sut = PixelLabeler::create(GroundParams{}, disparity_.size());
    ASSERT_TRUE(sut.ok());

    sut->label(disparity_, geometry, *profile, withFoot, confidence);

    auto trunkAsGround = [&](const cv::Mat& labels) {
        return cv::countNonZero((truth_ == toByte(ClassId::kTrunk)) &
                                (labels == toByte(ClassId::kGround)));
    };
    EXPECT_GT(trunkAsGround(plain), 0) << "the lowest 15 cm of the trunk are ground by height";
    EXPECT_LT(trunkAsGround(withFoot), trunkAsGround(plain) / 3);
    EXPECT_GT(agreement(withFoot, ClassId::kGround), kMinLabelAgreement);
}

// ---- tolerance below the ground ----------------------------------------------

// Far ground matched a little too far lies below the plane by metres' worth
// of height (groundY * error / d): it stays ground; a mirror image well
// below is no ground (a negative hazard unless the water stage claims it).
TEST_F(GroundScene, FarGroundMatchedSlightlyTooFarIsStillGround) {
    const GroundGeometry geometry(camera_, kTrueHeightM, kTruePitchDeg * M_PI / 180.0);
    auto profile = GroundProfile::create(GroundParams{}, camera_.heightPx);
    ASSERT_TRUE(profile.ok());
    profile->build(hist_.vdisp, geometry.line(), false);
    const GroundParams defaults;
    const double tooFarPx = 0.9 * defaults.belowGroundDisparityPx;
    constexpr double kMirrorPx = 3.0;
    // Ground pixels where that error makes 1.2 times the step down
    // (flat ground: groundY is the camera height).
    const double maxDisparityPx = kTrueHeightM * tooFarPx / (1.2 * defaults.maxStepDownM);
    cv::Mat shifted = disparity_.clone(), mirrored = disparity_.clone();
    int farGround = 0;
    for (int v = 0; v < shifted.rows; ++v)
        for (int u = 0; u < shifted.cols; ++u) {
            const float d = disparity_.at<float>(v, u);
            const auto dPx = static_cast<double>(d);
            if (truth_.at<uint8_t>(v, u) != toByte(ClassId::kGround) || !(dPx > kMirrorPx + 0.5) ||
                dPx > maxDisparityPx)
                continue;
            shifted.at<float>(v, u) = d - static_cast<float>(tooFarPx);
            mirrored.at<float>(v, u) = d - static_cast<float>(kMirrorPx);
            ++farGround;
        }
    ASSERT_GT(farGround, 1000);
    auto groundCount = [&](const cv::Mat& disparity, double belowPx) {
        GroundParams params;
        params.belowGroundDisparityPx = belowPx;
        auto sut = PixelLabeler::create(params, disparity.size());
        EXPECT_TRUE(sut.ok());
        cv::Mat labels(disparity.size(), CV_8UC1), confidence(disparity.size(), CV_8UC1);
        sut->label(disparity, geometry, *profile, labels, confidence);
        return cv::countNonZero((truth_ == toByte(ClassId::kGround)) &
                                (labels == toByte(ClassId::kGround)) & (disparity != disparity_));
    };

    EXPECT_GT(groundCount(shifted, defaults.belowGroundDisparityPx), 0.95 * farGround);
    EXPECT_LT(groundCount(shifted, 0.0), 0.05 * farGround);  // metres alone lose them
    EXPECT_LT(groundCount(mirrored, defaults.belowGroundDisparityPx), 0.05 * farGround);
}

}  // namespace
}  // namespace canopy::algo
