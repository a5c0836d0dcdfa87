// Synthetic scenes (see synthetic_scene.h).
#include "synthetic_scene.h"

#include <cmath>
#include <numbers>

#include <opencv2/imgproc.hpp>

#include "canopy/common/class_ids.h"

namespace canopy::test {

namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;
constexpr double kReferenceWidthPx = 640.0;
constexpr double kReferenceFocalPx = 500.0;
constexpr double kSkyGrey = 200.0;
constexpr int kSupersample = 2;
constexpr double kBlurSigmaPx = 1.0;

uint32_t hash3(int32_t x, int32_t y, uint32_t seed) {
    uint32_t h = static_cast<uint32_t>(x) * 0x8da6b343u ^ static_cast<uint32_t>(y) * 0xd8163841u ^
                 seed * 0xcb1ab31fu;
    h ^= h >> 13;
    h *= 0x5bd1e995u;
    h ^= h >> 15;
    return h;
}

double lattice(int32_t x, int32_t y, uint32_t seed) {
    return (hash3(x, y, seed) & 0xffffu) / 65535.0;
}

// Bilinear value noise in [0, 1] at (u, v) in cells.
double valueNoise(double u, double v, uint32_t seed) {
    const double fu = std::floor(u), fv = std::floor(v);
    const auto iu = static_cast<int32_t>(fu), iv = static_cast<int32_t>(fv);
    const double tu = u - fu, tv = v - fv;
    const double a = lattice(iu, iv, seed), b = lattice(iu + 1, iv, seed);
    const double c = lattice(iu, iv + 1, seed), d = lattice(iu + 1, iv + 1, seed);
    return (a * (1 - tu) + b * tu) * (1 - tv) + (c * (1 - tu) + d * tu) * tv;
}

// Multi-scale texture, grey levels. Scales in metres.
double texture(double u, double v, uint32_t seed, bool onBox) {
    constexpr double kScalesM[] = {0.03, 0.08, 0.25};
    constexpr double kWeights[] = {0.5, 0.3, 0.2};
    double sum = 0.0;
    for (int i = 0; i < 3; ++i)
        sum += kWeights[i] *
               valueNoise(u / kScalesM[i], v / kScalesM[i], seed + static_cast<uint32_t>(i));
    const double base = onBox ? 70.0 : 40.0;
    return base + 150.0 * sum;
}

struct Candidate {
    double t = 0.0;
    bool valid = false;
};

}  // namespace

algo::CameraModel scaledCamera(int widthPx, int heightPx) {
    algo::CameraModel camera;
    camera.widthPx = widthPx;
    camera.heightPx = heightPx;
    camera.focalPx = kReferenceFocalPx * widthPx / kReferenceWidthPx;
    camera.cxPx = widthPx / 2.0;
    camera.cyPx = heightPx / 2.0;
    return camera;
}

namespace {

// Nearest hit of the ray (camera at lateral offset cameraOffsetXM) with one
// box's front, top and side faces, if closer than hit.depthM.
void traceBox(const SceneSpec& scene, const BoxObstacle& box, bool isTrunk, double rx, double down,
              double fwd, double cameraOffsetXM, RayHit& hit) {
    const double h = scene.trueHeightM;
    constexpr double kEps = 1e-9;
    auto inside = [&](double t) {
        const double lateralY = -(cameraOffsetXM + t * rx), x = t * fwd, z = h - t * down;
        return t > 0.0 && x >= box.xNearM - kEps && x <= box.xNearM + box.depthM + kEps &&
               lateralY >= box.yMinM - kEps && lateralY <= box.yMaxM + kEps && z >= -kEps &&
               z <= box.heightM + kEps;
    };
    const Candidate faces[] = {
        {box.xNearM / fwd, fwd > 0.0},                    // front face x = xNear
        {(h - box.heightM) / down, down > 0.0},           // top face z = H
        {(-box.yMaxM - cameraOffsetXM) / rx, rx != 0.0},  // left side y = yMax
        {(-box.yMinM - cameraOffsetXM) / rx, rx != 0.0},  // right side y = yMin
    };
    for (int i = 0; i < 4; ++i) {
        const double t = faces[i].t;
        if (!faces[i].valid || !inside(t) || (hit.depthM > 0.0 && t >= hit.depthM)) continue;
        const double lateralY = -(cameraOffsetXM + t * rx), x = t * fwd, z = h - t * down;
        hit.depthM = t;
        hit.onBox = !isTrunk;
        hit.onTrunk = isTrunk;
        hit.texU = i >= 2 ? x : lateralY;
        hit.texV = i == 1 ? x : z;
    }
}

}  // namespace

