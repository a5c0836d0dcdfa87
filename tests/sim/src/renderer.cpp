// Ray-casting stereo renderer of canopy-sim. See renderer.h.
//
// Per frame: place the rig (motion + rough-ground jitter), gather the
// world's objects near the rig, bin them into screen tiles for each view
// (and for each view's mirror image in the water plane, which is where
// reflection rays look), then trace every pixel of both views. Each pixel
// is a pure function of (world, pose, pixel), so rows can be split over
// threads without changing a byte.
#include "canopy/sim/renderer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <thread>
#include <vector>

#include "canopy/common/class_ids.h"
#include "noise.h"
#include "world.h"

namespace canopy::sim {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kNearM = 0.05;          // closest visible surface along a ray
constexpr double kMaxRangeM = 80.0;      // objects/ground are traced up to here
constexpr double kCanopyRangeM = 400.0;  // the canopy layer is seen up to here
constexpr double kLabelRangeM = 40.0;    // depth beyond which labels are 255 (ignore)
constexpr double kFogDistanceM = 70.0;   // e-folding distance of the haze
constexpr double kGatherBehindM = 6.0;   // objects gathered behind the rig...
constexpr double kGatherAheadM = 75.0;   // ...and ahead of it
constexpr double kGatherSideM = 50.0;    // ...and to each side
constexpr int kTileWidthPx = 8;          // trunks are tall and thin: narrow tiles
constexpr int kTileHeightPx = 16;
constexpr int kMirrorMarginRunningPx = 96;  // ripples bend reflection rays off their tile
constexpr int kLutSize = 4096;              // 12-bit ADC before the gamma LUT
constexpr double kReadNoise = 0.003;        // linear units (1 = full scale)
constexpr double kShotNoise = 0.0006;       // variance per unit signal
constexpr double kSunDiskCos = 0.99995;     // ~0.57 deg radius
constexpr double kSunDiskRadiance = 60.0;

// Linear-RGB colours of light and media (x = R, y = G, z = B).
constexpr Vec3 kHazeColor{0.25, 0.3, 0.27};  // x ambient radiance
constexpr Vec3 kSkyColor{0.75, 0.85, 1.0};   // x sky radiance
constexpr Vec3 kSunColor{1.0, 0.97, 0.9};
constexpr Vec3 kGlareColor{1.0, 0.95, 0.85};
constexpr Vec3 kFarForestColor{0.05, 0.07, 0.04};  // x ambient radiance
constexpr Vec3 kWaterMurk{0.06, 0.05, 0.035};      // light from below the surface
constexpr Vec3 kUp{0.0, 0.0, 1.0};

// Random-but-fixed sequence parameters, all from the seed.
enum ParamTag : uint32_t {
    kTagGain = 101,
    kTagJitter,
    kTagNoise,
    kTagAutoGain,
    kTagSpeed,
    kTagYaw
};

// Driven motion (ScenePreset::drivenMotion).
constexpr int kDriveSubsteps = 4;       // integration steps per frame
constexpr double kSpeedSegmentS = 3.0;  // one drawn speed per segment
constexpr double kYawSegmentS = 2.0;    // one drawn yaw rate per segment
constexpr double kMaxSpeedMps = 3.0;
constexpr double kWheelbaseM = 1.0;  // pitch from the ground under front and rear wheels
constexpr double kTrackM = 0.8;      // roll from the ground under left and right wheels

struct DriveState {
    double x = 0.0;
    double y = 0.0;
    double yaw = 0.0;  // radians from +x towards +y
};

// Objects binned by screen tile for one camera; `always` holds objects
// straddling the camera plane (their projection is unbounded).
struct TileGrid {
    int tilesX = 0;
    int tilesY = 0;
    std::vector<std::vector<uint32_t>> cells;  // each list sorted by nearM
    std::vector<uint32_t> always;
    std::vector<double> nearM;    // per primitive: distance camera -> bounding box
    std::vector<uint32_t> order;  // primitives by increasing nearM

    void reset(int tx, int ty) {
        tilesX = tx;
        tilesY = ty;
        cells.resize(static_cast<size_t>(tx) * static_cast<size_t>(ty));
        for (auto& c : cells) c.clear();
        always.clear();
    }
    const std::vector<uint32_t>& at(int u, int v) const {
        return cells[static_cast<size_t>(v / kTileHeightPx) * static_cast<size_t>(tilesX) +
                     static_cast<size_t>(u / kTileWidthPx)];
    }
};

// Trunk shadows on the ground: each trunk's shadow is a 2D strip from its
// base away from the sun; strips are binned in a world-xy grid per frame.
struct ShadowGrid {
    static constexpr double kCellM = 1.0;
    double x0 = 0.0;
    double y0 = 0.0;
    int nx = 0;
    int ny = 0;
    std::vector<std::vector<uint32_t>> cells;
    struct Strip {
        double ax, ay, bx, by, radiusM;
    };
    std::vector<Strip> strips;

