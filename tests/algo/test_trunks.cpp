// TrunkDetector on constructed inputs: a ray-cast scene of flat ground with
// cylinders (trunks) and boxes (rocks), exact disparity, a textured grey
// image, and labels as labelPixels would give them (ground / obstacle).
// Plus the full pipeline on a canopy-sim trunk.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/algo/ground_geometry.h"
#include "canopy/algo/pipeline.h"
#include "canopy/algo/trunk_detector.h"
#include "canopy/common/class_ids.h"
#include "canopy/sim/renderer.h"
#include "sim_test_support.h"

namespace canopy::algo {
namespace {

constexpr int kWidthPx = 320;
constexpr int kHeightPx = 240;
constexpr double kFocalPx = 250.0;
constexpr double kBaselineM = 0.12;
constexpr double kMountHeightM = 1.3;
constexpr double kMountPitchDeg = -15.0;
constexpr double kTrunkLengthM = 12.0;  // reaches above the image
constexpr double kRadPerDeg = std::numbers::pi / 180.0;
constexpr uint8_t kGroundGrey = 150;
constexpr uint8_t kTrunkGrey = 70;
constexpr uint8_t kRockGrey = 110;
constexpr int kTextureAmplitude = 20;  // grey levels of deterministic noise

struct Vec {
    double x = 0, y = 0, z = 0;
};
Vec operator+(Vec a, Vec b) {
    return {a.x + b.x, a.y + b.y, a.z + b.z};
}
Vec operator-(Vec a, Vec b) {
    return {a.x - b.x, a.y - b.y, a.z - b.z};
}
Vec operator*(Vec a, double s) {
    return {a.x * s, a.y * s, a.z * s};
}
double dot(Vec a, Vec b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

// World: x forward, y left, z up; base on the ground z = 0.
struct Cylinder {
    Vec base;
    double radiusM = 0.2;
    double tiltDeg = 0.0;    // lean from vertical, towards +y (left)
    double towardDeg = 0.0;  // and towards the camera (-x)
    double lengthM = kTrunkLengthM;
    Vec axis() const {
        const Vec a{-std::tan(towardDeg * kRadPerDeg), std::tan(tiltDeg * kRadPerDeg), 1.0};
        return a * (1.0 / std::sqrt(dot(a, a)));
    }
};
struct Box {
    Vec min, max;
};

struct Scene {
    std::vector<Cylinder> trunks;
    std::vector<Box> rocks;
};

struct Rendered {
    cv::Mat gray, disparity, labels, confidence;
    cv::Mat truthTrunk;  // CV_8UC1, 1 where a cylinder is hit
};

CameraModel camera() {
    CameraModel c;
    c.widthPx = kWidthPx;
    c.heightPx = kHeightPx;
    c.focalPx = kFocalPx;
    c.cxPx = kWidthPx / 2.0;
    c.cyPx = kHeightPx / 2.0;
    c.baselineM = kBaselineM;
    c.mountHeightM = kMountHeightM;
    c.mountPitchDeg = kMountPitchDeg;
    return c;
}

GroundGeometry geometry() {
    return GroundGeometry(camera(), kMountHeightM, kMountPitchDeg * kRadPerDeg);
}

// Ray parameter s (= depth along the optical axis, the ray is scaled so)
// where origin + s*dir meets the cylinder's side, if it does.
std::optional<double> hitCylinder(const Cylinder& c, Vec origin, Vec dir) {
    const Vec a = c.axis();
    const Vec w = origin - c.base;
    const Vec dp = dir - a * dot(dir, a);
    const Vec wp = w - a * dot(w, a);
    const double qa = dot(dp, dp), qb = 2.0 * dot(wp, dp), qc = dot(wp, wp) - c.radiusM * c.radiusM;
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc < 0.0 || qa <= 0.0) return std::nullopt;
    const double s = (-qb - std::sqrt(disc)) / (2.0 * qa);
    const double along = dot(w + dir * s, a);
    if (s <= 0.0 || along < 0.0 || along > c.lengthM) return std::nullopt;
    return s;
}

std::optional<double> hitBox(const Box& b, Vec origin, Vec dir) {
    double lo = 0.0, hi = 1e9;
    const double o[3] = {origin.x, origin.y, origin.z}, d[3] = {dir.x, dir.y, dir.z};
    const double mn[3] = {b.min.x, b.min.y, b.min.z}, mx[3] = {b.max.x, b.max.y, b.max.z};
    for (int i = 0; i < 3; ++i) {
        if (std::abs(d[i]) < 1e-12) {
            if (o[i] < mn[i] || o[i] > mx[i]) return std::nullopt;
            continue;
        }
        double t0 = (mn[i] - o[i]) / d[i], t1 = (mx[i] - o[i]) / d[i];
        if (t0 > t1) std::swap(t0, t1);
        lo = std::max(lo, t0);
        hi = std::min(hi, t1);
    }
    if (lo > hi || lo <= 0.0) return std::nullopt;
    return lo;
}

// Deterministic texture in [-amplitude, amplitude].
int texture(int u, int v, int amplitude) {
    const uint32_t h =
        (static_cast<uint32_t>(u) * 73856093u) ^ (static_cast<uint32_t>(v) * 19349663u);
    return static_cast<int>((h >> 8) % static_cast<uint32_t>(2 * amplitude + 1)) - amplitude;
}

Rendered render(const Scene& scene) {
    const double tilt = -kMountPitchDeg * kRadPerDeg;
    const Vec zc{std::cos(tilt), 0.0, -std::sin(tilt)};
    const Vec xc{0.0, -1.0, 0.0};
    const Vec yc{-std::sin(tilt), 0.0, -std::cos(tilt)};
    const Vec origin{0.0, 0.0, kMountHeightM};
    Rendered r;
    r.gray.create(kHeightPx, kWidthPx, CV_8UC1);
    r.disparity.create(kHeightPx, kWidthPx, CV_32FC1);
    r.labels.create(kHeightPx, kWidthPx, CV_8UC1);
    r.confidence = cv::Mat::zeros(kHeightPx, kWidthPx, CV_8UC1);
    r.truthTrunk = cv::Mat::zeros(kHeightPx, kWidthPx, CV_8UC1);
    for (int v = 0; v < kHeightPx; ++v) {
        for (int u = 0; u < kWidthPx; ++u) {
            const Vec dir = zc + xc * ((u - kWidthPx / 2.0) / kFocalPx) +
                            yc * ((v - kHeightPx / 2.0) / kFocalPx);
            double best = 1e9;
            int kind = 0;  // 0 sky, 1 ground, 2 trunk, 4 rock
            if (dir.z < 0.0) {
                best = -kMountHeightM / dir.z;
                kind = 1;
            }
            for (const Cylinder& c : scene.trunks) {
                if (auto s = hitCylinder(c, origin, dir); s && *s < best) {
                    best = *s;
                    kind = 2;
                }
            }
            for (const Box& b : scene.rocks) {
                if (auto s = hitBox(b, origin, dir); s && *s < best) {
                    best = *s;
                    kind = 4;
                }
            }
            const uint8_t grey = kind == 1 ? kGroundGrey : kind == 2 ? kTrunkGrey : kRockGrey;
            r.gray.at<uint8_t>(v, u) =
                static_cast<uint8_t>(std::clamp(grey + texture(u, v, kTextureAmplitude), 0, 255));
            r.disparity.at<float>(v, u) =
                kind == 0 ? -1.0f : static_cast<float>(kFocalPx * kBaselineM / best);
            r.labels.at<uint8_t>(v, u) = toByte(kind == 0   ? ClassId::kUnknown
                                                : kind == 1 ? ClassId::kGround
                                                            : ClassId::kObstacle);
            r.truthTrunk.at<uint8_t>(v, u) = kind == 2;
        }
    }
    return r;
}

TrunkDetector makeDetector(const TrunkParams& params = TrunkParams{}) {
    auto created = TrunkDetector::create(params, camera(), DisparityParams{}, GroundParams{});
    EXPECT_TRUE(created.ok());
    return std::move(created.value());
}

// Fraction of truth-trunk pixels (within maxDepthM) labelled trunk.
double trunkRecall(const Rendered& r, double maxDepthM = 7.0) {
    const double minD = kFocalPx * kBaselineM / maxDepthM;
    int hit = 0, all = 0;
    for (int v = 0; v < kHeightPx; ++v)
        for (int u = 0; u < kWidthPx; ++u) {
            if (!r.truthTrunk.at<uint8_t>(v, u) ||
                static_cast<double>(r.disparity.at<float>(v, u)) < minD)
                continue;
            ++all;
            hit += r.labels.at<uint8_t>(v, u) == toByte(ClassId::kTrunk);
        }
    return all > 0 ? static_cast<double>(hit) / all : 0.0;
}

int falseTrunkPixels(const Rendered& r) {
    int count = 0;
    for (int v = 0; v < kHeightPx; ++v)
        for (int u = 0; u < kWidthPx; ++u)
            count += !r.truthTrunk.at<uint8_t>(v, u) &&
                     r.labels.at<uint8_t>(v, u) == toByte(ClassId::kTrunk);
    return count;
}

double degreesOf(double rad) {
    return rad / kRadPerDeg;
}

constexpr double kRangeTolerance = 0.05;     // fraction
constexpr double kDiameterTolerance = 0.15;  // fraction (the acceptance bound)
constexpr double kBearingToleranceDeg = 1.5;
constexpr double kPositionToleranceM = 0.3;
constexpr double kMinPixelRecall = 0.95;
constexpr double kMaxFalsePixelFraction = 0.15;  // of the trunk's own pixels, at its edges

// The trunk's range from the camera, within kRangeTolerance.
void expectRange(const TrunkObject& t, const Cylinder& trunk) {
    const double trueRange = std::hypot(trunk.base.x, trunk.base.y);
    EXPECT_NEAR(t.rangeM, trueRange, kRangeTolerance * trueRange);
}

// Its bearing, within kBearingToleranceDeg.
void expectBearing(const TrunkObject& t, const Cylinder& trunk) {
    EXPECT_NEAR(t.bearingDeg, degreesOf(std::atan2(trunk.base.y, trunk.base.x)),
                kBearingToleranceDeg);
}

// A default detector's output on `scene` (its labels are relabelled).
TrunkOutput detectIn(Rendered& scene) {
    TrunkDetector sut = makeDetector();
    TrunkOutput out;
    sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);
    return out;
}

// Detection in `scene` gives exactly `trunk`: its range, diameter and bearing.
void expectOneTrunkAsRendered(Rendered& scene, const Cylinder& trunk) {
    const TrunkOutput out = detectIn(scene);

    ASSERT_EQ(out.count, 1);
    const TrunkObject& t = out.trunks[0];
    expectRange(t, trunk);
    EXPECT_NEAR(t.diameterM, 2.0 * trunk.radiusM, kDiameterTolerance * 2.0 * trunk.radiusM);
    expectBearing(t, trunk);
}

// Removes the trunk's disparity (and its obstacle label) except where
// kept(v, u, first, last) holds; first/last: the trunk's columns in row v.
// Only columns below uEnd are looked at (other trunks right of it keep theirs).
template <typename Kept>
void keepTrunkDisparityWhere(Rendered& scene, Kept kept, int uEnd = kWidthPx) {
    for (int v = 0; v < kHeightPx; ++v) {
        int first = -1, last = -1;
        for (int u = 0; u < uEnd; ++u) {
            if (!scene.truthTrunk.at<uint8_t>(v, u)) continue;
            if (first < 0) first = u;
            last = u;
        }
        for (int u = first; first >= 0 && u <= last; ++u) {
            if (kept(v, u, first, last)) continue;
            scene.disparity.at<float>(v, u) = -1.0f;
            scene.labels.at<uint8_t>(v, u) = toByte(ClassId::kUnknown);
        }
    }
}

TEST(TrunkDetector, VerticalCylinderGivesOneTrunkWithRangeDiameterAndBearing) {
    const Cylinder trunk{{5.0, 0.6, 0.0}, 0.2, 0.0};
    Rendered scene = render({{trunk}, {}});
    TrunkDetector sut = makeDetector();
    TrunkOutput out;

    sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);

