// WaterDetector on constructed inputs: flat ground seen by a pitched camera,
// a world-fixed texture seen by both views (the right one through its own
// gain), and optionally a rectangular water patch on the ground that is
// brighter in the reference (0 deg) view by a known factor and has no
// stereo match.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include <opencv2/imgproc.hpp>

#include "canopy/algo/ground_geometry.h"
#include "canopy/algo/water.h"
#include "canopy/common/class_ids.h"
#include "synthetic_scene.h"

namespace canopy::algo {
namespace {

constexpr int kWidthPx = 320;
constexpr int kHeightPx = 240;
constexpr double kHeightM = 1.3;
constexpr double kPitchDeg = -15.0;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;

// Water patch on the ground, vehicle frame (x forward, y left), metres.
constexpr double kPatchNearM = 4.0;
constexpr double kPatchFarM = 6.0;
constexpr double kPatchHalfWidthM = 1.0;
constexpr double kWaterReferenceLevel = 150.0;  // grey level of the patch in the 0 deg view
constexpr double kPolarizationFactor = 1.5;     // reference / polarized on the patch

constexpr double kTextureMean = 110.0;  // grey levels
constexpr double kTextureAmplitude = 35.0;
constexpr double kTextureWavelengthXM = 0.11;  // along the ground
constexpr double kTextureWavelengthYM = 0.07;

constexpr uint8_t kMinWaterConfidence = 128;  // a decision is at least "likely"
constexpr double kGainTolerance = 0.03;       // relative
constexpr int kBboxTolerancePx = 3;
constexpr double kRangeToleranceM = 0.15;
constexpr double kAreaTolerance = 0.15;     // relative
constexpr double kMinFoundFraction = 0.99;  // of the patch's pixels (opening trims corners)
constexpr int kEdgeRingPx = 2;              // stray water only this close to the patch (the 5x5
                                            // brightness window straddles its edge)

struct Scene {
    double rightGain = 1.0;       // right image = scene radiance * rightGain
    bool water = true;            // patch present
    bool referenceIsLeft = true;  // the patch is brighter in this view
    double polarization = kPolarizationFactor;
};

struct Frame {
    cv::Mat leftGray, rightGray, disparity, labels, confidence;
};

class WaterTest : public ::testing::Test {
  protected:
    WaterTest()
        : camera_(test::scaledCamera(kWidthPx, kHeightPx)),
          geometry_(camera_, kHeightM, kPitchDeg * kRadPerDeg) {}

    double groundDisparity(int v) const {
        const VDisparityLine line = geometry_.line();
        return (v - line.intercept) / line.slope;
    }

    bool inPatch(double xM, double yM) const {
        return xM >= kPatchNearM && xM <= kPatchFarM && std::abs(yM) <= kPatchHalfWidthM;
    }

    static double texture(double xM, double yM) {
        const double tau = 2.0 * std::numbers::pi;
        return kTextureMean + kTextureAmplitude * std::sin(tau * xM / kTextureWavelengthXM) *
                                  std::sin(tau * yM / kTextureWavelengthYM);
    }

    // Radiance of the ground point under left column uLeft, as the
    // reference (refView) or polarized view sees it.
    double radiance(const Scene& s, int v, double uLeft, bool refView) const {
        const double d = groundDisparity(v);
        const double x = geometry_.forwardM(v, d);
        const double y = geometry_.lateralM(uLeft, d);
        if (!(s.water && inPatch(x, y))) return texture(x, y);
        return refView ? kWaterReferenceLevel : kWaterReferenceLevel / s.polarization;
    }

    Frame render(const Scene& s) const {
        Frame f;
        const cv::Size size(kWidthPx, kHeightPx);
        f.leftGray = cv::Mat::zeros(size, CV_8UC1);
        f.rightGray = cv::Mat::zeros(size, CV_8UC1);
        f.disparity = cv::Mat(size, CV_32FC1, cv::Scalar(-1.0));
        f.labels = cv::Mat::zeros(size, CV_8UC1);
        f.confidence = cv::Mat::zeros(size, CV_8UC1);
        for (int v = 0; v < kHeightPx; ++v) {
            const double d = groundDisparity(v);
            if (!(d > 0.5)) continue;  // sky above the horizon stays black
            for (int u = 0; u < kWidthPx; ++u) {
                const double x = geometry_.forwardM(v, d);
                const bool water = s.water && inPatch(x, geometry_.lateralM(u, d));
                const double left = radiance(s, v, u, s.referenceIsLeft);
                const double right = s.rightGain * radiance(s, v, u + d, !s.referenceIsLeft);
                f.leftGray.at<uint8_t>(v, u) = cv::saturate_cast<uint8_t>(left);
                f.rightGray.at<uint8_t>(v, u) = cv::saturate_cast<uint8_t>(right);
                f.disparity.at<float>(v, u) = water ? -1.0f : static_cast<float>(d);
                f.labels.at<uint8_t>(v, u) = toByte(water ? ClassId::kUnknown : ClassId::kGround);
            }
        }
        return f;
    }