    void reset(double xMin, double yMin, double xMax, double yMax) {
        x0 = xMin;
        y0 = yMin;
        nx = static_cast<int>(std::ceil((xMax - xMin) / kCellM));
        ny = static_cast<int>(std::ceil((yMax - yMin) / kCellM));
        cells.resize(static_cast<size_t>(nx) * static_cast<size_t>(ny));
        for (auto& c : cells) c.clear();
        strips.clear();
    }
    long indexOf(double x, double y) const {
        const int ix = static_cast<int>(std::floor((x - x0) / kCellM));
        const int iy = static_cast<int>(std::floor((y - y0) / kCellM));
        if (ix < 0 || iy < 0 || ix >= nx || iy >= ny) return -1;
        return static_cast<long>(iy) * nx + ix;
    }
    const std::vector<uint32_t>* at(double x, double y) const {
        const long i = indexOf(x, y);
        return i < 0 ? nullptr : &cells[static_cast<size_t>(i)];
    }
    std::vector<uint32_t>* at(double x, double y) {
        const long i = indexOf(x, y);
        return i < 0 ? nullptr : &cells[static_cast<size_t>(i)];
    }
};

struct CameraFrame {
    Vec3 origin;
    Vec3 x;  // right
    Vec3 y;  // down
    Vec3 z;  // optical axis
};

Vec3 mirrorZ(Vec3 v, double level) {
    return {v.x, v.y, 2.0 * level - v.z};
}
Vec3 flipZ(Vec3 v) {
    return {v.x, v.y, -v.z};
}

enum class SurfaceKind : uint8_t { kNone, kGround, kWater, kPrimitive };

struct Sample {
    Vec3 radiance;
    uint8_t label = toByte(ClassId::kIgnore);
    double depthM = 0.0;  // along the optical axis, 0 = none
};

}  // namespace

struct Renderer::Impl {
    SimConfig config;
    ScenePreset scene;
    World world;
    double focalPx = 0.0;
    double cxPx = 0.0;
    double cyPx = 0.0;
    uint32_t seed = 0;
    std::array<uint8_t, kLutSize> gammaLut{};
    // Per-frame scratch, reused.
    std::vector<Primitive> prims;
    TileGrid tiles[2];
    TileGrid mirrorTiles[2];
    ShadowGrid shadows;

    Impl(const SimConfig& c, const ScenePreset& s)
        : config(c), scene(s), world(s, c.seed), seed(hash32(c.seed ^ 0x5eedU)) {
        if (s.drawnMount) {
            config.mountHeightM = s.mountHeightM;
            config.mountPitchDeg = s.mountPitchDeg;
        }
        focalPx = c.effectiveFocalPx();
        cxPx = 0.5 * (c.widthPx - 1);
        cyPx = 0.5 * (c.heightPx - 1);
        for (int i = 0; i < kLutSize; ++i) {
            const double v = static_cast<double>(i) / (kLutSize - 1);
            gammaLut[static_cast<size_t>(i)] =
                static_cast<uint8_t>(std::lround(255.0 * std::pow(v, 1.0 / c.physics.gamma)));
        }
    }

    double timeS(int frame) const { return frame / config.fps; }
    double smoothJitter(uint32_t tag, int frame, double f1Hz, double f2Hz) const;
    CameraFrame leftCamera(int frame) const;
    double segmentValue(uint32_t tag, double tS, double segmentS, int which) const;
    DriveState drive(int frame) const;
    CameraFrame drivenCamera(int frame) const;
    // The sequence world frame's origin: the ground below the camera at frame 0.
    Vec3 sequenceOrigin() const;
    double autoGain(int frame) const;
    double rightRatio(int frame) const;
    void buildTiles(const CameraFrame& cam, int marginPx, TileGrid& grid) const;
    Sample tracePrimary(const CameraFrame& cam, const TileGrid& grid, const TileGrid& mirror,
                        Vec3 dir, double cosAxis, int u, int v, double polarizerRad,
                        double tSec) const;
    Vec3 traceReflection(const TileGrid& mirror, Vec3 mirrorOrigin, Vec3 origin, Vec3 dir, int u,
                         int v) const;
    Vec3 shadePrimitive(const Primitive& prim, Vec3 p, double footprintM) const;
    Vec3 shadeGround(Vec3 p, double footprintM) const;
    void buildShadows(Vec3 rigPosition);
    double trunkShadow(Vec3 p, double footprintM) const;
    Vec3 shadeWater(Vec3 eye, const TileGrid& mirror, Vec3 p, Vec3 dir, bool running, int u, int v,
                    double polarizerRad, double tSec) const;
    Vec3 skyRadiance(Vec3 dir) const;
    Vec3 canopyOrSky(Vec3 origin, Vec3 dir, double& depthAlongRay) const;
    Vec3 fog(Vec3 radiance, double t) const;
    Vec3 glare(Vec3 dir) const;
    void renderRows(int side, const CameraFrame& cam, int frame, int firstRow, int rowStep,
                    RenderedFrame& out) const;
};

double Renderer::Impl::smoothJitter(uint32_t tag, int frame, double f1Hz, double f2Hz) const {
    // Two slow oscillations (body modes over rough ground) plus a small
    // per-frame kick; in [-1, 1] roughly.
    const double t = timeS(frame);
    const double ph1 = 2.0 * std::numbers::pi * unitFromHash(hash2(seed, tag, 1));
    const double ph2 = 2.0 * std::numbers::pi * unitFromHash(hash2(seed, tag, 2));
    const double kick = gaussianFromHash(hash2(seed ^ tag, frame, 3));
    return 0.6 * std::sin(2.0 * std::numbers::pi * f1Hz * t + ph1) +
           0.3 * std::sin(2.0 * std::numbers::pi * f2Hz * t + ph2) + 0.1 * kick;
}

