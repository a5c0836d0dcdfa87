// Ground-truth geometry of canopy-sim: disparity = f*B/Z for a known plane
// and a known cylinder, labels where the analytic geometry says, and genuine
// stereo correspondence (the right view matches the left at the GT disparity).
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "canopy/common/class_ids.h"
#include "sim_test_support.h"

namespace canopy::sim {
namespace {

using testing::bareFlatScene;
using testing::cleanConfig;

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kDisparityTolerancePx = 1e-3;  // float storage + root finding
constexpr double kLabelRangeM = 40.0;

struct Analytic {
    double focalPx, cxPx, cyPx, baselineM, heightM, pitchRad;

    // Depth of flat ground z = 0 seen in row v (same for every column).
    double groundDepthM(int v) const {
        const double b = (v - cyPx) / focalPx;
        const double denom = b * std::cos(pitchRad) - std::sin(pitchRad);
        return denom > 0.0 ? heightM / denom : -1.0;
    }
};

Analytic analyticOf(const Renderer& r) {
    const auto info = r.sequenceInfo(1);
    return {info.focalPx,   info.cxPx,         info.cyPx,
            info.baselineM, info.mountHeightM, info.mountPitchDeg * kDegToRad};
}

TEST(SimGeometry, FlatGroundDisparityMatchesThePlaneRowByRow) {
    // Arrange
    auto sut = Renderer::create(cleanConfig("simple"), bareFlatScene());
    ASSERT_TRUE(sut.ok()) << sut.error().message;
    const Analytic a = analyticOf(sut.value());
    RenderedFrame frame;
    // Act
    sut->render(0, frame);
    // Assert
    int checkedRows = 0;
    double maxError = 0.0;
    for (int v = 0; v < frame.disparityPx.rows; ++v) {
        const double z = a.groundDepthM(v);
        if (z <= 0.0 || z > kLabelRangeM) continue;
        const double expected = a.focalPx * a.baselineM / z;
        for (int u = 0; u < frame.disparityPx.cols; ++u) {
            ASSERT_EQ(frame.labels.at<uint8_t>(v, u), toByte(ClassId::kGround)) << v << "," << u;
            maxError = std::max(
                maxError,
                std::fabs(static_cast<double>(frame.disparityPx.at<float>(v, u)) - expected));
        }
        ++checkedRows;
    }
    std::printf("flat ground: %d rows, max |d - f*B/Z| = %.2e px\n", checkedRows, maxError);
    EXPECT_GT(checkedRows, frame.disparityPx.rows / 2);
    EXPECT_LT(maxError, kDisparityTolerancePx);
}

TEST(SimGeometry, RowsAboveTheHorizonHaveNoGroundLabel) {
    auto sut = Renderer::create(cleanConfig("simple"), bareFlatScene());
    ASSERT_TRUE(sut.ok());
    const Analytic a = analyticOf(sut.value());
    RenderedFrame frame;
    sut->render(0, frame);
    for (int v = 0; v < frame.labels.rows; ++v) {
        if (a.groundDepthM(v) > 0.0) continue;  // below the horizon
        for (int u = 0; u < frame.labels.cols; ++u) {
            ASSERT_EQ(frame.labels.at<uint8_t>(v, u), toByte(ClassId::kIgnore));
        }
    }
}

class TrunkGeometry : public ::testing::Test {
  protected:
    static constexpr double kTrunkDistanceM = 5.0;
    static constexpr double kTrunkRadiusM = 0.3;
    static constexpr double kRowAboveCentre = 0.2;  // tan of the row angle above the axis
    static constexpr double kWidthTolerancePx = 1.5;
    static constexpr double kRelativeDepthTolerance = 1e-3;

    void SetUp() override {
        ScenePreset scene = bareFlatScene();
        scene.placedTrunks.push_back({kTrunkDistanceM, 0.0, kTrunkRadiusM, 0.0, 0.0});
        auto r = Renderer::create(cleanConfig("simple"), scene);
        ASSERT_TRUE(r.ok()) << r.error().message;
        analytic_ = analyticOf(r.value());
        r->render(0, frame_);
    }