    ASSERT_EQ(out.count, 1);
    const TrunkObject& t = out.trunks[0];
    expectRange(t, trunk);
    EXPECT_NEAR(t.diameterM, 2.0 * trunk.radiusM, kDiameterTolerance * 2.0 * trunk.radiusM);
    expectBearing(t, trunk);
    EXPECT_NEAR(t.xM, trunk.base.x, kPositionToleranceM);
    EXPECT_NEAR(t.yM, trunk.base.y, kPositionToleranceM);
    EXPECT_GT(t.confidence, 0.5);
    EXPECT_LE(t.confidence, 1.0);
    EXPECT_GE(trunkRecall(scene), kMinPixelRecall);
}

TEST(TrunkDetector, SlantedCylinderIsFoundWithItsTilt) {
    constexpr double kTiltDeg = 18.0;
    const Cylinder trunk{{4.0, -0.5, 0.0}, 0.18, kTiltDeg};
    Rendered scene = render({{trunk}, {}});
    TrunkDetector sut = makeDetector();
    TrunkOutput out;

    sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);

    ASSERT_EQ(out.count, 1);
    const TrunkObject& t = out.trunks[0];
    // Leaning left (+y): the top sits left of the base, a positive tilt.
    constexpr double kTiltToleranceDeg = 5.0;
    EXPECT_NEAR(t.tiltDeg, kTiltDeg, kTiltToleranceDeg);
    EXPECT_NEAR(t.diameterM, 2.0 * trunk.radiusM, kDiameterTolerance * 2.0 * trunk.radiusM);
    EXPECT_GE(trunkRecall(scene), kMinPixelRecall);
}

TEST(TrunkDetector, TwoTrunksSideBySideAreTwoObjectsNearestFirst) {
    const Cylinder nearTrunk{{4.0, 1.0, 0.0}, 0.2, 0.0};
    const Cylinder farTrunk{{6.0, -1.2, 0.0}, 0.25, 0.0};
    Rendered scene = render({{farTrunk, nearTrunk}, {}});

    const TrunkOutput out = detectIn(scene);

    ASSERT_EQ(out.count, 2);
    EXPECT_LT(out.trunks[0].rangeM, out.trunks[1].rangeM);
    EXPECT_GT(out.trunks[0].bearingDeg, 0.0);  // the near one stands left
    EXPECT_LT(out.trunks[1].bearingDeg, 0.0);
    EXPECT_NEAR(out.trunks[1].diameterM, 2.0 * farTrunk.radiusM,
                kDiameterTolerance * 2.0 * farTrunk.radiusM);
    EXPECT_GE(trunkRecall(scene), kMinPixelRecall);
}

TEST(TrunkDetector, ThickTrunkSplitByAStripWithoutDisparityIsOneObject) {
    // Smooth bark down the middle of a 0.8 m trunk gives no disparity in a
    // 0.2 m strip: region growing (0.1 m bridges this far out) leaves two
    // halves, each of trunk shape. They are one trunk.
    const Cylinder trunk{{4.5, 0.0, 0.0}, 0.4, 0.0};
    Rendered scene = render({{trunk}, {}});
    const double depthM = trunk.base.x - trunk.radiusM;
    const int halfStripPx = static_cast<int>(0.1 * kFocalPx / depthM);
    const int centre = kWidthPx / 2;
    for (int v = 0; v < kHeightPx; ++v)
        for (int u = centre - halfStripPx; u <= centre + halfStripPx; ++u) {
            if (!scene.truthTrunk.at<uint8_t>(v, u)) continue;
            scene.disparity.at<float>(v, u) = -1.0f;
            scene.labels.at<uint8_t>(v, u) = toByte(ClassId::kUnknown);
        }
    expectOneTrunkAsRendered(scene, trunk);
}

TEST(TrunkDetector, TwoTrunksAtTheSameDepthWithGroundBetweenStayTwo) {
    // 0.2 m apart, as close as a split trunk's halves, but the ground shows
    // between them.
    const Cylinder left{{4.5, 0.3, 0.0}, 0.2, 0.0};
    const Cylinder right{{4.5, -0.3, 0.0}, 0.2, 0.0};
    Rendered scene = render({{left, right}, {}});

    const TrunkOutput out = detectIn(scene);

    ASSERT_EQ(out.count, 2);
    for (int i = 0; i < 2; ++i)
        EXPECT_NEAR(out.trunks[i].diameterM, 2.0 * left.radiusM,
                    kDiameterTolerance * 2.0 * left.radiusM);
}

TEST(TrunkDetector, TwoTrunksJoinedByALogAtTheirDepthAreTwoObjects) {
    // A log lies between two trunks, touching both at their depth: the
    // region grown over all three is wider than any trunk, but only the
    // trunks' columns are tall.
    const Cylinder left{{4.5, 0.7, 0.0}, 0.15, 0.0};
    const Cylinder right{{4.5, -0.7, 0.0}, 0.15, 0.0};
    const Box log{{4.35, -0.7, 0.0}, {4.65, 0.7, 0.4}};
    Rendered scene = render({{left, right}, {log}});

    const TrunkOutput out = detectIn(scene);

    ASSERT_EQ(out.count, 2);
    for (int i = 0; i < 2; ++i) {
        EXPECT_NEAR(out.trunks[i].diameterM, 2.0 * left.radiusM,
                    kDiameterTolerance * 2.0 * left.radiusM);
        expectRange(out.trunks[i], left);  // both at the same range
    }
    EXPECT_LT(out.trunks[0].bearingDeg * out.trunks[1].bearingDeg, 0.0) << "one on each side";
}

TEST(TrunkDetector, RockIsNotATrunk) {
    const Box rock{{4.0, -0.4, 0.0}, {4.6, 0.4, 0.5}};
    Rendered scene = render({{}, {rock}});
    TrunkDetector sut = makeDetector();
    TrunkOutput out;

    sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);

    EXPECT_EQ(out.count, 0);
    EXPECT_EQ(falseTrunkPixels(scene), 0);
}