RayHit traceRay(const SceneSpec& scene, double uPx, double vPx, double cameraOffsetXM) {
    const auto& cam = scene.camera;
    const double tilt = -scene.truePitchDeg * kRadPerDeg;
    const double rx = (uPx - cam.cxPx) / cam.focalPx, ry = (vPx - cam.cyPx) / cam.focalPx;
    const double down = ry * std::cos(tilt) + std::sin(tilt);  // level-frame Y per unit zc
    const double fwd = -ry * std::sin(tilt) + std::cos(tilt);  // level-frame Z per unit zc
    const double h = scene.trueHeightM;
    RayHit hit;
    if (down > 0.0) {
        hit.depthM = h / down;
        hit.texU = rx * h / down + cameraOffsetXM;
        hit.texV = fwd * h / down;
    }
    if (scene.hasBox) traceBox(scene, scene.box, false, rx, down, fwd, cameraOffsetXM, hit);
    if (scene.hasTrunk) traceBox(scene, scene.trunk, true, rx, down, fwd, cameraOffsetXM, hit);
    return hit;
}

cv::Mat analyticDisparity(const SceneSpec& scene) {
    const auto& cam = scene.camera;
    cv::Mat disparity(cam.heightPx, cam.widthPx, CV_32FC1);
    for (int v = 0; v < cam.heightPx; ++v)
        for (int u = 0; u < cam.widthPx; ++u) {
            const RayHit hit = traceRay(scene, u, v, 0.0);
            disparity.at<float>(v, u) =
                hit.depthM > 0.0 ? static_cast<float>(cam.focalPx * cam.baselineM / hit.depthM)
                                 : -1.0f;
        }
    return disparity;
}

cv::Mat analyticLabels(const SceneSpec& scene) {
    const auto& cam = scene.camera;
    cv::Mat labels(cam.heightPx, cam.widthPx, CV_8UC1);
    for (int v = 0; v < cam.heightPx; ++v)
        for (int u = 0; u < cam.widthPx; ++u) {
            const RayHit hit = traceRay(scene, u, v, 0.0);
            const ClassId id = hit.depthM <= 0.0 ? ClassId::kUnknown
                               : hit.onTrunk     ? ClassId::kTrunk
                               : hit.onBox       ? ClassId::kObstacle
                                                 : ClassId::kGround;
            labels.at<uint8_t>(v, u) = toByte(id);
        }
    return labels;
}

namespace {

cv::Mat renderView(const SceneSpec& scene, uint32_t seed, double cameraOffsetXM, double gain) {
    const auto& cam = scene.camera;
    cv::Mat grey(cam.heightPx, cam.widthPx, CV_8UC1);
    for (int v = 0; v < cam.heightPx; ++v)
        for (int u = 0; u < cam.widthPx; ++u) {
            double sum = 0.0;
            for (int sy = 0; sy < kSupersample; ++sy)
                for (int sx = 0; sx < kSupersample; ++sx) {
                    const double su = u + (sx + 0.5) / kSupersample - 0.5,
                                 sv = v + (sy + 0.5) / kSupersample - 0.5;
                    const RayHit hit = traceRay(scene, su, sv, cameraOffsetXM);
                    const bool upright = hit.onBox || hit.onTrunk;
                    sum += hit.depthM > 0.0
                               ? texture(hit.texU, hit.texV, upright ? seed + 17u : seed, upright)
                               : kSkyGrey;
                }
            grey.at<uint8_t>(v, u) =
                cv::saturate_cast<uint8_t>(gain * sum / (kSupersample * kSupersample));
        }
    cv::Mat bgr;
    cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
    return bgr;
}

}  // namespace

void renderStereoPair(const SceneSpec& scene, uint32_t seed, cv::Mat& leftBgr, cv::Mat& rightBgr,
                      double rightGain) {
    leftBgr = renderView(scene, seed, 0.0, 1.0);
    rightBgr = renderView(scene, seed, scene.camera.baselineM, rightGain);
}

void randomDotPair(cv::Size sizePx, int shiftPx, uint32_t seed, cv::Mat& leftGray,
                   cv::Mat& rightGray) {
    cv::Mat wide(sizePx.height, sizePx.width + shiftPx, CV_8UC1);
    cv::RNG rng(seed);
    rng.fill(wide, cv::RNG::UNIFORM, 0, 256);
    cv::GaussianBlur(wide, wide, cv::Size(0, 0), kBlurSigmaPx);
    // left(x) = wide(x), right(x) = wide(x + shift): left(x) == right(x - shift),
    // so d = xLeft - xRight = shift.
    wide(cv::Rect(0, 0, sizePx.width, sizePx.height)).copyTo(leftGray);
    wide(cv::Rect(shiftPx, 0, sizePx.width, sizePx.height)).copyTo(rightGray);
}

}  // namespace canopy::test