// Speed (which 0) or yaw rate (which 1) at time tS: one draw per segment,
// eased into the next over the segment's last 40 %.
double Renderer::Impl::segmentValue(uint32_t tag, double tS, double segmentS, int which) const {
    const double pos = tS / segmentS;
    const int k = static_cast<int>(std::floor(pos));
    auto draw = [&](int segment) {
        HashStream rng(hash2(seed, static_cast<int32_t>(tag), segment));
        const double u = rng.next();
        if (which == 0) {
            if (u < scene.stopShare) return 0.0;
            return std::min(kMaxSpeedMps, scene.cruiseMps * rng.range(0.5, 1.5));
        }
        return u < 0.4 ? 0.0 : rng.range(-scene.maxYawRateDegS, scene.maxYawRateDegS) * kDegToRad;
    };
    return draw(k) + (draw(k + 1) - draw(k)) * smoothStep(0.6, 1.0, pos - k);
}

DriveState Renderer::Impl::drive(int frame) const {
    const double dt = 1.0 / (config.fps * kDriveSubsteps);
    const double limit = scene.maxHeadingDeg * kDegToRad;
    DriveState s;
    for (int i = 0; i < frame * kDriveSubsteps; ++i) {
        const double t = i * dt;
        const double v = segmentValue(kTagSpeed, t, kSpeedSegmentS, 0);
        double w = segmentValue(kTagYaw, t, kYawSegmentS, 1);
        if (w * s.yaw > 0.0) w *= 1.0 - smoothStep(0.5 * limit, limit, std::fabs(s.yaw));
        s.x += v * std::cos(s.yaw) * dt;
        s.y += v * std::sin(s.yaw) * dt;
        s.yaw += w * dt;
    }
    return s;
}

// The rig on its wheels: height, pitch and roll from the ground under them.
CameraFrame Renderer::Impl::drivenCamera(int frame) const {
    const DriveState d = drive(frame);
    const double c = std::cos(d.yaw);
    const double sy = std::sin(d.yaw);
    const double hf = world.groundHeight(d.x + 0.5 * kWheelbaseM * c, d.y + 0.5 * kWheelbaseM * sy);
    const double hr = world.groundHeight(d.x - 0.5 * kWheelbaseM * c, d.y - 0.5 * kWheelbaseM * sy);
    const double hl = world.groundHeight(d.x - 0.5 * kTrackM * sy, d.y + 0.5 * kTrackM * c);
    const double hrt = world.groundHeight(d.x + 0.5 * kTrackM * sy, d.y - 0.5 * kTrackM * c);
    const bool jitter = config.physics.poseJitter;
    const double pitchJ =
        jitter ? scene.jitterPitchDeg * smoothJitter(kTagJitter, frame, 0.7, 1.9) : 0.0;
    const double rollJ =
        jitter ? scene.jitterRollDeg * smoothJitter(kTagJitter + 10, frame, 0.5, 1.3) : 0.0;
    const double dh =
        jitter ? scene.jitterHeightM * smoothJitter(kTagJitter + 20, frame, 0.9, 2.3) : 0.0;
    const double pitch =
        config.mountPitchDeg * kDegToRad + std::atan2(hf - hr, kWheelbaseM) + pitchJ * kDegToRad;
    const double roll = std::atan2(hl - hrt, kTrackM) + rollJ * kDegToRad;
    const double cp = std::cos(pitch);
    const double sp = std::sin(pitch);
    const Vec3 forward{cp * c, cp * sy, sp};
    const Vec3 right0{sy, -c, 0.0};
    const Vec3 down0{sp * c, sp * sy, -cp};
    CameraFrame cam;
    cam.z = forward;
    cam.x = right0 * std::cos(roll) - down0 * std::sin(roll);
    cam.y = right0 * std::sin(roll) + down0 * std::cos(roll);
    cam.origin = {d.x, d.y, 0.25 * (hf + hr + hl + hrt) + config.mountHeightM + dh};
    return cam;
}

CameraFrame Renderer::Impl::leftCamera(int frame) const {
    if (scene.drivenMotion) return drivenCamera(frame);
    const bool jitter = config.physics.poseJitter;
    const double x = config.speedMps * timeS(frame);
    const double pitchJ =
        jitter ? scene.jitterPitchDeg * smoothJitter(kTagJitter, frame, 0.7, 1.9) : 0.0;
    const double rollJ =
        jitter ? scene.jitterRollDeg * smoothJitter(kTagJitter + 10, frame, 0.5, 1.3) : 0.0;
    const double dh =
        jitter ? scene.jitterHeightM * smoothJitter(kTagJitter + 20, frame, 0.9, 2.3) : 0.0;
    const double pitch =
        config.mountPitchDeg * kDegToRad + std::atan(world.baseSlopeAlong(x)) + pitchJ * kDegToRad;
    const double roll = rollJ * kDegToRad;
    const double cp = std::cos(pitch);
    const double sp = std::sin(pitch);
    const Vec3 forward{cp, 0.0, sp};
    const Vec3 right0{0.0, -1.0, 0.0};
    const Vec3 down0{sp, 0.0, -cp};
    CameraFrame cam;
    cam.z = forward;
    cam.x = right0 * std::cos(roll) - down0 * std::sin(roll);
    cam.y = right0 * std::sin(roll) + down0 * std::cos(roll);
    cam.origin = {x, 0.0, world.baseHeight(x, 0.0) + config.mountHeightM + dh};
    return cam;
}