TEST(TrunkDetector, UprightPostBelowTheObstacleLimitIsNotATrunk) {
    // Tall enough for trunk.min_height_m and wholly in view at 8 m (the
    // image's top row sees 2.8 m up there), but its top stays below
    // ground.max_obstacle_height_m: an obstacle, not a trunk. With the limit
    // below its top, the same post is one.
    constexpr double kPostHeightM = 2.0;
    const Cylinder post{{8.0, 0.0, 0.0}, 0.15, 0.0, 0.0, kPostHeightM};
    GroundParams lowLimit;
    lowLimit.maxObstacleHeightM = kPostHeightM - 0.3;
    ASSERT_GT(GroundParams{}.maxObstacleHeightM, kPostHeightM);
    Rendered scene = render({{post}, {}});
    Rendered control = render({{post}, {}});
    auto sut = TrunkDetector::create(TrunkParams{}, camera(), DisparityParams{}, GroundParams{});
    auto withLowLimit = TrunkDetector::create(TrunkParams{}, camera(), DisparityParams{}, lowLimit);
    ASSERT_TRUE(sut.ok() && withLowLimit.ok());
    TrunkOutput out, controlOut;

    sut.value().detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence,
                       out);
    withLowLimit.value().detect(control.gray, control.disparity, geometry(), control.labels,
                                control.confidence, controlOut);

    EXPECT_EQ(out.count, 0);
    EXPECT_EQ(cv::countNonZero(scene.labels == toByte(ClassId::kTrunk)), 0);
    EXPECT_EQ(controlOut.count, 1);
}

TEST(TrunkDetector, TrunkBehindARockKeepsTheRockAsObstacle) {
    const Cylinder trunk{{6.0, 0.0, 0.0}, 0.25, 0.0};
    const Box rock{{4.0, -0.6, 0.0}, {4.5, 0.6, 0.45}};
    Rendered scene = render({{trunk}, {rock}});
    TrunkDetector sut = makeDetector();
    TrunkOutput out;

    sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);

    ASSERT_EQ(out.count, 1);
    EXPECT_NEAR(out.trunks[0].diameterM, 2.0 * trunk.radiusM,
                kDiameterTolerance * 2.0 * trunk.radiusM);
    int rockAsTrunk = 0;
    for (int v = 0; v < kHeightPx; ++v)
        for (int u = 0; u < kWidthPx; ++u)
            rockAsTrunk += !scene.truthTrunk.at<uint8_t>(v, u) &&
                           scene.disparity.at<float>(v, u) > 0.0f &&
                           scene.labels.at<uint8_t>(v, u) == toByte(ClassId::kTrunk) &&
                           std::abs(scene.disparity.at<float>(v, u) -
                                    static_cast<float>(kFocalPx * kBaselineM / 4.0)) < 1.0f;
    EXPECT_EQ(rockAsTrunk, 0);
}

// Removes the disparity (and label) of every pixel the right camera does not
// see: a pixel at disparity d is hidden when one k columns to its right is
// nearer by at least k px (it lands on or left of it in the right image).
void removeHalfOcclusions(Rendered& scene) {
    constexpr int kMaxDisparityPx = 64;
    const cv::Mat full = scene.disparity.clone();
    for (int v = 0; v < kHeightPx; ++v) {
        const float* d = full.ptr<float>(v);
        for (int u = 0; u < kWidthPx; ++u) {
            bool hidden = false;
            for (int k = 1; k <= kMaxDisparityPx && u + k < kWidthPx && !hidden; ++k)
                hidden = d[u] > 0.0f && d[u + k] - d[u] >= static_cast<float>(k);
            if (!hidden) continue;
            scene.disparity.at<float>(v, u) = -1.0f;
            scene.labels.at<uint8_t>(v, u) = toByte(ClassId::kUnknown);
        }
    }
}

// A nearer trunk hides the right part of one behind it; the right camera
// does not see the part next to the nearer one either (7 px without
// disparity). That part is labelled the far trunk's, up to the near one.
TEST(TrunkDetector, TrunkPartlyBehindANearerOneIsLabelledUpToItThroughTheHalfOcclusion) {
    const Cylinder far{{6.0, 0.0, 0.0}, 0.3};
    const Cylinder near{{2.5, -0.24, 0.0}, 0.2};
    Rendered scene = render({{far, near}, {}});
    const cv::Mat fullDisparity = scene.disparity.clone();
    removeHalfOcclusions(scene);
    // The band is there: most of the far trunk's rows lose several columns
    // (753 px in all; the recall without labelling them is 0.93).
    constexpr int kMinHiddenTrunkPixels = 600;
    ASSERT_GE(cv::countNonZero(scene.truthTrunk & (scene.disparity <= 0.0f)),
              kMinHiddenTrunkPixels);

    const TrunkOutput out = detectIn(scene);

    ASSERT_EQ(out.count, 2);
    scene.disparity = fullDisparity;
    EXPECT_GE(trunkRecall(scene), kMinPixelRecall);
    EXPECT_LE(falseTrunkPixels(scene), kMaxFalsePixelFraction * cv::countNonZero(scene.truthTrunk));
}

// Block matching loses the columns whose window straddles a depth step: a
// nearer trunk left of a farther one leaves 8 px of it without disparity.
// They are labelled the far trunk's, up to the near one.
TEST(TrunkDetector, TrunkRightOfANearerOneIsLabelledUpToIt) {
    constexpr int kLostColumns = 8;
    const Cylinder far{{6.0, 0.0, 0.0}, 0.3};
    const Cylinder near{{2.5, 0.24, 0.0}, 0.2};
    Rendered scene = render({{far, near}, {}});
    const cv::Mat fullDisparity = scene.disparity.clone();
    const float nearD = static_cast<float>(kFocalPx * kBaselineM / 3.5);
    int lost = 0;
    for (int v = 0; v < kHeightPx; ++v) {
        int u = 0;  // first column right of the near trunk
        while (u < kWidthPx &&
               !(scene.truthTrunk.at<uint8_t>(v, u) && scene.disparity.at<float>(v, u) > nearD))
            ++u;
        while (u < kWidthPx && scene.disparity.at<float>(v, u) > nearD) ++u;
        for (int k = 0; k < kLostColumns && u + k < kWidthPx; ++k) {
            if (!scene.truthTrunk.at<uint8_t>(v, u + k)) continue;
            scene.disparity.at<float>(v, u + k) = -1.0f;
            scene.labels.at<uint8_t>(v, u + k) = toByte(ClassId::kUnknown);
            ++lost;
        }
    }
    ASSERT_GE(lost, kLostColumns * kHeightPx / 3);  // most of the far trunk's rows

    const TrunkOutput out = detectIn(scene);

    ASSERT_EQ(out.count, 2);
    scene.disparity = fullDisparity;
    EXPECT_GE(trunkRecall(scene), kMinPixelRecall);
    EXPECT_LE(falseTrunkPixels(scene), kMaxFalsePixelFraction * cv::countNonZero(scene.truthTrunk));
}

// A collar 4 px wider on each side than the trunk, over a short stretch:
// the edge lines follow the trunk, and the collar's columns outside them,
// at the trunk's depth, are labelled too.
TEST(TrunkDetector, CollarSlightlyWiderThanTheEdgeLinesIsLabelled) {
    const Cylinder trunk{{3.0, 0.3, 0.0}, 0.2};
    const Cylinder collar{{3.0, 0.3, 0.6}, 0.25, 0.0, 0.0, 0.4};
    Rendered scene = render({{trunk, collar}, {}});
    const Rendered trunkOnly = render({{trunk}, {}});
    const cv::Mat collarOnly = scene.truthTrunk & ~trunkOnly.truthTrunk;
    constexpr int kMinCollarPixels = 200;
    ASSERT_GE(cv::countNonZero(collarOnly), kMinCollarPixels);

    ASSERT_EQ(detectIn(scene).count, 1);

    // 281 of its 284 pixels; 33 with the strip between the edge lines only.
    const int labelled = cv::countNonZero(collarOnly & (scene.labels == toByte(ClassId::kTrunk)));
    EXPECT_GE(labelled, kMinPixelRecall * cv::countNonZero(collarOnly));
}

TEST(TrunkDetector, PixelsWithoutDisparityBetweenTheEdgesAreLabelled) {
    const Cylinder trunk{{4.0, 0.0, 0.0}, 0.25, 0.0};
    Rendered scene = render({{trunk}, {}});
    // Low-texture bark: a band of rows and a stripe of columns without disparity.
    const cv::Rect band(0, kHeightPx / 4, kWidthPx, 12);
    const cv::Rect stripe(kWidthPx / 2 - 3, 0, 6, kHeightPx);
    scene.disparity(band).setTo(-1.0f);
    scene.disparity(stripe).setTo(-1.0f);
    scene.labels(band).setTo(toByte(ClassId::kUnknown));
    scene.labels(stripe).setTo(toByte(ClassId::kUnknown));
    TrunkDetector sut = makeDetector();
    TrunkOutput out;

    sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);

    ASSERT_EQ(out.count, 1);
    EXPECT_GE(trunkRecall(scene), kMinPixelRecall);
    int trunkPixels = 0;
    for (int v = 0; v < kHeightPx; ++v)
        for (int u = 0; u < kWidthPx; ++u) trunkPixels += scene.truthTrunk.at<uint8_t>(v, u);
    EXPECT_LE(falseTrunkPixels(scene), kMaxFalsePixelFraction * trunkPixels);
}