    WaterDetector makeSut(bool referenceIsLeft, double persistenceAlpha = 0.0) const {
        WaterParams params;
        params.persistenceAlpha = persistenceAlpha;
        auto sut = WaterDetector::create(params, camera_, referenceIsLeft);
        EXPECT_TRUE(sut.ok()) << (sut.ok() ? "" : sut.error().message);
        return std::move(sut.value());
    }

    void detect(WaterDetector& sut, Frame& f, WaterOutput& out) const {
        sut.detect(cv::Mat(), f.leftGray, f.rightGray, f.disparity, geometry_, f.labels,
                   f.confidence, out);
    }

    // Patch pixels of a rendered frame: no disparity below the horizon.
    static cv::Mat patchMask(const Frame& f) { return (f.disparity < 0.0f) & (f.leftGray > 0); }

    // Image bounding box of the patch (inclusive), from the rendered labels.
    cv::Rect patchBox(const Scene& s) const {
        const Frame f = render(s);
        cv::Mat mask = patchMask(f);
        return cv::boundingRect(mask);
    }

    int countWater(const cv::Mat& labels) const {
        return cv::countNonZero(labels == toByte(ClassId::kWater));
    }

    // (Nearly) every patch pixel is water, with a confidence; (nearly)
    // nothing else is.
    void expectWaterIsPatch(const Frame& frame) const {
        const cv::Mat patch = patchMask(frame);
        const cv::Mat water = frame.labels == toByte(ClassId::kWater);
        const int patchPixels = cv::countNonZero(patch);
        const int found = cv::countNonZero(patch & water);
        EXPECT_GE(found, kMinFoundFraction * patchPixels);
        cv::Mat near;
        cv::dilate(patch, near, cv::Mat::ones(2 * kEdgeRingPx + 1, 2 * kEdgeRingPx + 1, CV_8UC1));
        EXPECT_EQ(cv::countNonZero(water & ~near), 0);
        EXPECT_EQ(cv::countNonZero(water & (frame.confidence < kMinWaterConfidence)), 0);
    }