double Renderer::Impl::autoGain(int frame) const {
    if (!config.physics.gainMismatch) return 1.0;
    constexpr double kDriftAmplitude = 0.03;
    constexpr double kDriftPeriodS = 7.0;
    const double ph = 2.0 * std::numbers::pi * unitFromHash(hash2(seed, kTagAutoGain, 0));
    return 1.0 +
           kDriftAmplitude * std::sin(2.0 * std::numbers::pi * timeS(frame) / kDriftPeriodS + ph);
}

double Renderer::Impl::rightRatio(int frame) const {
    if (config.physics.fixedRightGain > 0.0) return config.physics.fixedRightGain;
    if (!config.physics.gainMismatch) return 1.0;
    constexpr double kMinRatio = 0.9;
    constexpr double kMaxRatio = 1.1;
    constexpr double kWander = 0.01;
    constexpr double kWanderPeriodS = 11.0;
    const double base =
        kMinRatio + (kMaxRatio - kMinRatio) * unitFromHash(hash2(seed, kTagGain, 0));
    const double ph = 2.0 * std::numbers::pi * unitFromHash(hash2(seed, kTagGain, 1));
    return base *
           (1.0 + kWander * std::sin(2.0 * std::numbers::pi * timeS(frame) / kWanderPeriodS + ph));
}

void Renderer::Impl::buildTiles(const CameraFrame& cam, int marginPx, TileGrid& grid) const {
    const int w = config.widthPx;
    const int h = config.heightPx;
    grid.reset((w + kTileWidthPx - 1) / kTileWidthPx, (h + kTileHeightPx - 1) / kTileHeightPx);
    // Bin nearest first, so a ray can stop once its hit is nearer than the
    // next candidate's box.
    grid.nearM.resize(prims.size());
    grid.order.resize(prims.size());
    for (size_t i = 0; i < prims.size(); ++i) {
        const Primitive& p = prims[i];
        const Vec3 c = cam.origin;
        const Vec3 gap{std::max({p.boxMin.x - c.x, 0.0, c.x - p.boxMax.x}),
                       std::max({p.boxMin.y - c.y, 0.0, c.y - p.boxMax.y}),
                       std::max({p.boxMin.z - c.z, 0.0, c.z - p.boxMax.z})};
        grid.nearM[i] = length(gap);
        grid.order[i] = static_cast<uint32_t>(i);
    }
    std::sort(grid.order.begin(), grid.order.end(), [&grid](uint32_t a, uint32_t b) {
        return grid.nearM[a] != grid.nearM[b] ? grid.nearM[a] < grid.nearM[b] : a < b;
    });
    for (const uint32_t i : grid.order) {
        const Primitive& p = prims[i];
        double uMin = 1e30, uMax = -1e30, vMin = 1e30, vMax = -1e30;
        int behind = 0;
        for (int c = 0; c < 8; ++c) {
            const Vec3 corner{(c & 1) ? p.boxMax.x : p.boxMin.x, (c & 2) ? p.boxMax.y : p.boxMin.y,
                              (c & 4) ? p.boxMax.z : p.boxMin.z};
            const Vec3 rel = corner - cam.origin;
            const double zc = dot(rel, cam.z);
            if (zc < kNearM) {
                ++behind;
                continue;
            }
            const double u = focalPx * dot(rel, cam.x) / zc + cxPx;
            const double v = focalPx * dot(rel, cam.y) / zc + cyPx;
            uMin = std::min(uMin, u);
            uMax = std::max(uMax, u);
            vMin = std::min(vMin, v);
            vMax = std::max(vMax, v);
        }
        if (behind == 8) continue;
        const uint32_t index = i;
        if (behind > 0) {
            grid.always.push_back(index);
            continue;
        }
        const int u0 = std::max(0, static_cast<int>(std::floor(uMin)) - 1 - marginPx);
        const int u1 = std::min(w - 1, static_cast<int>(std::ceil(uMax)) + 1 + marginPx);
        const int v0 = std::max(0, static_cast<int>(std::floor(vMin)) - 1 - marginPx);
        const int v1 = std::min(h - 1, static_cast<int>(std::ceil(vMax)) + 1 + marginPx);
        if (u0 > u1 || v0 > v1) continue;
        for (int ty = v0 / kTileHeightPx; ty <= v1 / kTileHeightPx; ++ty) {
            for (int tx = u0 / kTileWidthPx; tx <= u1 / kTileWidthPx; ++tx) {
                grid.cells[static_cast<size_t>(ty) * static_cast<size_t>(grid.tilesX) +
                           static_cast<size_t>(tx)]
                    .push_back(index);
            }
        }
    }
}

Vec3 Renderer::Impl::fog(Vec3 radiance, double t) const {
    if (!config.physics.haze) return radiance;
    const Vec3 haze = kHazeColor * scene.ambientRadiance;
    return lerp(radiance, haze, 1.0 - std::exp(-t / kFogDistanceM));
}

Vec3 Renderer::Impl::skyRadiance(Vec3 dir) const {
    const double cosSun = dot(dir, world.sunDirection());
    if (cosSun > kSunDiskCos) return kSunColor * kSunDiskRadiance;
    constexpr double kAureoleWidth = 30.0;
    const double aureole = 1.0 + 3.0 * std::exp(-(1.0 - cosSun) * kAureoleWidth);
    return kSkyColor * (scene.skyRadiance * aureole);
}