TEST(TrunkDetector, NearTrunkWithDisparityOnlyAtItsSilhouettesAndAStreakIsFound) {
    // Close, low-texture bark: block matching gives disparity only at the
    // two silhouettes and in a vertical streak, and none on the narrower rows
    // of the base. The gaps between them (16-23 px) are wider than the 0.1 m
    // bridge at this depth (about 14 px): each strip alone is too narrow.
    const Cylinder trunk{{1.8, 0.0, 0.0}, 0.2, 0.0};
    Rendered scene = render({{trunk}, {}});
    const cv::Mat fullDisparity = scene.disparity.clone();
    constexpr int kKeptPx = 5;
    constexpr int kMinStripedRowPx = 47;  // narrower rows lose all disparity
    keepTrunkDisparityWhere(scene, [](int, int u, int first, int last) {
        const int mid = (first + last) / 2;
        return last - first + 1 >= kMinStripedRowPx &&
               (u < first + kKeptPx || u > last - kKeptPx || std::abs(u - mid) <= kKeptPx / 2);
    });
    TrunkDetector sut = makeDetector();
    TrunkOutput out;

    sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);

    ASSERT_EQ(out.count, 1);
    const TrunkObject& t = out.trunks[0];
    expectRange(t, trunk);
    EXPECT_NEAR(t.diameterM, 2.0 * trunk.radiusM, kDiameterTolerance * 2.0 * trunk.radiusM);
    // Recall over the whole trunk, wider at the top than at its base.
    scene.disparity = fullDisparity;
    EXPECT_GE(trunkRecall(scene), kMinPixelRecall);
    int trunkPixels = 0;
    for (int v = 0; v < kHeightPx; ++v)
        for (int u = 0; u < kWidthPx; ++u) trunkPixels += scene.truthTrunk.at<uint8_t>(v, u);
    EXPECT_LE(falseTrunkPixels(scene), kMaxFalsePixelFraction * trunkPixels);
}

TEST(TrunkDetector, CloseTrunkWithDisparityMostlyAtOneSilhouetteKeepsItsWidth) {
    // Close bark with little texture: in most rows block matching finds only
    // the left silhouette (a block wide); one band of rows in four keeps
    // both silhouettes. The typical row is then narrower than the trunk: the
    // width comes from the rows that span it.
    const Cylinder trunk{{1.9, 0.0, 0.0}, 0.2, 0.0};
    Rendered scene = render({{trunk}, {}});
    const cv::Mat fullDisparity = scene.disparity.clone();
    constexpr int kSilhouettePx = 11;
    constexpr int kBandRows = 16;
    keepTrunkDisparityWhere(scene, [](int v, int u, int first, int last) {
        const bool spanning = (v / kBandRows) % 4 == 0;
        return u < first + kSilhouettePx || (spanning && u > last - kSilhouettePx);
    });

    expectOneTrunkAsRendered(scene, trunk);
    scene.disparity = fullDisparity;
    EXPECT_GE(trunkRecall(scene), kMinPixelRecall);
}

TEST(TrunkDetector, CloseTrunkLeaningOutOfTheImageSideIsFound) {
    // Leaning right, its top leaves the image at the right side: the visible
    // extent (about 1 m) is below minHeightM, but the region is cut there.
    const Cylinder trunk{{2.0, -0.9, 0.0}, 0.15, -20.0};
    Rendered scene = render({{trunk}, {}});
    TrunkDetector sut = makeDetector();
    TrunkOutput out;

    sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);

    ASSERT_EQ(out.count, 1);
    const TrunkObject& t = out.trunks[0];
    expectRange(t, trunk);
    expectBearing(t, trunk);
    EXPECT_GE(trunkRecall(scene), kMinPixelRecall);
}

TEST(TrunkDetector, ThickNearTrunkReachingTheTopIsFoundThoughItsTopRowsHaveNoDisparity) {
    // A 1.1 m trunk at 3.3 m: the pitched camera sees only about 2 m of it
    // (shorter than twice its width), up to the image's top. Block matching
    // leaves the top half-block of rows without disparity, so the region
    // starts a few rows below the top: it still leaves the image there.
    const Cylinder trunk{{3.3, 0.0, 0.0}, 0.55, 0.0};
    Rendered scene = render({{trunk}, {}});
    constexpr int kHalfBlockRows = 5;  // an 11 px block
    for (int v = 0; v < kHalfBlockRows; ++v) {
        scene.disparity.row(v).setTo(-1.0f);
        scene.labels.row(v).setTo(toByte(ClassId::kUnknown));
    }
    expectOneTrunkAsRendered(scene, trunk);
}

TEST(TrunkDetector, ShortBoxAtTheImageSideIsNotATrunk) {
    // Cut by the right side like the trunk above, but short and wide.
    const Box rock{{2.5, -2.5, 0.0}, {3.0, -0.9, 0.5}};
    Rendered scene = render({{}, {rock}});
    ASSERT_GT(cv::countNonZero(scene.labels.col(kWidthPx - 1) == toByte(ClassId::kObstacle)), 0);
    TrunkDetector sut = makeDetector();
    TrunkOutput out;

    sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);

    EXPECT_EQ(out.count, 0);
    EXPECT_EQ(falseTrunkPixels(scene), 0);
}

TEST(TrunkDetector, UprightRockCutByTheSideWithTheBackgroundAboveItIsNotATrunk) {
    // A 0.8 m rock at 6.5 m going on beyond the right side, about a trunk's
    // width of it in view, with a wall far behind: its top rows touch the
    // side like those of a trunk leaning out of the image, and it is tall
    // enough for that case. But above it the wall shows another depth, and
    // no trunk was seen there before: no trunk.
    const Box rock{{6.5, -4.6, 0.0}, {6.8, -3.95, 0.8}};
    const Box wall{{16.0, -9.0, 0.0}, {16.5, -2.0, 6.0}};
    Rendered scene = render({{}, {rock, wall}});
    const double nearerThanTheWall = 1.5 * kFocalPx * kBaselineM / wall.min.x;  // px
    int first = kWidthPx, top = kHeightPx, bottom = -1;
    for (int v = 0; v < kHeightPx; ++v)
        for (int u = 0; u < kWidthPx; ++u)
            if (static_cast<double>(scene.disparity.at<float>(v, u)) > nearerThanTheWall &&
                scene.labels.at<uint8_t>(v, u) == toByte(ClassId::kObstacle)) {
                first = std::min(first, u);
                top = std::min(top, v);
                bottom = std::max(bottom, v);
            }
    ASSERT_LT(bottom, kHeightPx) << "the rock is not in view";
    ASSERT_GT(first, kWidthPx - 30) << "more than a trunk's width of it in view";
    ASSERT_GT(top, 2) << "it leaves the image top";

    const TrunkOutput out = detectIn(scene);

    EXPECT_EQ(out.count, 0);
    EXPECT_EQ(falseTrunkPixels(scene), 0);
}

// Block matching's view of the left band: a left-image column u < d shows a
// point the right image does not hold, and the block reaches half a block
// further, so every pixel left of its disparity plus half a block has none.
void removeLeftBand(Rendered& scene) {
    constexpr float kHalfBlockPx = 5.0f;  // an 11 px block
    for (int v = 0; v < kHeightPx; ++v) {
        for (int u = 0; u < kWidthPx; ++u) {
            float& d = scene.disparity.at<float>(v, u);
            if (!(d > 0.0f) || static_cast<float>(u) >= d + kHalfBlockPx) continue;
            d = -1.0f;
            scene.labels.at<uint8_t>(v, u) = toByte(ClassId::kUnknown);
        }
    }
}

// Its first and last truth-trunk column in row v (-1 when none).
std::pair<int, int> truthColumns(const Rendered& scene, int v) {
    int first = -1, last = -1;
    for (int u = 0; u < kWidthPx; ++u) {
        if (!scene.truthTrunk.at<uint8_t>(v, u)) continue;
        if (first < 0) first = u;
        last = u;
    }
    return {first, last};
}

