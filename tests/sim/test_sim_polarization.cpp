// Polarization physics of canopy-sim: on water the 0 deg side passes the s
// reflection and the 90 deg side the p reflection (ratio Rs/Rp from Fresnel,
// n = 1.33); diffuse surfaces are equal up to the configured gain mismatch.
#include <cmath>

#include <gtest/gtest.h>

#include "canopy/common/class_ids.h"
#include "sim_test_support.h"

namespace canopy::sim {
namespace {

using testing::cleanConfig;
using testing::linearize;
using testing::pixelRay;

// Pixels whose 8-bit values are well inside the range (no clipping, coarse
// quantization kept small).
constexpr int kMinLevel = 20;
constexpr int kMaxLevel = 245;

int sumLevels(const cv::Vec3b& px) {
    return px[0] + px[1] + px[2];
}

bool usable(const cv::Vec3b& px) {
    for (int c = 0; c < 3; ++c) {
        if (px[c] < kMinLevel || px[c] > kMaxLevel) return false;
    }
    return true;
}

double linearSum(const cv::Vec3b& px, double gamma) {
    double s = 0.0;
    for (int c = 0; c < 3; ++c) s += linearize(px[c], gamma);
    return s;
}

TEST(Fresnel, NormalIncidenceAndBrewsterAngle) {
    constexpr double kNormalReflectance = (0.33 / 2.33) * (0.33 / 2.33);
    constexpr double kTolerance = 1e-12;
    const Reflectance normal = fresnelReflectance(1.0, kWaterRefractiveIndex);
    EXPECT_NEAR(normal.rs, kNormalReflectance, kTolerance);
    EXPECT_NEAR(normal.rp, kNormalReflectance, kTolerance);
    const double brewster = std::atan(kWaterRefractiveIndex);
    EXPECT_NEAR(fresnelReflectance(std::cos(brewster), kWaterRefractiveIndex).rp, 0.0, kTolerance);
}

TEST(SimPolarization, WaterIsBrighterOnTheZeroDegreeSideByRsOverRp) {
    // Arrange: the same view rendered through a 0 deg and a 90 deg polarizer
    // (swap the sides), mirror-only water, no noise/gain/jitter.
    constexpr double kRatioTolerance = 0.05;  // relative, mean over pixels
    constexpr int kMinPixels = 200;
    SimConfig zero = cleanConfig("standing-water");
    zero.physics.waterBodyScale = 0.0;
    zero.physics.haze = false;  // air light is unpolarized and would dilute the ratio
    SimConfig ninety = zero;
    ninety.polarizerLeftDeg = 90.0;
    ninety.polarizerRightDeg = 0.0;
    auto sutZero = Renderer::create(zero);
    auto sutNinety = Renderer::create(ninety);
    ASSERT_TRUE(sutZero.ok() && sutNinety.ok());
    RenderedFrame a, b;
    // Act
    sutZero->render(0, a);
    sutNinety->render(0, b);
    // Assert
    const auto info = sutZero->sequenceInfo(1);
    const CameraPose pose = sutZero->cameraPose(0);
    const double gamma = zero.physics.gamma;
    double measuredOverExpected = 0.0;
    double meanRatio = 0.0;
    int n = 0;
    for (int v = 0; v < a.labels.rows; ++v) {
        for (int u = 0; u < a.labels.cols; ++u) {
            if (a.labels.at<uint8_t>(v, u) != toByte(ClassId::kWater)) continue;
            const cv::Vec3b& s = a.left.at<cv::Vec3b>(v, u);
            const cv::Vec3b& p = b.left.at<cv::Vec3b>(v, u);
            if (!usable(s) || !usable(p)) continue;
            const auto ray = pixelRay(pose, info.focalPx, info.cxPx, info.cyPx, u, v);
            const Reflectance r = fresnelReflectance(-ray.d[2], kWaterRefractiveIndex);
            const double ratio = linearSum(s, gamma) / linearSum(p, gamma);
            measuredOverExpected += ratio / (r.rs / r.rp);
            meanRatio += ratio;
            ++n;
        }
    }
    ASSERT_GT(n, kMinPixels);
    measuredOverExpected /= n;
    meanRatio /= n;
    std::printf("water: %d px, mean I0/I90 = %.2f, mean (I0/I90)/(Rs/Rp) = %.3f\n", n, meanRatio,
                measuredOverExpected);
    EXPECT_NEAR(measuredOverExpected, 1.0, kRatioTolerance);
    EXPECT_GT(meanRatio, 2.0);
}

TEST(SimPolarization, DiffuseSurfacesDifferOnlyByTheGainMismatch) {
    // Arrange: a fixed right/left gain; compare ground pixels with their GT
    // correspondence in the right image, in linear units.
    constexpr double kRightGain = 0.92;
    constexpr double kTolerance = 0.015;
    constexpr double kMinDisparityPx = 4.0;
    SimConfig config = cleanConfig("moderate");
    config.physics.fixedRightGain = kRightGain;
    auto sut = Renderer::create(config);
    ASSERT_TRUE(sut.ok());
    RenderedFrame f;
    // Act
    sut->render(0, f);
    // Assert
    double leftSum = 0.0;
    double rightSum = 0.0;
    for (int v = 0; v < f.labels.rows; ++v) {
        for (int u = 0; u < f.labels.cols; ++u) {
            if (f.labels.at<uint8_t>(v, u) != toByte(ClassId::kGround)) continue;
            const auto d = static_cast<double>(f.disparityPx.at<float>(v, u));
            const int ur = static_cast<int>(std::lround(u - d));
            if (d < kMinDisparityPx || ur < 0) continue;
            const cv::Vec3b& l = f.left.at<cv::Vec3b>(v, u);
            const cv::Vec3b& r = f.right.at<cv::Vec3b>(v, ur);
            if (!usable(l) || !usable(r)) continue;
            leftSum += linearSum(l, config.physics.gamma);
            rightSum += linearSum(r, config.physics.gamma);
        }
    }
    ASSERT_GT(leftSum, 0.0);
    std::printf("ground: right/left linear ratio %.4f (configured %.2f)\n", rightSum / leftSum,
                kRightGain);
    EXPECT_NEAR(rightSum / leftSum, kRightGain, kTolerance);
}

TEST(SimPolarization, DefaultSequenceHasWaterDarkerOnTheNinetyDegreeSide) {
    // With everything on (noise, gain mismatch, murky water) the right (90 deg)
    // view is still darker on water than the left at the GT correspondence.
    constexpr double kMinContrast = 1.2;
    SimConfig config = cleanConfig("standing-water");
    config.physics = PhysicsKnobs{};
    auto sut = Renderer::create(config);
    ASSERT_TRUE(sut.ok());
    RenderedFrame f;
    sut->render(0, f);
    long leftLevels = 0;
    long rightLevels = 0;
    for (int v = 0; v < f.labels.rows; ++v) {
        for (int u = 0; u < f.labels.cols; ++u) {
            if (f.labels.at<uint8_t>(v, u) != toByte(ClassId::kWater)) continue;
            const int ur = static_cast<int>(
                std::lround(u - static_cast<double>(f.disparityPx.at<float>(v, u))));
            if (ur < 0) continue;
            leftLevels += sumLevels(f.left.at<cv::Vec3b>(v, u));
            rightLevels += sumLevels(f.right.at<cv::Vec3b>(v, ur));
        }
    }
    ASSERT_GT(rightLevels, 0);
    EXPECT_GT(static_cast<double>(leftLevels) / static_cast<double>(rightLevels), kMinContrast);
}

}  // namespace
}  // namespace canopy::sim