Vec3 Renderer::Impl::glare(Vec3 dir) const {
    if (scene.glareStrength <= 0.0) return {};
    const double oneMinusCos = 1.0 - dot(dir, world.sunDirection());
    constexpr double kCoreWidth = 400.0;  // ~4 deg core
    constexpr double kHaloWidth = 20.0;   // ~18 deg halo
    constexpr double kHaloWeight = 0.08;
    const double g =
        std::exp(-oneMinusCos * kCoreWidth) + kHaloWeight * std::exp(-oneMinusCos * kHaloWidth);
    return kGlareColor * (scene.glareStrength * scene.sunRadiance * g);
}

Vec3 Renderer::Impl::canopyOrSky(Vec3 origin, Vec3 dir, double& depthAlongRay) const {
    depthAlongRay = 0.0;
    const double t = world.canopyCrossing(origin, dir, kCanopyRangeM);
    if (t <= 0.0) return fog(kFarForestColor * scene.ambientRadiance, kMaxRangeM);
    const Vec3 p = origin + dir * t;
    const double gap = world.canopyGap(p.x, p.y);
    // Leaves seen from below are lit through by the sky (translucent).
    const Vec3 leaves = world.canopyAlbedo(p.x, p.y) * (scene.skyRadiance * 0.6);
    if (gap < 0.5) depthAlongRay = t;
    return lerp(fog(leaves, t), skyRadiance(dir), gap);
}

void Renderer::Impl::buildShadows(Vec3 rig) {
    constexpr double kShadowBehindM = 8.0;
    constexpr double kShadowAheadM = 40.0;
    constexpr double kShadowSideM = 25.0;
    constexpr double kMaxShadowLengthM = 15.0;
    shadows.reset(rig.x - kShadowBehindM, rig.y - kShadowSideM, rig.x + kShadowAheadM,
                  rig.y + kShadowSideM);
    const Vec3 sun = world.sunDirection();
    if (sun.z <= 1e-3) return;
    for (const Primitive& p : prims) {
        if (p.kind != Primitive::Kind::kTrunk) continue;
        // Base where the axis meets its ground height, top projected along
        // the sun onto that level; the strip is capped in length.
        const Vec3 base = p.anchor + p.axis * kTrunkBuryM;
        const Vec3 top = p.anchor + p.axis * p.lengthM;
        const Vec3 tip = top - sun * ((top.z - base.z) / sun.z);
        Vec3 along = tip - base;
        along.z = 0.0;
        const double len = length(along);
        if (len > kMaxShadowLengthM) along = along * (kMaxShadowLengthM / len);
        const ShadowGrid::Strip s{base.x, base.y, base.x + along.x, base.y + along.y, p.radiusM};
        const auto index = static_cast<uint32_t>(shadows.strips.size());
        shadows.strips.push_back(s);
        const double pad = p.radiusM + ShadowGrid::kCellM;
        for (double y = std::min(s.ay, s.by) - pad; y <= std::max(s.ay, s.by) + pad;
             y += ShadowGrid::kCellM) {
            for (double x = std::min(s.ax, s.bx) - pad; x <= std::max(s.ax, s.bx) + pad;
                 x += ShadowGrid::kCellM) {
                // Cells the strip's bounding box touches (x, y step by whole cells).
                if (std::vector<uint32_t>* cell = shadows.at(x, y)) {
                    if (cell->empty() || cell->back() != index) cell->push_back(index);
                }
            }
        }
    }
}

double Renderer::Impl::trunkShadow(Vec3 p, double footprintM) const {
    const std::vector<uint32_t>* cell = shadows.at(p.x, p.y);
    if (cell == nullptr) return 0.0;
    double shadow = 0.0;
    for (const uint32_t i : *cell) {
        const ShadowGrid::Strip& s = shadows.strips[i];
        const double dx = s.bx - s.ax;
        const double dy = s.by - s.ay;
        const double len2 = dx * dx + dy * dy;
        double w = len2 > 0.0 ? ((p.x - s.ax) * dx + (p.y - s.ay) * dy) / len2 : 0.0;
        if (w < 0.0 || w > 1.0) continue;
        const double ex = p.x - (s.ax + w * dx);
        const double ey = p.y - (s.ay + w * dy);
        const double dist = std::sqrt(ex * ex + ey * ey);
        // Penumbra widens along the strip (sun disk ~0.5 deg), at least a pixel.
        constexpr double kPenumbraPerM = 0.01;
        const double soft = std::max(footprintM, kPenumbraPerM * w * std::sqrt(len2));
        shadow = std::max(shadow, 1.0 - smoothStep(s.radiusM - soft, s.radiusM + soft, dist));
    }
    return shadow;
}

Vec3 Renderer::Impl::shadeGround(Vec3 p, double footprintM) const {
    const Vec3 n = world.groundNormal(p.x, p.y, p.z);  // p is on the ground
    double sun = std::max(0.0, dot(n, world.sunDirection())) * world.sunVisibility(p);
    constexpr double kNoSun = 1e-4;  // skip the shadow test where no direct sun arrives
    if (sun > kNoSun) sun *= 1.0 - trunkShadow(p, footprintM);
    return world.groundAlbedo(p.x, p.y, footprintM) *
           (scene.ambientRadiance * (0.7 + 0.3 * n.z) + scene.sunRadiance * sun);
}

