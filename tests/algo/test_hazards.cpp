// Hazards by geometry (PixelLabeler, labeler.h) on analytic disparity: what
// stands higher than the traversable step up or lies deeper than the step
// down below the fitted ground is obstacle, whatever its shape; the ground
// reference follows a cross-slope; a ditch cell in the map carries its
// negative height.
#include <gtest/gtest.h>

#include <cmath>

#include "canopy/algo/grid_mapper.h"
#include "canopy/algo/ground_geometry.h"
#include "canopy/algo/ground_profile.h"
#include "canopy/algo/labeler.h"
#include "canopy/algo/vdisparity.h"
#include "canopy/common/class_ids.h"
#include "synthetic_scene.h"

namespace canopy::algo {
namespace {

constexpr int kNumDisparities = 64;
constexpr double kHeightM = 1.3;
constexpr double kPitchDeg = -15.0;
constexpr double kBoxNearM = 5.0;
constexpr double kMinShare = 0.95;
constexpr double kDitchNearM = 5.0;  // ditch across the whole view, x in [near, far]
constexpr double kDitchFarM = 8.0;
constexpr double kDitchDepthM = 0.5;

class Hazards : public ::testing::Test {
  protected:
    void SetUp() override {
        scene_.camera = test::scaledCamera(640, 480);
        scene_.trueHeightM = kHeightM;
        scene_.truePitchDeg = kPitchDeg;
        scene_.hasBox = false;
    }

    GroundGeometry geometry() const { return {scene_.camera, kHeightM, kPitchDeg * M_PI / 180.0}; }

    // Labels with the frame path's profile (enabled: it tracks this disparity).
    cv::Mat label(const cv::Mat& disparity) {
        cv::Mat vdisp, udisp;
        allocateHistograms(disparity.size(), kNumDisparities, vdisp, udisp);
        computeUVDisparity(disparity, vdisp, udisp);
        auto profile = GroundProfile::create(params_, disparity.rows);
        EXPECT_TRUE(profile.ok());
        profile->build(vdisp, geometry().line(), true);
        auto sut = PixelLabeler::create(params_, disparity.size());
        EXPECT_TRUE(sut.ok());
        cv::Mat labels(disparity.size(), CV_8UC1), confidence(disparity.size(), CV_8UC1);
        sut->label(disparity, geometry(), *profile, labels, confidence);
        lateralGradient_ = sut->lateralGradient();
        confidence_ = confidence;
        return labels;
    }

    // Share of the pixels in `mask` labelled `id`.
    static double share(const cv::Mat& labels, const cv::Mat& mask, ClassId id) {
        const int total = cv::countNonZero(mask);
        EXPECT_GT(total, 0);
        return static_cast<double>(cv::countNonZero(mask & (labels == toByte(id)))) / total;
    }