// Mean distance (px) of the labelled trunk's first and last column in a row
// from the truth's, over the rows [v0, v1) that show the trunk; a row with
// no trunk label counts the truth's width.
double meanEdgeErrorPx(const Rendered& scene, int v0, int v1) {
    double sum = 0.0;
    int rows = 0;
    for (int v = v0; v < v1; ++v) {
        int first = -1, last = -1, labelFirst = -1, labelLast = -1;
        for (int u = 0; u < kWidthPx; ++u) {
            if (scene.truthTrunk.at<uint8_t>(v, u)) {
                if (first < 0) first = u;
                last = u;
            }
            if (scene.labels.at<uint8_t>(v, u) == toByte(ClassId::kTrunk)) {
                if (labelFirst < 0) labelFirst = u;
                labelLast = u;
            }
        }
        if (first < 0) continue;
        ++rows;
        sum += labelFirst < 0 ? last - first + 1
                              : 0.5 * (std::abs(labelFirst - first) + std::abs(labelLast - last));
    }
    return rows > 0 ? sum / rows : 1e9;
}

// The camera, tilted down, sees an upright trunk wider at the image top than
// at its base (a cylinder's image width is proportional to its disparity):
// the labelled strip follows it at both ends.
// Renders `trunk` alone and detects it: the rendered trunk's top row is at
// least minWideningPx wider than its lowest row clear of the base (whose
// outline curves with the ground contact), and the labelled strip's mean
// edge error (meanEdgeErrorPx) is within kMaxEdgeErrorPx over the top
// quarter of its rows and over the lowest quarter clear of the base.
void expectStripFollowsItsWidening(const Cylinder& trunk, int minWideningPx) {
    constexpr double kMaxEdgeErrorPx = 1.5;
    Rendered scene = render({{trunk}, {}});
    int top = -1, bottom = -1;
    for (int v = 0; v < kHeightPx; ++v) {
        if (truthColumns(scene, v).first < 0) continue;
        if (top < 0) top = v;
        bottom = v;
    }
    const int quarter = (bottom - top + 1) / 4;
    const int lastStraight = bottom - quarter / 2;
    const auto [topFirst, topLast] = truthColumns(scene, top);
    const auto [baseFirst, baseLast] = truthColumns(scene, lastStraight);
    EXPECT_GE((topLast - topFirst) - (baseLast - baseFirst), minWideningPx);

    EXPECT_EQ(detectIn(scene).count, 1);

    EXPECT_LE(meanEdgeErrorPx(scene, top, top + quarter), kMaxEdgeErrorPx);
    EXPECT_LE(meanEdgeErrorPx(scene, lastStraight - quarter, lastStraight), kMaxEdgeErrorPx);
}

TEST(TrunkDetector, CloseUprightTrunkIsLabelledWiderAtTheTopAsTheTiltedCameraSeesIt) {
    expectStripFollowsItsWidening(Cylinder{{2.5, 0.3, 0.0}, 0.25}, 6);
}

// Leaning towards the camera, its top is nearer still: its disparity, so its
// width, grows faster up the image than an upright trunk's.
TEST(TrunkDetector, TrunkLeaningTowardsTheCameraIsLabelledAsItWidens) {
    expectStripFollowsItsWidening(Cylinder{{3.0, 0.3, 0.0}, 0.25, 0.0, 20.0}, 12);
}

// Block matching loses a trunk's last columns where its window straddles
// the step to the background: on the right they are the trunk's, labelled
// through; on the left the background's half-occlusion band lies there, and
// nothing left of the trunk becomes trunk.
TEST(TrunkDetector, ColumnsLostAtTheRightSilhouetteAreLabelledAndNothingLeftOfTheTrunk) {
    constexpr int kLostColumns = 3;
    const Cylinder trunk{{4.0, 0.3, 0.0}, 0.25};
    const Box wall{{12.0, -20.0, 0.0}, {12.5, 20.0, 20.0}};  // behind it, in every row
    const float kWallDisparityPx = static_cast<float>(kFocalPx * kBaselineM / 11.0);
    Rendered scene = render({{trunk}, {wall}});
    scene.gray.setTo(kRockGrey);  // no intensity step moves the edges to the silhouettes
    keepTrunkDisparityWhere(scene,
                            [](int, int u, int, int last) { return u <= last - kLostColumns; });
    // The left image's columns left of the trunk that the right camera does
    // not see: the ground's half-occlusion band.
    removeHalfOcclusions(scene);

    ASSERT_EQ(detectIn(scene).count, 1);

    int rightLost = 0, rightLabelled = 0, leftOfTrunk = 0;
    for (int v = 0; v < kHeightPx; ++v) {
        const auto [first, last] = truthColumns(scene, v);
        if (first < 0) continue;
        for (int u = 0; u < first; ++u)
            leftOfTrunk += scene.labels.at<uint8_t>(v, u) == toByte(ClassId::kTrunk);
        // Rows with the wall right of the trunk (near its base: the ground,
        // at the trunk's depth).
        if (!(scene.disparity.at<float>(v, last + 1) < kWallDisparityPx)) continue;
        for (int u = last - kLostColumns + 1; u <= last; ++u) {
            ++rightLost;
            rightLabelled += scene.labels.at<uint8_t>(v, u) == toByte(ClassId::kTrunk);
        }
    }
    // 252 of 252 and 15 left of the trunk; without the rule 0 of 252, with
    // it on the left as well 530 left of the trunk.
    EXPECT_GE(rightLabelled, kMinPixelRecall * rightLost);
    EXPECT_LE(leftOfTrunk, kMaxFalsePixelFraction * rightLost);
}

// Trunk pixel recall of a default detector on `layout`, rendered with full
// disparity, or with the left band removed.
double recallWith(const Scene& layout, bool leftBand, const TrunkParams& params = TrunkParams{}) {
    Rendered scene = render(layout);
    if (leftBand) removeLeftBand(scene);
    TrunkDetector sut = makeDetector(params);
    TrunkOutput out;
    sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);
    scene.disparity = render(layout).disparity;
    return trunkRecall(scene);
}

// The left band costs at most this much recall against full disparity.
constexpr double kMaxBandRecallLoss = 0.02;

TEST(TrunkDetector, TrunkCutByTheLeftSideIsLabelledThroughTheBandWithoutDisparity) {
    // At 2 m (d = 15 px) and cut by the left side: its first 20 columns have
    // no disparity, so the region's left edge is where matching stops.
    const Cylinder trunk{{2.0, 1.15, 0.0}, 0.2, 0.0};
    const Scene layout{{trunk}, {}};
    Rendered scene = render(layout);
    ASSERT_GT(cv::countNonZero(scene.truthTrunk.col(0)), 0) << "not cut by the side";
    const double fullRecall = recallWith(layout, false);
    ASSERT_GE(fullRecall, kMinPixelRecall);
    TrunkParams closed;
    closed.openToImageSides = false;
    ASSERT_LT(recallWith(layout, true, closed), fullRecall - 0.2) << "the band is no test";
    removeLeftBand(scene);
    const cv::Mat fullDisparity = render(layout).disparity;

    const TrunkOutput out = detectIn(scene);

    ASSERT_EQ(out.count, 1);
    EXPECT_EQ(out.trunks[0].uMinPx, 0);
    expectRange(out.trunks[0], trunk);
    scene.disparity = fullDisparity;
    EXPECT_GE(trunkRecall(scene), fullRecall - kMaxBandRecallLoss);
    EXPECT_LE(falseTrunkPixels(scene), kMaxFalsePixelFraction * cv::countNonZero(scene.truthTrunk));
}

TEST(TrunkDetector, TrunkCutByTheLeftSideAndMatchedAboveOnlyAtItsSilhouetteFollowsIt) {
    // The trunk of TrunkCutByTheLeftSideIsLabelledThroughTheBandWithoutDisparity,
    // whose bark above mid-height matches only in a streak at its right
    // silhouette (close bark with little texture): those rows of its region
    // are narrow on the right, and tilt the row centres. The strip is
    // labelled along the silhouette all the same.
    const Cylinder trunk{{2.0, 1.15, 0.0}, 0.2, 0.0};
    const Scene layout{{trunk}, {}};
    Rendered scene = render(layout);
    removeLeftBand(scene);
    constexpr int kSilhouetteStreakPx = 6;
    keepTrunkDisparityWhere(scene, [](int v, int u, int, int last) {
        return 2 * v >= kHeightPx || u > last - kSilhouetteStreakPx;
    });
    std::vector<int> lastColumn(kHeightPx, -1);  // the silhouette per row
    for (int v = 0; v < kHeightPx; ++v) lastColumn[v] = truthColumns(scene, v).second;

    const TrunkOutput out = detectIn(scene);

    ASSERT_EQ(out.count, 1);
    EXPECT_EQ(out.trunks[0].uMinPx, 0);
    // Per row, the last trunk-labelled column against the silhouette.
    double errorSum = 0.0;
    int rows = 0;
    for (int v = 0; v < kHeightPx; ++v) {
        if (lastColumn[v] < 0 || scene.labels.at<uint8_t>(v, 0) != toByte(ClassId::kTrunk))
            continue;
        int labelled = 0;
        while (labelled + 1 < kWidthPx &&
               scene.labels.at<uint8_t>(v, labelled + 1) == toByte(ClassId::kTrunk))
            ++labelled;
        errorSum += std::abs(labelled - lastColumn[v]);
        ++rows;
    }
    ASSERT_GT(rows, kHeightPx / 2);
    constexpr double kMaxMeanEdgeErrorPx = 1.5;
    EXPECT_LE(errorSum / rows, kMaxMeanEdgeErrorPx);
    scene.disparity = render(layout).disparity;
    EXPECT_GE(trunkRecall(scene), kMinPixelRecall);
    EXPECT_LE(falseTrunkPixels(scene), kMaxFalsePixelFraction * cv::countNonZero(scene.truthTrunk));
}