Vec3 Renderer::Impl::shadePrimitive(const Primitive& prim, Vec3 p, double footprintM) const {
    const Vec3 n = primitiveNormal(prim, p);
    const double sun = std::max(0.0, dot(n, world.sunDirection())) * world.sunVisibility(p);
    // Sky light comes mostly from above; sides facing down get less.
    const double ambient = scene.ambientRadiance * (0.65 + 0.35 * n.z);
    return world.primitiveAlbedo(prim, p, footprintM) * (ambient + scene.sunRadiance * sun);
}

Vec3 Renderer::Impl::traceReflection(const TileGrid& mirror, Vec3 mirrorOrigin, Vec3 origin,
                                     Vec3 dir, int u, int v) const {
    double tBest = kMaxRangeM;
    const Primitive* hit = nullptr;
    // The ray starts on the water, `offset` along the mirror camera's ray.
    const double offset = length(origin - mirrorOrigin);
    auto test = [&](const std::vector<uint32_t>& list) {
        for (const uint32_t i : list) {
            if (mirror.nearM[i] - offset >= tBest) break;
            double t = 0.0;
            if (intersectPrimitive(prims[i], origin, dir, kNearM, tBest, t)) {
                tBest = t;
                hit = &prims[i];
            }
        }
    };
    test(mirror.at(u, v));
    test(mirror.always);
    if (hit != nullptr) {
        const Vec3 p = origin + dir * tBest;
        return fog(shadePrimitive(*hit, p, tBest / focalPx), tBest);
    }
    double depth = 0.0;
    return canopyOrSky(origin, dir, depth);
}

Vec3 Renderer::Impl::shadeWater(Vec3 eye, const TileGrid& mirror, Vec3 p, Vec3 dir, bool running,
                                int u, int v, double polarizerRad, double tSec) const {
    const Vec3 n = running ? world.runningWaterNormal(p, tSec) : kUp;
    const Reflectance r = fresnelReflectance(-dot(dir, n), kWaterRefractiveIndex);
    constexpr double kMinReflectedRise = 0.02;  // ripples must not reflect into the water
    Vec3 refl = reflect(dir, n);
    if (refl.z < kMinReflectedRise) refl = normalize(Vec3{refl.x, refl.y, kMinReflectedRise});
    const Vec3 mirrored = traceReflection(mirror, mirrorZ(eye, world.waterLevel()), p, refl, u, v);
    // A polarizer at angle phi from horizontal passes the s (horizontal)
    // reflected part as cos^2(phi) and the p part as sin^2(phi); its 50 %
    // loss on unpolarized light is folded into the exposure, so diffuse
    // light passes unchanged on both sides.
    const double c2 = std::cos(polarizerRad) * std::cos(polarizerRad);
    const double specular = r.rs * c2 + r.rp * (1.0 - c2);
    const double body = config.physics.waterBodyScale * (1.0 - 0.5 * (r.rs + r.rp));
    const Vec3 murk =
        kWaterMurk * (scene.ambientRadiance + 0.5 * scene.sunRadiance * world.sunVisibility(p));
    return mirrored * specular + murk * body;
}

Sample Renderer::Impl::tracePrimary(const CameraFrame& cam, const TileGrid& grid,
                                    const TileGrid& mirror, Vec3 dir, double cosAxis, int u, int v,
                                    double polarizerRad, double tSec) const {
    const Vec3 o = cam.origin;
    double tBest = kMaxRangeM;
    SurfaceKind kind = SurfaceKind::kNone;
    const Primitive* hitPrim = nullptr;
    bool running = false;
    double t = 0.0;
    if (world.intersectWater(o, dir, kNearM, tBest, t, running)) {
        tBest = t;
        kind = SurfaceKind::kWater;
    }
    if (world.intersectGround(o, dir, kNearM, tBest, t)) {
        tBest = t;
        kind = SurfaceKind::kGround;
    }
    auto test = [&](const std::vector<uint32_t>& list) {
        for (const uint32_t i : list) {
            if (grid.nearM[i] >= tBest) break;
            if (intersectPrimitive(prims[i], o, dir, kNearM, tBest, t)) {
                tBest = t;
                hitPrim = &prims[i];
                kind = SurfaceKind::kPrimitive;
            }
        }
    };
    test(grid.at(u, v));
    test(grid.always);
    Sample s;
    const Vec3 p = o + dir * tBest;
    const double footprintM = tBest / focalPx;
    switch (kind) {
        case SurfaceKind::kGround:
            s.radiance = shadeGround(p, footprintM);
            // Ground more than the step below the surrounding ground: a ditch
            // or drop-off (tests/sim/README.md, labelling rules).
            s.label = world.hasNegatives() && world.negativeDepth(p.x, p.y) > kTraversableStepM
                          ? toByte(ClassId::kObstacle)
                          : toByte(ClassId::kGround);
            break;
        case SurfaceKind::kPrimitive:
            s.radiance = shadePrimitive(*hitPrim, p, footprintM);
            s.label = toByte(hitPrim->kind == Primitive::Kind::kTrunk ? ClassId::kTrunk
                             : hitPrim->groundLabel                   ? ClassId::kGround
                                                                      : ClassId::kObstacle);
            break;
        case SurfaceKind::kWater:
            s.radiance = shadeWater(cam.origin, mirror, p, dir, running, u, v, polarizerRad, tSec);
            s.label = toByte(ClassId::kWater);
            break;
        case SurfaceKind::kNone: {
            double along = 0.0;
            s.radiance = canopyOrSky(o, dir, along);
            s.depthM = along * cosAxis;
            return s;
        }
    }
    s.radiance = fog(s.radiance, tBest);
    s.depthM = tBest * cosAxis;
    if (s.depthM > kLabelRangeM) s.label = toByte(ClassId::kIgnore);
    return s;
}