    test::SceneSpec scene_;
    GroundParams params_;
    double lateralGradient_ = 0.0;
    cv::Mat confidence_;
};

TEST_F(Hazards, BoxTallerThanTheStepUpIsObstacle) {
    scene_.hasBox = true;
    scene_.box = {kBoxNearM, 0.5, -0.5, 0.5, 0.4};
    const cv::Mat disparity = test::analyticDisparity(scene_);
    const cv::Mat truth = test::analyticLabels(scene_);

    const cv::Mat labels = label(disparity);

    // The box's pixels above the step up, and most of the box over all.
    const GroundGeometry g = geometry();
    cv::Mat high = cv::Mat::zeros(disparity.size(), CV_8UC1);
    for (int v = 0; v < disparity.rows; ++v)
        for (int u = 0; u < disparity.cols; ++u) {
            const auto d = static_cast<double>(disparity.at<float>(v, u));
            high.at<uint8_t>(v, u) =
                truth.at<uint8_t>(v, u) == toByte(ClassId::kObstacle) &&
                        g.heightAboveGroundM(v, d) > GroundParams{}.maxHeightAboveGroundM
                    ? 255
                    : 0;
        }
    EXPECT_GT(share(labels, high, ClassId::kObstacle), kMinShare);
    EXPECT_GT(share(labels, truth == toByte(ClassId::kObstacle), ClassId::kObstacle), 0.7);
    EXPECT_GT(share(labels, truth == toByte(ClassId::kGround), ClassId::kGround), kMinShare);
}

TEST_F(Hazards, BumpUnderTheStepUpStaysGround) {
    scene_.hasBox = true;
    scene_.box = {kBoxNearM, 0.5, -0.5, 0.5, 0.1};
    const cv::Mat disparity = test::analyticDisparity(scene_);
    const cv::Mat truth = test::analyticLabels(scene_);

    const cv::Mat labels = label(disparity);

    EXPECT_GT(share(labels, truth == toByte(ClassId::kObstacle), ClassId::kGround), kMinShare);
}

// Flat ground with a ditch across the whole view: a ray that passes the near
// edge meets the bottom (kDitchDepthM lower) or the far wall.
cv::Mat ditchDisparity(const test::SceneSpec& scene, const GroundGeometry& g, cv::Mat& bottom) {
    cv::Mat disparity = test::analyticDisparity(scene);
    bottom = cv::Mat::zeros(disparity.size(), CV_8UC1);
    const double baselineM = scene.camera.baselineM;
    for (int v = 0; v < disparity.rows; ++v) {
        const double k = g.rowHeightFactor(v);
        const double forward = g.rowForwardFactor(v);
        if (!(k > 0.0)) continue;
        // Flat ground: d = B*k/h, x = B*g/d = h*g/k; the bottom: (h + depth)*g/k.
        const double groundXM = kHeightM * forward / k;
        if (groundXM < kDitchNearM || groundXM > kDitchFarM) continue;
        const double bottomXM = (kHeightM + kDitchDepthM) * forward / k;
        const bool onBottom = bottomXM <= kDitchFarM;
        const double d =
            onBottom ? baselineM * k / (kHeightM + kDitchDepthM) : baselineM * forward / kDitchFarM;
        disparity.row(v).setTo(static_cast<float>(d));
        if (onBottom) bottom.row(v).setTo(255);
    }
    return disparity;
}

TEST_F(Hazards, DitchDeeperThanTheStepDownIsObstacleAndMapsNegative) {
    cv::Mat bottom;
    const cv::Mat disparity = ditchDisparity(scene_, geometry(), bottom);
    ASSERT_GT(cv::countNonZero(bottom), 0);

    const cv::Mat labels = label(disparity);

    EXPECT_GT(share(labels, bottom, ClassId::kObstacle), kMinShare);
    auto mapper = GridMapper::create(GridParams{}, disparity.cols);
    ASSERT_TRUE(mapper.ok());
    TerrainGrid grid;
    mapper->prepare(grid);
    mapper->update(labels, confidence_, disparity, geometry(), grid);
    // Bottom pixels seen straight ahead land beyond the near edge.
    const double bottomXM = (kDitchNearM + kDitchFarM) / 2.0 + 0.5;
    const auto cell = static_cast<size_t>(grid.cellAt(bottomXM, 0.0).value());
    EXPECT_EQ(grid.classId[cell], toByte(ClassId::kObstacle));
    EXPECT_NEAR(grid.heightM[cell], -kDitchDepthM, 0.1);
}

TEST_F(Hazards, ShallowDipStaysGround) {
    // A dip half the step down deep is traversable.
    cv::Mat disparity = test::analyticDisparity(scene_);
    const GroundGeometry g = geometry();
    const double dipM = GroundParams{}.maxStepDownM / 2.0;
    cv::Mat dip = cv::Mat::zeros(disparity.size(), CV_8UC1);
    for (int v = 0; v < disparity.rows; ++v) {
        const double k = g.rowHeightFactor(v);
        if (!(k > 0.0)) continue;
        const double groundXM = kHeightM * g.rowForwardFactor(v) / k;
        if (groundXM < kDitchNearM || groundXM > kDitchFarM) continue;
        disparity.row(v).setTo(static_cast<float>(scene_.camera.baselineM * k / (kHeightM + dipM)));
        dip.row(v).setTo(255);
    }

    const cv::Mat labels = label(disparity);

    EXPECT_GT(share(labels, dip, ClassId::kGround), kMinShare);
}

constexpr double kCrossSlope = 0.15;

// Ground falling to the right by kCrossSlope: d = B*(k(v) - s*(u - cx))/h
// (a plane is linear in u, v, d).
cv::Mat crossSlopeDisparity(const CameraModel& camera, const GroundGeometry& g) {
    cv::Mat disparity(camera.heightPx, camera.widthPx, CV_32FC1, cv::Scalar(-1.0));
    for (int v = 0; v < disparity.rows; ++v)
        for (int u = 0; u < disparity.cols; ++u) {
            const double d = camera.baselineM *
                             (g.rowHeightFactor(v) - kCrossSlope * (u - camera.cxPx)) / kHeightM;
            if (d > 1.0 && d < kNumDisparities - 1)
                disparity.at<float>(v, u) = static_cast<float>(d);
        }
    return disparity;
}

TEST_F(Hazards, CrossSlopeStaysGroundWithTheCrossSlopeTerm) {
    params_.crossSlopeEnabled = true;
    const cv::Mat disparity = crossSlopeDisparity(scene_.camera, geometry());

    const cv::Mat labels = label(disparity);

    EXPECT_NEAR(lateralGradient_, -kCrossSlope * scene_.camera.baselineM / kHeightM, 1e-3);
    EXPECT_GT(share(labels, disparity > 0.0f, ClassId::kGround), kMinShare);
}

TEST_F(Hazards, CrossSlopeTermIsOffByDefault) {
    const cv::Mat disparity = crossSlopeDisparity(scene_.camera, geometry());

    const cv::Mat labels = label(disparity);

    EXPECT_EQ(lateralGradient_, 0.0);
    EXPECT_LT(share(labels, disparity > 0.0f, ClassId::kGround), kMinShare);
}

}  // namespace
}  // namespace canopy::algo