TEST(TrunkDetector, SilhouetteInsideTheLeftBandKeepsTheTrunkFromTheSide) {
    // At 3 m (d = 10 px) its left silhouette lies in the band without
    // disparity, against sky and ground, where the region's edge stops: the
    // intensity step there shows a silhouette, and the trunk is not opened
    // to the image side.
    const Cylinder trunk{{3.0, 1.6, 0.0}, 0.2, 0.0};
    const Scene layout{{trunk}, {}};
    Rendered scene = render(layout);
    const auto [silhouette, midLast] = truthColumns(scene, kHeightPx / 2);
    ASSERT_GT(silhouette, 8);
    ASSERT_LT(silhouette, 15) << "not inside the band";
    // The silhouette per row of the trunk's body (not the base, which the
    // straight edges cannot follow as it curves in).
    std::vector<int> firstColumn(kHeightPx, -1);
    for (int v = 0; v < kHeightPx; ++v) {
        const auto [first, last] = truthColumns(scene, v);
        if (first >= 0 && 5 * (last - first) >= 4 * (midLast - silhouette)) firstColumn[v] = first;
    }
    removeLeftBand(scene);
    const cv::Mat fullDisparity = render(layout).disparity;

    const TrunkOutput out = detectIn(scene);

    ASSERT_EQ(out.count, 1);
    EXPECT_GT(out.trunks[0].uMinPx, 0);
    EXPECT_NEAR(out.trunks[0].diameterM, 2.0 * trunk.radiusM,
                kDiameterTolerance * 2.0 * trunk.radiusM);
    constexpr int kEdgeTolerancePx = 3;
    for (int v = 0; v < kHeightPx; ++v) {
        if (firstColumn[v] < 0) continue;
        for (int u = 0; u < firstColumn[v] - kEdgeTolerancePx; ++u)
            ASSERT_NE(scene.labels.at<uint8_t>(v, u), toByte(ClassId::kTrunk))
                << "row " << v << " column " << u << " is left of the silhouette";
    }
    scene.disparity = fullDisparity;
    // The edge stays at the silhouette: the recall is that of a detector
    // that never opens a trunk to the side.
    TrunkParams closed;
    closed.openToImageSides = false;
    EXPECT_DOUBLE_EQ(trunkRecall(scene), recallWith(layout, true, closed));
}

TEST(TrunkDetector, TrunkLeaningIntoTheLeftBandIsFound) {
    // At 4.5 m (d = 6.7 px) leaning left: its upper part runs into the left
    // band, so its region's top rows end on the band's line, and the part
    // block matching measures is shorter than minHeightM.
    const Cylinder trunk{{4.5, 2.4, 0.0}, 0.15, 20.0};
    const Scene layout{{trunk}, {}};
    Rendered scene = render(layout);
    removeLeftBand(scene);
    // The measured part's height: its rows with disparity, at its depth.
    int top = kHeightPx, bottom = -1, first = kWidthPx;
    for (int v = 0; v < kHeightPx; ++v)
        for (int u = 0; u < kWidthPx; ++u)
            if (scene.truthTrunk.at<uint8_t>(v, u) && scene.disparity.at<float>(v, u) > 0.0f) {
                top = std::min(top, v);
                bottom = std::max(bottom, v);
                first = std::min(first, u);
            }
    const double depthM = trunk.base.x;
    const double measuredM = (bottom - top + 1) * depthM / kFocalPx;
    constexpr int kSideMarginPx = 8;  // the detector's: pixels this close to the side are at it
    ASSERT_GT(first, kSideMarginPx) << "the measured part reaches the image side itself";
    ASSERT_LT(measuredM, TrunkParams{}.minHeightM) << "no test of the band";

    const TrunkOutput out = detectIn(scene);

    ASSERT_EQ(out.count, 1);
    expectRange(out.trunks[0], trunk);
}

TEST(TrunkDetector, ShortBoxCutByTheLeftBandIsNotATrunk) {
    // A 0.7 m box at 3 m (d = 10 px) reaching into the left band: the band
    // cuts it into a narrow upright strip whose top rows end on the band's
    // line, like the trunk above, but it is not as tall.
    const Box rock{{3.0, 1.6, 0.0}, {3.1, 2.6, 0.7}};
    Rendered scene = render({{}, {rock}});
    removeLeftBand(scene);
    int first = kWidthPx, last = -1;
    for (int v = 0; v < kHeightPx; ++v)
        for (int u = 0; u < kWidthPx; ++u)
            if (scene.labels.at<uint8_t>(v, u) == toByte(ClassId::kObstacle)) {
                first = std::min(first, u);
                last = std::max(last, u);
            }
    ASSERT_GT(first, 8) << "it reaches the image side itself";
    ASSERT_LT(last - first, 30) << "the band leaves it wide: no test of the band";

    const TrunkOutput out = detectIn(scene);

    EXPECT_EQ(out.count, 0);
    EXPECT_EQ(falseTrunkPixels(scene), 0);
}

TEST(TrunkDetector, SameInputGivesSameOutput) {
    const Scene layout{{{{4.0, 1.0, 0.0}, 0.2, 0.0}, {{5.5, -1.0, 0.0}, 0.3, 12.0}}, {}};
    Rendered first = render(layout);
    Rendered second = render(layout);
    TrunkDetector sut = makeDetector();
    TrunkOutput a, b;

    sut.detect(first.gray, first.disparity, geometry(), first.labels, first.confidence, a);
    sut.detect(second.gray, second.disparity, geometry(), second.labels, second.confidence, b);

    ASSERT_EQ(a.count, b.count);
    ASSERT_GT(a.count, 0);
    for (int i = 0; i < a.count; ++i) {
        EXPECT_EQ(a.trunks[i].uMinPx, b.trunks[i].uMinPx);
        EXPECT_EQ(a.trunks[i].rangeM, b.trunks[i].rangeM);
        EXPECT_EQ(a.trunks[i].diameterM, b.trunks[i].diameterM);
    }
    EXPECT_EQ(cv::countNonZero(first.labels != second.labels), 0);
}

// Driving up to a trunk on the left, 0.1 m a frame (1.5 m/s at 15 fps): in
// the last frames the trunk is cut by the image side and its bark matched
// only in a streak at the inner silhouette, too thin for a trunk alone.
constexpr double kApproachStepM = 0.1;
constexpr int kApproachFrames = 10;
constexpr int kStreakPx = 4;
const Cylinder kApproachedTrunk{{3.0, 1.1, 0.0}, 0.2, 0.0};

// `start` after driving `frame` steps towards it.
Cylinder approached(int frame, const Cylinder& start = kApproachedTrunk) {
    Cylinder trunk = start;
    trunk.base.x -= kApproachStepM * frame;
    return trunk;
}

// Drives `frames` steps towards `start` with full disparity; the detector
// finds it as one trunk in every frame.
void driveUp(TrunkDetector& sut, const Cylinder& start, int frames, TrunkOutput& out) {
    for (int frame = 0; frame < frames; ++frame) {
        Rendered scene = render({{approached(frame, start)}, {}});
        sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);
        ASSERT_EQ(out.count, 1) << "frame " << frame;
    }
}

// The last frames' input: only the streak keeps its disparity (rocks: also in the scene).
Rendered streakOnly(const Cylinder& trunk, const std::vector<Box>& rocks = {}) {
    Rendered scene = render({{trunk}, rocks});
    keepTrunkDisparityWhere(scene, [](int, int u, int, int last) { return u > last - kStreakPx; });
    return scene;
}