    CameraModel camera_;
    GroundGeometry geometry_;
};

TEST_F(WaterTest, FindsPatchWithBoundingBoxAndRange) {
    const Scene scene;
    Frame frame = render(scene);
    WaterDetector sut = makeSut(true);
    WaterOutput out;

    detect(sut, frame, out);

    const cv::Rect box = patchBox(scene);
    ASSERT_EQ(out.bodyCount, 1);
    const WaterBody& body = out.bodies[0];
    EXPECT_NEAR(body.uMinPx, box.x, kBboxTolerancePx);
    EXPECT_NEAR(body.uMaxPx, box.x + box.width - 1, kBboxTolerancePx);
    EXPECT_NEAR(body.vMinPx, box.y, kBboxTolerancePx);
    EXPECT_NEAR(body.vMaxPx, box.y + box.height - 1, kBboxTolerancePx);
    EXPECT_NEAR(body.nearestRangeM, kPatchNearM, kRangeToleranceM);
    EXPECT_NEAR(out.gainRatio, 1.0, kGainTolerance);
    EXPECT_GT(body.confidence, 0.5);
    expectWaterIsPatch(frame);
    EXPECT_EQ(body.pixelCount, countWater(frame.labels));
}

TEST_F(WaterTest, OutlineCoversThePatchOnTheGround) {
    const Scene scene;
    Frame frame = render(scene);
    WaterDetector sut = makeSut(true);
    WaterOutput out;

    detect(sut, frame, out);

    ASSERT_EQ(out.bodyCount, 1);
    const WaterBody& body = out.bodies[0];
    const double patchAreaM2 = (kPatchFarM - kPatchNearM) * 2.0 * kPatchHalfWidthM;
    EXPECT_NEAR(body.areaM2, patchAreaM2, kAreaTolerance * patchAreaM2);
    ASSERT_GE(body.outlineCount, 3);
    for (int i = 0; i < body.outlineCount; ++i) {
        EXPECT_NEAR(body.outlineXM[i], 0.5 * (kPatchNearM + kPatchFarM),
                    0.5 * (kPatchFarM - kPatchNearM) + kRangeToleranceM);
        EXPECT_LE(std::abs(body.outlineYM[i]), kPatchHalfWidthM + kRangeToleranceM);
    }
}

TEST_F(WaterTest, DryGroundWithGainMismatchHasNoWaterAndEstimatesGain) {
    constexpr double kRightGain = 1.22;  // right camera brighter: G = 1 / 1.22
    Scene scene;
    scene.water = false;
    scene.rightGain = kRightGain;
    Frame frame = render(scene);
    WaterDetector sut = makeSut(true);
    WaterOutput out;

    detect(sut, frame, out);

    EXPECT_EQ(out.bodyCount, 0);
    EXPECT_EQ(countWater(frame.labels), 0);
    EXPECT_NEAR(out.gainRatio, 1.0 / kRightGain, kGainTolerance / kRightGain);
}

TEST_F(WaterTest, GainMismatchDoesNotHideOrFakeWater) {
    constexpr double kRightGain = 0.85;  // right camera darker: looks "polarized" everywhere
    Scene scene;
    scene.rightGain = kRightGain;
    Frame frame = render(scene);
    WaterDetector sut = makeSut(true);
    WaterOutput out;

    detect(sut, frame, out);

    EXPECT_EQ(out.bodyCount, 1);
    EXPECT_NEAR(out.gainRatio, 1.0 / kRightGain, kGainTolerance / kRightGain);
    expectWaterIsPatch(frame);
}

TEST_F(WaterTest, ReferenceOnTheRightIsFoundOnlyWithTheRightMapping) {
    Scene scene;
    scene.referenceIsLeft = false;  // the patch is brighter in the right view
    Frame right = render(scene);
    Frame wrong = render(scene);
    WaterDetector sut = makeSut(false);
    WaterDetector mismapped = makeSut(true);
    WaterOutput out, outWrong;

    detect(sut, right, out);
    detect(mismapped, wrong, outWrong);

    ASSERT_EQ(out.bodyCount, 1);
    EXPECT_NEAR(out.bodies[0].nearestRangeM, kPatchNearM, kRangeToleranceM);
    EXPECT_EQ(outWrong.bodyCount, 0);  // seen from the wrong side the patch is darker
}

TEST_F(WaterTest, EvidencePersistsAcrossFrames) {
    Scene wet;
    Scene faded = wet;
    // The patch's polarization signal weakens (e.g. a cloud): alone no
    // longer enough, still more than dry ground shows.
    constexpr double kWeakPolarization = 1.025;
    faded.polarization = kWeakPolarization;
    WaterDetector sut = makeSut(true, 0.5);
    WaterDetector memoryless = makeSut(true, 0.0);
    WaterOutput out, outMemoryless;
    Frame first = render(wet), firstCopy = render(wet);
    detect(sut, first, out);
    detect(memoryless, firstCopy, outMemoryless);
    ASSERT_EQ(out.bodyCount, 1);
    ASSERT_EQ(outMemoryless.bodyCount, 1);
    Frame second = render(faded), secondCopy = render(faded);

    detect(sut, second, out);
    detect(memoryless, secondCopy, outMemoryless);

    EXPECT_EQ(out.bodyCount, 1);
    EXPECT_EQ(outMemoryless.bodyCount, 0);
    // ...and decays: a few more faded frames forget it.
    constexpr int kDecayFrames = 4;
    for (int i = 0; i < kDecayFrames; ++i) {
        Frame next = render(faded);
        detect(sut, next, out);
    }
    EXPECT_EQ(out.bodyCount, 0);
}

TEST_F(WaterTest, SameInputSameOutput) {
    Scene scene;
    scene.rightGain = 0.93;
    Frame a = render(scene), b = render(scene);
    WaterDetector first = makeSut(true, 0.3), second = makeSut(true, 0.3);
    WaterOutput outA, outB;

    detect(first, a, outA);
    detect(second, b, outB);

    EXPECT_EQ(cv::countNonZero(a.labels != b.labels), 0);
    EXPECT_EQ(cv::countNonZero(a.confidence != b.confidence), 0);
    ASSERT_EQ(outA.bodyCount, outB.bodyCount);
    EXPECT_EQ(outA.gainRatio, outB.gainRatio);
    for (int i = 0; i < outA.bodyCount; ++i) {
        EXPECT_EQ(outA.bodies[i].pixelCount, outB.bodies[i].pixelCount);
        EXPECT_EQ(outA.bodies[i].areaM2, outB.bodies[i].areaM2);
    }
}

TEST_F(WaterTest, WrongSizedInputFindsNothing) {
    Frame frame = render(Scene{});
    cv::Mat small;
    cv::resize(frame.rightGray, small, cv::Size(kWidthPx / 2, kHeightPx / 2));
    WaterDetector sut = makeSut(true);
    WaterOutput out;

    sut.detect(cv::Mat(), frame.leftGray, small, frame.disparity, geometry_, frame.labels,
               frame.confidence, out);

    EXPECT_EQ(out.bodyCount, 0);
    EXPECT_EQ(countWater(frame.labels), 0);
}

// window_px's own range is the config's; the detector refuses a window the
// image cannot hold.
TEST(WaterParamsTest, WindowLargerThanTheImageIsNamed) {
    WaterParams params;
    params.windowPx = kHeightPx + 1;

    auto sut = WaterDetector::create(params, test::scaledCamera(kWidthPx, kHeightPx), true);

    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find("water.window_px"), std::string::npos);
}

}  // namespace
}  // namespace canopy::algo