void Renderer::Impl::renderRows(int side, const CameraFrame& cam, int frame, int firstRow,
                                int rowStep, RenderedFrame& out) const {
    const int w = config.widthPx;
    const double polarizer =
        (side == 0 ? config.polarizerLeftDeg : config.polarizerRightDeg) * kDegToRad;
    const double gain = scene.exposure * config.physics.exposureScale * autoGain(frame) *
                        (side == 0 ? 1.0 : rightRatio(frame));
    const double tSec = timeS(frame);
    const uint32_t noiseSeed = hash2(hashCombine(seed, kTagNoise), frame, side);
    const double fb = focalPx * config.baselineM;
    cv::Mat& image = side == 0 ? out.left : out.right;
    for (int v = firstRow; v < config.heightPx; v += rowStep) {
        auto* px = image.ptr<uint8_t>(v);
        auto* label = out.labels.ptr<uint8_t>(v);
        auto* disp = out.disparityPx.ptr<float>(v);
        const Vec3 rowDir = cam.z + cam.y * ((v - cyPx) / focalPx);
        for (int u = 0; u < w; ++u) {
            const Vec3 raw = rowDir + cam.x * ((u - cxPx) / focalPx);
            const double inv = 1.0 / length(raw);
            const Vec3 dir = raw * inv;
            Sample s =
                tracePrimary(cam, tiles[side], mirrorTiles[side], dir, inv, u, v, polarizer, tSec);
            s.radiance = s.radiance + glare(dir);
            const uint32_t h = hash32(noiseSeed + static_cast<uint32_t>(v * w + u));
            const double rgb[3] = {s.radiance.z, s.radiance.y, s.radiance.x};  // BGR
            for (int c = 0; c < 3; ++c) {
                double value = rgb[c] * gain;
                if (config.physics.sensorNoise) {
                    const double sigma =
                        scene.noiseScale *
                        std::sqrt(kReadNoise * kReadNoise + kShotNoise * std::max(0.0, value));
                    value += sigma * gaussianFromHash(hash32(h + static_cast<uint32_t>(c)));
                }
                const double clamped = std::clamp(value, 0.0, 1.0);
                // clamped >= 0, so +0.5 and truncation round correctly (and
                // avoid a libm call per channel).
                px[3 * u + c] = gammaLut[static_cast<size_t>(
                    clamped * (kLutSize - 1) + 0.5)];  // NOLINT(bugprone-incorrect-roundings)
            }
            if (side == 0) {
                label[u] = s.label;
                disp[u] = s.depthM > 0.0 ? static_cast<float>(fb / s.depthM) : 0.0F;
            }
        }
    }
}

Renderer::Renderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;
Renderer::~Renderer() = default;

Result<Renderer> Renderer::create(const SimConfig& config) {
    auto preset = findPreset(config.preset, config.seed);
    if (!preset) return preset.error();
    return create(config, preset.value());
}

Result<Renderer> Renderer::create(const SimConfig& config, const ScenePreset& scene) {
    if (Status s = validate(config); !s) return s.error();
    return Renderer(std::make_unique<Impl>(config, scene));
}

void Renderer::render(int frameIndex, RenderedFrame& out) {
    Impl& im = *impl_;
    const int w = im.config.widthPx;
    const int h = im.config.heightPx;
    out.frameIndex = frameIndex;
    out.captureUs = std::llround(frameIndex * 1e6 / im.config.fps);
    out.left.create(h, w, CV_8UC3);
    out.right.create(h, w, CV_8UC3);
    out.labels.create(h, w, CV_8UC1);
    out.disparityPx.create(h, w, CV_32FC1);

    CameraFrame cams[2];
    cams[0] = im.leftCamera(frameIndex);
    cams[1] = cams[0];
    cams[1].origin = cams[0].origin + cams[0].x * im.config.baselineM;
    const Vec3 at = cams[0].origin;
    im.world.gatherPrimitives(at.x - kGatherBehindM, at.x + kGatherAheadM, at.y - kGatherSideM,
                              at.y + kGatherSideM, im.prims);
    im.buildShadows(at);
    const double level = im.world.waterLevel();
    const int mirrorMargin = im.scene.water == WaterKind::kRunning ? kMirrorMarginRunningPx : 0;
    for (int side = 0; side < 2; ++side) {
        im.buildTiles(cams[side], 0, im.tiles[side]);
        if (im.world.hasWater()) {
            CameraFrame m{mirrorZ(cams[side].origin, level), flipZ(cams[side].x),
                          flipZ(cams[side].y), flipZ(cams[side].z)};
            im.buildTiles(m, mirrorMargin, im.mirrorTiles[side]);
        } else {
            im.mirrorTiles[side].reset(im.tiles[side].tilesX, im.tiles[side].tilesY);
        }
    }
    const int threads = im.config.threads;
    auto work = [&](int k) {
        for (int side = 0; side < 2; ++side)
            im.renderRows(side, cams[side], frameIndex, k, threads, out);
    };
    if (threads == 1) {
        work(0);
        return;
    }
    std::vector<std::thread> pool;
    pool.reserve(static_cast<size_t>(threads - 1));
    for (int k = 1; k < threads; ++k) pool.emplace_back(work, k);
    work(0);
    for (auto& t : pool) t.join();
}