TEST(TrunkTracking, TrunkCutByTheImageSideIsCarriedFromEarlierFrames) {
    const Cylinder last = approached(kApproachFrames + 1);
    Rendered alone = streakOnly(last);
    ASSERT_GT(cv::countNonZero(alone.truthTrunk.col(0)), 0) << "not cut by the side";
    const TrunkOutput fresh = detectIn(alone);
    ASSERT_LE(fresh.count, 1);
    alone.disparity = render({{last}, {}}).disparity;
    ASSERT_LT(trunkRecall(alone), 0.5) << "a detector without history already finds it";

    TrunkDetector sut = makeDetector();
    TrunkOutput out;
    ASSERT_NO_FATAL_FAILURE(driveUp(sut, kApproachedTrunk, kApproachFrames, out));
    const double foundDiameterM = out.trunks[0].diameterM;
    Rendered cut = streakOnly(approached(kApproachFrames));
    sut.detect(cut.gray, cut.disparity, geometry(), cut.labels, cut.confidence, out);
    Rendered scene = streakOnly(last);
    sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);

    ASSERT_EQ(out.count, 1);
    const TrunkObject& t = out.trunks[0];
    expectRange(t, last);
    expectBearing(t, last);
    // Carried, the trunk keeps the diameter it was last found with (close
    // and pitched, the detector itself sees it up to ~18 % too wide).
    constexpr double kCarriedDiameterTolerance = 0.05;
    EXPECT_NEAR(t.diameterM, foundDiameterM, kCarriedDiameterTolerance * foundDiameterM);
    EXPECT_LT(t.confidence, 0.8);  // carried: less sure than a trunk found
    // Its column span is the part in the image: it starts at the side.
    EXPECT_EQ(t.uMinPx, 0);
    EXPECT_GT(t.uMaxPx, 0);
    Rendered full = render({{last}, {}});
    scene.disparity = full.disparity;
    EXPECT_GE(trunkRecall(scene), kMinPixelRecall);
    EXPECT_LE(falseTrunkPixels(scene), kMaxFalsePixelFraction * cv::countNonZero(scene.truthTrunk));
}

TEST(TrunkTracking, CarriedStripOverhangingTheBackgroundIsTrimmedToTheTrunk) {
    // The approach of TrunkCutByTheImageSideIsCarriedFromEarlierFrames, but
    // in its last frame the vehicle has also moved sideways: the trunk
    // stands further left in the image than its track predicts, and the
    // prediction's inner side overhangs the ground behind it by about as
    // many columns as the streak of bark that still matches.
    constexpr double kSidewaysM = 0.08;
    Cylinder last = approached(kApproachFrames + 1);
    last.base.y += kSidewaysM;
    Rendered alone = streakOnly(last);
    ASSERT_GT(cv::countNonZero(alone.truthTrunk.col(0)), 0) << "not cut by the side";
    detectIn(alone);
    alone.disparity = render({{last}, {}}).disparity;
    ASSERT_LT(trunkRecall(alone), 0.5) << "a detector without history already finds it";

    TrunkDetector sut = makeDetector();
    TrunkOutput out;
    ASSERT_NO_FATAL_FAILURE(driveUp(sut, kApproachedTrunk, kApproachFrames, out));
    Rendered cut = streakOnly(approached(kApproachFrames));
    sut.detect(cut.gray, cut.disparity, geometry(), cut.labels, cut.confidence, out);
    ASSERT_EQ(out.count, 1) << "not carried before it moved sideways";
    const int predictedRightPx = out.trunks[0].uMaxPx;  // about where the trunk would end now
    Rendered scene = streakOnly(last);
    int trueRightPx = 0;
    for (int u = 0; u < kWidthPx; ++u)
        if (cv::countNonZero(scene.truthTrunk.col(u)) > 0) trueRightPx = u;
    ASSERT_GT(predictedRightPx - trueRightPx, kStreakPx) << "no overhang wider than the streak";

    sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);

    ASSERT_EQ(out.count, 1);
    const TrunkObject& t = out.trunks[0];
    expectRange(t, last);
    EXPECT_EQ(t.uMinPx, 0);
    // Trimmed: its right side within a streak's width of the trunk's (the
    // edge lines' spread is the model's, not the trunk's), and the ground
    // it overhung not labelled trunk (it is about a third of the trunk).
    EXPECT_NEAR(t.uMaxPx, trueRightPx, kStreakPx);
    scene.disparity = render({{last}, {}}).disparity;
    EXPECT_GE(trunkRecall(scene), kMinPixelRecall);
    EXPECT_LE(falseTrunkPixels(scene), kMaxFalsePixelFraction * cv::countNonZero(scene.truthTrunk));
}

TEST(TrunkTracking, TrunkLeaningOutOfTheSideBeforeAWallIsFoundWhenItWasSeenBefore) {
    // The trunk of CloseTrunkLeaningOutOfTheImageSideIsFound, before a wall:
    // above its short visible part the wall shows another depth, as above
    // the rock of UprightRockCutByTheSideWithTheBackgroundAboveItIsNotATrunk.
    // Seen alone it is not a trunk; driven up to from where it was seen
    // whole, it is one (its track is leaving the image at that side).
    const Cylinder last{{2.0, -1.35, 0.0}, 0.15, -15.0};
    const Box wall{{9.0, -9.0, 0.0}, {9.5, 3.0, 6.0}};
    constexpr int kFrames = 8;
    auto at = [&](int frame) {
        Cylinder c = last;
        c.base.x += kApproachStepM * (kFrames - 1 - frame);
        return c;
    };
    Rendered alone = render({{last}, {wall}});
    ASSERT_EQ(detectIn(alone).count, 0) << "found without a track";

    TrunkDetector sut = makeDetector();
    TrunkOutput out;
    for (int frame = 0; frame < kFrames; ++frame) {
        Rendered scene = render({{at(frame)}, {wall}});
        sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);
        const int trunks = static_cast<int>(
            std::count_if(out.trunks.begin(), out.trunks.begin() + out.count,
                          [&](const TrunkObject& t) { return t.rangeM < at(frame).base.x + 1.0; }));
        ASSERT_EQ(trunks, 1) << "frame " << frame;
        if (frame + 1 == kFrames) {
            expectRange(out.trunks[0], last);
            EXPECT_GE(trunkRecall(scene), kMinPixelRecall);
        }
    }
}

TEST(TrunkTracking, TrackIsDroppedWhenItsStripShowsAnotherDepth) {
    // The same approach, then the trunk is gone (it was a fault of the
    // data, or something moved): the predicted strip now shows ground and
    // sky, and nothing may be carried there.
    TrunkDetector sut = makeDetector();
    TrunkOutput out;
    for (int frame = 0; frame < kApproachFrames; ++frame) {
        Rendered scene = render({{approached(frame)}, {}});
        sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);
    }
    ASSERT_EQ(out.count, 1);
    Rendered empty = render({{}, {}});

    sut.detect(empty.gray, empty.disparity, geometry(), empty.labels, empty.confidence, out);

    EXPECT_EQ(out.count, 0);
    EXPECT_EQ(falseTrunkPixels(empty), 0);
    EXPECT_EQ(sut.trackCount(), 0);
}

TEST(TrunkTracking, TrunkCutByTheSideAndPartlyHiddenByANearerRockIsCarried) {
    // The approach of TrunkCutByTheImageSideIsCarriedFromEarlierFrames, but
    // in its last frame a rock in front hides the trunk's lower part. In the
    // predicted strip the rock is nearer than the trunk: it hides the trunk
    // and does not say that the trunk is gone (a farther depth would).
    const Cylinder last = approached(kApproachFrames);
    // (a slab 0.7 m in front: 1.45 times the trunk's disparity and more)
    const Box rock{{last.base.x - 0.75, last.base.y - 0.5, 0.0},
                   {last.base.x - 0.7, last.base.y + 0.5, 0.9}};
    Rendered alone = streakOnly(last, {rock});
    ASSERT_GT(cv::countNonZero(alone.truthTrunk.col(0)), 0) << "not cut by the side";
    detectIn(alone);
    alone.disparity = render({{last}, {rock}}).disparity;
    ASSERT_LT(trunkRecall(alone), 0.5) << "a detector without history already finds it";

    TrunkDetector sut = makeDetector();
    TrunkOutput out;
    ASSERT_NO_FATAL_FAILURE(driveUp(sut, kApproachedTrunk, kApproachFrames, out));
    Rendered scene = streakOnly(last, {rock});
    sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);

    ASSERT_GE(out.count, 1);
    const TrunkObject* trunk = nullptr;  // the one cut by the side
    for (int i = 0; i < out.count; ++i) {
        if (out.trunks[i].uMinPx <= 0) trunk = &out.trunks[i];
    }
    ASSERT_NE(trunk, nullptr);
    expectRange(*trunk, last);
    scene.disparity = render({{last}, {rock}}).disparity;
    EXPECT_GE(trunkRecall(scene), kMinPixelRecall);
    // The rock keeps its own label: only the trunk's edges may spill.
    EXPECT_LE(falseTrunkPixels(scene), kMaxFalsePixelFraction * cv::countNonZero(scene.truthTrunk));
}

// The approached trunk seen twice from a camera standing still (so its own
// growth per frame is none), then driven up to with only the streak of
// disparity: carried, with or without `others` in view. The detector's
// trunk right of bearing kLeftDeg, if any, is returned in `found`.
void standThenDrive(const std::vector<Cylinder>& others, int movedFrames, TrunkObject& found,
                    bool& carried) {
    constexpr int kLeftHalfPx = kWidthPx / 2;  // the approached trunk's side; the others right
    auto frameScene = [&](int moved, bool streak) {
        Scene layout{{approached(moved)}, {}};
        for (const Cylinder& c : others) layout.trunks.push_back(approached(moved, c));
        Rendered scene = render(layout);
        if (streak)
            keepTrunkDisparityWhere(
                scene, [](int, int u, int, int last) { return u > last - kStreakPx; }, kLeftHalfPx);
        return scene;
    };
    TrunkDetector sut = makeDetector();
    TrunkOutput out;
    for (int frame = 0; frame < 2; ++frame) {
        Rendered scene = frameScene(0, false);
        sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);
        ASSERT_EQ(out.count, 1 + static_cast<int>(others.size())) << "standing, frame " << frame;
    }
    carried = true;
    for (int moved = 1; moved <= movedFrames; ++moved) {
        Rendered scene = frameScene(moved, true);
        sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);
        const auto* left = std::find_if(out.trunks.begin(), out.trunks.begin() + out.count,
                                        [](const TrunkObject& t) { return t.bearingDeg > 10.0; });
        carried = carried && left != out.trunks.begin() + out.count;
        if (!carried) return;
        found = *left;
    }
}