    Analytic analytic_{};
    RenderedFrame frame_;
};

TEST_F(TrunkGeometry, TrunkWidthMatchesItsProjection) {
    const int v =
        static_cast<int>(std::lround(analytic_.cyPx - kRowAboveCentre * analytic_.focalPx));
    const double b = (v - analytic_.cyPx) / analytic_.focalPx;
    // Depth of the trunk axis in this row, centre column.
    const double axisDepthM =
        kTrunkDistanceM / (std::cos(analytic_.pitchRad) + b * std::sin(analytic_.pitchRad));
    const double expectedWidthPx = 2.0 * kTrunkRadiusM * analytic_.focalPx / axisDepthM;
    int width = 0;
    for (int u = 0; u < frame_.labels.cols; ++u) {
        if (frame_.labels.at<uint8_t>(v, u) == toByte(ClassId::kTrunk)) ++width;
    }
    std::printf("trunk width %d px, expected %.2f px\n", width, expectedWidthPx);
    EXPECT_NEAR(width, expectedWidthPx, kWidthTolerancePx);
}

TEST_F(TrunkGeometry, TrunkFrontDisparityIsFocalTimesBaselineOverDepth) {
    const int v =
        static_cast<int>(std::lround(analytic_.cyPx - kRowAboveCentre * analytic_.focalPx));
    const int u = static_cast<int>(std::floor(analytic_.cxPx));
    const double b = (v - analytic_.cyPx) / analytic_.focalPx;
    const double lateralM = (u - analytic_.cxPx) / analytic_.focalPx;  // per metre of depth, tiny
    const double forward = std::cos(analytic_.pitchRad) + b * std::sin(analytic_.pitchRad);
    // Front of the cylinder along this ray (horizontal distance to the axis
    // minus the chord half-depth at the ray's lateral offset).
    const double depthGuess = (kTrunkDistanceM - kTrunkRadiusM) / forward;
    const double offset = lateralM * depthGuess;
    const double frontM =
        kTrunkDistanceM - std::sqrt(kTrunkRadiusM * kTrunkRadiusM - offset * offset);
    const double expectedZ = frontM / forward;
    ASSERT_EQ(frame_.labels.at<uint8_t>(v, u), toByte(ClassId::kTrunk));
    const double z = analytic_.focalPx * analytic_.baselineM /
                     static_cast<double>(frame_.disparityPx.at<float>(v, u));
    EXPECT_NEAR(z, expectedZ, kRelativeDepthTolerance * expectedZ);
}

// Image position of a world point in the left camera.
struct Pixel {
    double u, v;
};

Pixel project(const CameraPose& pose, const Analytic& a, const double point[3]) {
    double rel[3], x = 0.0, y = 0.0, z = 0.0;
    for (int i = 0; i < 3; ++i) rel[i] = point[i] - pose.positionM[i];
    for (int i = 0; i < 3; ++i) {
        x += rel[i] * pose.xAxis[i];
        y += rel[i] * pose.yAxis[i];
        z += rel[i] * pose.zAxis[i];
    }
    return {a.focalPx * x / z + a.cxPx, a.focalPx * y / z + a.cyPx};
}

// Centre column of the trunk-labelled run in row v (-1 if none).
double trunkRunCentre(const cv::Mat& labels, int v) {
    int first = -1, last = -1;
    for (int u = 0; u < labels.cols; ++u) {
        if (labels.at<uint8_t>(v, u) != toByte(ClassId::kTrunk)) continue;
        if (first < 0) first = u;
        last = u;
    }
    return first < 0 ? -1.0 : 0.5 * (first + last);
}

TEST(SimGeometry, SlantedTrunkLeansAlongItsProjectedAxis) {
    // Arrange: a 20 deg trunk leaning to the left (+y), 5 m ahead.
    constexpr double kDistanceM = 5.0;
    constexpr double kRadiusM = 0.2;
    constexpr double kTiltDeg = 20.0;
    constexpr double kLeanLeftAzimuthDeg = 90.0;
    constexpr double kLowHeightM = 0.6;
    constexpr double kHighHeightM = 1.6;
    constexpr double kTolerancePx = 1.5;
    constexpr double kMinLeanPx = 5.0;
    ScenePreset scene = bareFlatScene();
    scene.placedTrunks.push_back({kDistanceM, 0.0, kRadiusM, kTiltDeg, kLeanLeftAzimuthDeg});
    auto sut = Renderer::create(cleanConfig("simple"), scene);
    ASSERT_TRUE(sut.ok());
    const Analytic a = analyticOf(sut.value());
    RenderedFrame frame;
    // Act
    sut->render(0, frame);
    // Assert: the labelled trunk centre follows the projected axis.
    const double lean = std::tan(kTiltDeg * kDegToRad);
    Pixel axis[2];
    const double heights[2] = {kLowHeightM, kHighHeightM};
    for (int i = 0; i < 2; ++i) {
        const double point[3] = {kDistanceM, lean * heights[i], heights[i]};
        axis[i] = project(sut->cameraPose(0), a, point);
        const int v = static_cast<int>(std::lround(axis[i].v));
        EXPECT_NEAR(trunkRunCentre(frame.labels, v), axis[i].u, kTolerancePx)
            << "height " << heights[i];
    }
    EXPECT_GT(axis[0].u - axis[1].u, kMinLeanPx);  // leaning left = smaller u higher up
}

// Mean |left(u, v) - right(u - shift, v)| over ground pixels, grey levels.
double correspondenceError(const RenderedFrame& f, double extraShiftPx) {
    constexpr double kMinDisparityPx = 4.0;
    double sum = 0.0;
    int n = 0;
    for (int v = 0; v < f.left.rows; ++v) {
        for (int u = 0; u < f.left.cols; ++u) {
            if (f.labels.at<uint8_t>(v, u) != toByte(ClassId::kGround)) continue;
            const auto d = static_cast<double>(f.disparityPx.at<float>(v, u));
            if (d < kMinDisparityPx) continue;
            const double ur = u - d + extraShiftPx;
            const int u0 = static_cast<int>(std::floor(ur));
            if (u0 < 0 || u0 + 1 >= f.right.cols) continue;
            const double w = ur - u0;
            for (int c = 0; c < 3; ++c) {
                const double r = (1.0 - w) * f.right.at<cv::Vec3b>(v, u0)[c] +
                                 w * f.right.at<cv::Vec3b>(v, u0 + 1)[c];
                sum += std::fabs(r - f.left.at<cv::Vec3b>(v, u)[c]);
                ++n;
            }
        }
    }
    return n > 0 ? sum / n : 1e9;
}

TEST(SimGeometry, RightViewMatchesLeftAtTheGroundTruthDisparity) {
    constexpr double kWrongShiftPx = 3.0;
    constexpr double kMaxMeanErrorLevels = 6.0;
    auto sut = Renderer::create(cleanConfig("moderate"));
    ASSERT_TRUE(sut.ok());
    RenderedFrame frame;
    sut->render(0, frame);
    const double atTruth = correspondenceError(frame, 0.0);
    const double offTruth = correspondenceError(frame, kWrongShiftPx);
    std::printf("stereo correspondence error: %.2f at GT, %.2f at GT+3 px\n", atTruth, offTruth);
    EXPECT_LT(atTruth, kMaxMeanErrorLevels);
    EXPECT_GT(offTruth, 2.0 * atTruth);
}

}  // namespace
}  // namespace canopy::sim