drivers::SequenceInfo Renderer::sequenceInfo(int frameCount) const {
    drivers::SequenceInfo info;
    info.imageWidthPx = impl_->config.widthPx;
    info.imageHeightPx = impl_->config.heightPx;
    info.fps = impl_->config.fps;
    info.rectified = true;
    info.focalPx = impl_->focalPx;
    info.cxPx = impl_->cxPx;
    info.cyPx = impl_->cyPx;
    info.baselineM = impl_->config.baselineM;
    // A drawn mount is known to the vehicle only as its nominal values.
    const ScenePreset& scene = impl_->scene;
    info.mountHeightM = scene.drawnMount ? scene.nominalMountHeightM : impl_->config.mountHeightM;
    info.mountPitchDeg =
        scene.drawnMount ? scene.nominalMountPitchDeg : impl_->config.mountPitchDeg;
    info.polarizerLeftDeg = impl_->config.polarizerLeftDeg;
    info.polarizerRightDeg = impl_->config.polarizerRightDeg;
    info.frameCount = frameCount;
    return info;
}

CameraPose Renderer::cameraPose(int frameIndex) const {
    const CameraFrame cam = impl_->leftCamera(frameIndex);
    CameraPose pose;
    const Vec3* src[4] = {&cam.origin, &cam.x, &cam.y, &cam.z};
    double* dst[4] = {pose.positionM, pose.xAxis, pose.yAxis, pose.zAxis};
    for (int i = 0; i < 4; ++i) {
        dst[i][0] = src[i]->x;
        dst[i][1] = src[i]->y;
        dst[i][2] = src[i]->z;
    }
    return pose;
}

namespace {

// Unit quaternion (qx, qy, qz, qw) of the rotation whose matrix has columns
// a, b, c (Shepperd's method: the largest diagonal term avoids cancellation).
void quaternionFromColumns(Vec3 a, Vec3 b, Vec3 c, double q[4]) {
    const double trace = a.x + b.y + c.z;
    if (trace > 0.0) {
        const double s = 2.0 * std::sqrt(1.0 + trace);
        q[3] = 0.25 * s;
        q[0] = (b.z - c.y) / s;
        q[1] = (c.x - a.z) / s;
        q[2] = (a.y - b.x) / s;
    } else if (a.x > b.y && a.x > c.z) {
        const double s = 2.0 * std::sqrt(1.0 + a.x - b.y - c.z);
        q[3] = (b.z - c.y) / s;
        q[0] = 0.25 * s;
        q[1] = (b.x + a.y) / s;
        q[2] = (c.x + a.z) / s;
    } else if (b.y > c.z) {
        const double s = 2.0 * std::sqrt(1.0 + b.y - a.x - c.z);
        q[3] = (c.x - a.z) / s;
        q[0] = (b.x + a.y) / s;
        q[1] = 0.25 * s;
        q[2] = (c.y + b.z) / s;
    } else {
        const double s = 2.0 * std::sqrt(1.0 + c.z - a.x - b.y);
        q[3] = (a.y - b.x) / s;
        q[0] = (c.x + a.z) / s;
        q[1] = (c.y + b.z) / s;
        q[2] = 0.25 * s;
    }
}

}  // namespace

Vec3 Renderer::Impl::sequenceOrigin() const {
    const Vec3 at = leftCamera(0).origin;
    return {at.x, at.y, world.groundHeight(at.x, at.y)};
}

SequencePose Renderer::sequencePose(int frameIndex) const {
    const CameraFrame cam = impl_->leftCamera(frameIndex);
    const Vec3 p = cam.origin - impl_->sequenceOrigin();
    SequencePose pose;
    pose.positionM[0] = p.x;
    pose.positionM[1] = p.y;
    pose.positionM[2] = p.z;
    quaternionFromColumns(cam.x, cam.y, cam.z, pose.quaternion);
    return pose;
}

SceneTruth Renderer::sceneTruth(int frameCount) const {
    const Impl& im = *impl_;
    double xMin = 1e30, xMax = -1e30, yMin = 1e30, yMax = -1e30;
    for (int i = 0; i < std::max(1, frameCount); ++i) {
        const Vec3 at = im.leftCamera(i).origin;
        xMin = std::min(xMin, at.x - kGatherBehindM);
        xMax = std::max(xMax, at.x + kLabelRangeM);
        yMin = std::min(yMin, at.y - kLabelRangeM);
        yMax = std::max(yMax, at.y + kLabelRangeM);
    }
    SceneTruth truth;
    const Vec3 origin = im.sequenceOrigin();
    truth.originM[0] = origin.x;
    truth.originM[1] = origin.y;
    truth.originM[2] = origin.z;
    im.world.truthObjects(xMin, xMax, yMin, yMax, origin, truth.trunks, truth.obstacles);
    im.world.negativeTruth(origin, truth.obstacles);
    truth.drawn.push_back({"right_left_gain_ratio_frame0", im.rightRatio(0)});
    im.world.drawnValues(xMin, xMax, origin, truth.drawn);
    return truth;
}

double Renderer::rightGain(int frameIndex) const {
    return impl_->rightRatio(frameIndex);
}
const SimConfig& Renderer::config() const {
    return impl_->config;
}
const ScenePreset& Renderer::scene() const {
    return impl_->scene;
}

}  // namespace canopy::sim