TEST(TrunkTracking, CarriedTrunkMovesWithTheStepTheOtherTrunksShow) {
    // Three trunks in the open, found in every frame, show the camera's
    // step; the carried trunk's own growth (none: the camera stood still
    // while it was found) would leave it where it stood.
    const std::vector<Cylinder> others{
        {{5.0, 0.0, 0.0}, 0.15, 0.0}, {{6.0, -1.0, 0.0}, 0.15, 0.0}, {{4.0, -1.3, 0.0}, 0.15, 0.0}};
    constexpr int kMovedFrames = 4;
    const Cylinder truth = approached(kMovedFrames);
    const double trueRange = std::hypot(truth.base.x, truth.base.y);
    TrunkObject alone;
    bool carriedAlone = false;
    ASSERT_NO_FATAL_FAILURE(standThenDrive({}, kMovedFrames, alone, carriedAlone));
    ASSERT_TRUE(!carriedAlone || std::abs(alone.rangeM - trueRange) > kRangeTolerance * trueRange)
        << "its own growth already follows the camera";

    TrunkObject t;
    bool carried = false;
    ASSERT_NO_FATAL_FAILURE(standThenDrive(others, kMovedFrames, t, carried));

    ASSERT_TRUE(carried);
    expectRange(t, truth);
    expectBearing(t, truth);
}

TEST(TrunkTracking, TrunkSeenOnceIsNotCarried) {
    // One frame is not a track yet: a single false detection must not live on.
    TrunkDetector sut = makeDetector();
    TrunkOutput out;
    Rendered whole = render({{approached(kApproachFrames - 1)}, {}});
    sut.detect(whole.gray, whole.disparity, geometry(), whole.labels, whole.confidence, out);
    ASSERT_EQ(out.count, 1);
    Rendered scene = streakOnly(approached(kApproachFrames));

    sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);

    scene.disparity = render({{approached(kApproachFrames)}, {}}).disparity;
    EXPECT_LT(trunkRecall(scene), 0.5);
}

TEST(TrunkTracking, ThickTrunkMatchedInPatchesKeepsTheWidthItsTrackHad) {
    // A 1 m trunk at about 4 m, in the open (not where detection fails),
    // driven up to; then its bark matches only over its left third: alone
    // that is a narrow trunk, but the track knows the whole one.
    const Cylinder start{{4.6, 0.0, 0.0}, 0.5, 0.0};
    auto at = [&](int frame) { return approached(frame, start); };
    constexpr int kFrames = 6;
    auto patchy = [&](const Cylinder& trunk) {
        Rendered scene = render({{trunk}, {}});
        keepTrunkDisparityWhere(
            scene, [](int, int u, int first, int last) { return 3 * (u - first) < last - first; });
        return scene;
    };
    Rendered alone = patchy(at(kFrames));
    const TrunkOutput fresh = detectIn(alone);
    ASSERT_EQ(fresh.count, 1);
    ASSERT_LT(fresh.trunks[0].diameterM, 0.6 * 2.0 * start.radiusM) << "not narrow alone";

    TrunkDetector sut = makeDetector();
    TrunkOutput out;
    ASSERT_NO_FATAL_FAILURE(driveUp(sut, start, kFrames, out));
    Rendered scene = patchy(at(kFrames));
    sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);

    ASSERT_EQ(out.count, 1);
    expectRange(out.trunks[0], at(kFrames));
    EXPECT_NEAR(out.trunks[0].diameterM, 2.0 * start.radiusM,
                kDiameterTolerance * 2.0 * start.radiusM);
    scene.disparity = render({{at(kFrames)}, {}}).disparity;
    EXPECT_GE(trunkRecall(scene), kMinPixelRecall);
    EXPECT_LE(falseTrunkPixels(scene), kMaxFalsePixelFraction * cv::countNonZero(scene.truthTrunk));
}

TEST(TrunkTracking, SecondPatchOfACarriedThickTrunkIsNotASecondTrunk) {
    // The trunk of ThickTrunkMatchedInPatchesKeepsTheWidthItsTrackHad, whose
    // bark now matches over its left third and its right fifth: two patches
    // too far apart to merge. One continues the track and is replaced by
    // the whole trunk; the other lies inside it and is a part of it.
    const Cylinder start{{4.6, 0.0, 0.0}, 0.5, 0.0};
    auto at = [&](int frame) { return approached(frame, start); };
    constexpr int kFrames = 6;
    auto twoPatches = [&] {
        Rendered scene = render({{at(kFrames)}, {}});
        keepTrunkDisparityWhere(scene, [](int, int u, int first, int last) {
            return 3 * (u - first) < last - first || 5 * (last - u) < last - first;
        });
        return scene;
    };
    Rendered alone = twoPatches();
    const TrunkOutput fresh = detectIn(alone);
    ASSERT_EQ(fresh.count, 2) << "the patches are not two trunks alone";

    TrunkDetector sut = makeDetector();
    TrunkOutput out;
    ASSERT_NO_FATAL_FAILURE(driveUp(sut, start, kFrames, out));
    Rendered scene = twoPatches();
    sut.detect(scene.gray, scene.disparity, geometry(), scene.labels, scene.confidence, out);

    ASSERT_EQ(out.count, 1);
    expectRange(out.trunks[0], at(kFrames));
    EXPECT_NEAR(out.trunks[0].diameterM, 2.0 * start.radiusM,
                kDiameterTolerance * 2.0 * start.radiusM);
}

TEST(TrunkDetector, CreateRejectsBadParamsByName) {
    TrunkParams bad;
    bad.maxDiameterM = bad.minDiameterM;

    auto sut = TrunkDetector::create(bad, camera(), DisparityParams{}, GroundParams{});

    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find("trunk.min_diameter_m"), std::string::npos);
}

// The whole pipeline on a canopy-sim trunk (bark texture, block matching).
TEST(TrunkPipeline, SimulatedTrunkIsOneObjectAtItsRangeAndDiameter) {
    constexpr double kDistanceM = 4.0;
    constexpr double kLateralM = 0.8;
    constexpr double kRadiusM = 0.22;
    sim::SimConfig config = sim::testing::cleanConfig("simple");
    config.widthPx = kWidthPx;
    config.heightPx = kHeightPx;
    sim::ScenePreset scene = sim::testing::bareFlatScene();
    scene.placedTrunks.push_back({kDistanceM, kLateralM, kRadiusM, 0.0, 0.0});
    auto renderer = sim::Renderer::create(config, scene);
    ASSERT_TRUE(renderer.ok()) << renderer.error().message;
    sim::RenderedFrame frame;
    renderer->render(0, frame);
    const drivers::SequenceInfo info = renderer->sequenceInfo(1);
    PipelineConfig pc;
    pc.camera = camera();
    pc.camera.focalPx = info.focalPx;
    pc.camera.cxPx = info.cxPx;
    pc.camera.cyPx = info.cyPx;
    pc.camera.baselineM = info.baselineM;
    auto sut = Pipeline::create(pc);
    ASSERT_TRUE(sut.ok()) << sut.error().message;
    FrameResult result;
    (*sut)->prepareResult(result);

    ASSERT_EQ((*sut)->process(frame.left, frame.right, result), FrameStatus::kOk);

    ASSERT_EQ(result.trunkCount, 1);
    const TrunkObject& t = result.trunks[0];
    constexpr double kSimRangeTolerance = 0.1;  // fraction: block-matching disparity
    const double trueRange = std::hypot(kDistanceM, kLateralM);
    EXPECT_NEAR(t.rangeM, trueRange, kSimRangeTolerance * trueRange);
    EXPECT_NEAR(t.diameterM, 2.0 * kRadiusM, kDiameterTolerance * 2.0 * kRadiusM);
    int truth = 0, hit = 0;
    for (int v = 0; v < kHeightPx; ++v)
        for (int u = 0; u < kWidthPx; ++u) {
            if (frame.labels.at<uint8_t>(v, u) != toByte(ClassId::kTrunk)) continue;
            ++truth;
            hit += result.labels.at<uint8_t>(v, u) == toByte(ClassId::kTrunk);
        }
    ASSERT_GT(truth, 0);
    EXPECT_GE(static_cast<double>(hit) / truth, kMinPixelRecall);
}

}  // namespace
}  // namespace canopy::algo
