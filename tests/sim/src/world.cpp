// Procedural world of canopy-sim. See world.h.
#include "world.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "canopy/sim/renderer.h"
#include "noise.h"

namespace canopy::sim {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// Guaranteed features near the path, one per slot along x (metres).
constexpr double kLaneStartM = 4.0;
constexpr double kLaneSpacingM = 7.0;
constexpr double kPondStartM = 4.5;
constexpr double kPondSpacingM = 9.0;
constexpr double kStreamStartM = 5.0;
constexpr double kStreamSpacingM = 14.0;
constexpr int kMaxSlots = 256;

// Random objects are generated per square cell of this size.
constexpr double kCellM = 6.0;
constexpr double kCellAreaPer100M2 = kCellM * kCellM / 100.0;

constexpr double kCorridorHalfWidthM = 0.6;  // the drive path kept free of trunks
constexpr double kWaterLevelM = -0.04;       // surface of all water bodies
constexpr double kNormalStepM = 0.02;        // finite-difference step for normals

// Distinct seeds per use, so features do not correlate.
enum SeedTag : uint32_t {
    kTagBumps = 1,
    kTagCanopy,
    kTagSoil,
    kTagLitter,
    kTagGrain,
    kTagLeaf,
    kTagPond,
    kTagStream,
    kTagLane,
    kTagCellTrunk,
    kTagCellRock,
    kTagCellBush,
    kTagCrest,
    kTagShore,
    kTagBark,
    kTagRipple,
    kTagMud,
    kTagCover,
    kTagUndergrowth,
    kTagBaseBush,
    kTagLog,
    kTagVariety,
    kTagSapling,
};

// Linear-RGB albedos (x = R, y = G, z = B). Bark spans the soil's range on
// purpose: colour alone must not separate trunks from ground.
namespace palette {
constexpr Vec3 kSoil{0.17, 0.12, 0.08};
constexpr Vec3 kDarkSoil{0.08, 0.06, 0.04};
constexpr Vec3 kLitterA{0.34, 0.21, 0.10};
constexpr Vec3 kLitterB{0.22, 0.16, 0.09};
constexpr Vec3 kMoss{0.10, 0.15, 0.05};
constexpr Vec3 kBarkDark{0.16, 0.12, 0.085};
constexpr Vec3 kBarkGrey{0.24, 0.22, 0.19};
constexpr Vec3 kLichen{0.3, 0.32, 0.24};
constexpr Vec3 kRockDark{0.2, 0.19, 0.17};
constexpr Vec3 kRockLight{0.34, 0.33, 0.3};
constexpr Vec3 kBushDark{0.04, 0.12, 0.03};
constexpr Vec3 kBushLight{0.12, 0.24, 0.06};
constexpr Vec3 kCanopyDark{0.02, 0.05, 0.015};
constexpr Vec3 kCanopyLight{0.07, 0.14, 0.04};
constexpr Vec3 kVine{0.05, 0.12, 0.03};
constexpr Vec3 kSmoothBark{0.3, 0.28, 0.24};
constexpr Vec3 kFernDark{0.06, 0.16, 0.03};
constexpr Vec3 kFernLight{0.2, 0.33, 0.08};
constexpr Vec3 kMud{0.09, 0.07, 0.05};
constexpr Vec3 kMudWet{0.05, 0.04, 0.03};
constexpr Vec3 kCoverDark{0.05, 0.13, 0.03};
constexpr Vec3 kCoverLight{0.14, 0.26, 0.07};
}  // namespace palette

int poisson(double lambda, HashStream& rng) {
    const double limit = std::exp(-lambda);
    constexpr int kMaxCount = 32;
    int k = 0;
    double p = rng.next();
    while (p > limit && k < kMaxCount) {
        p *= rng.next();
        ++k;
    }
    return k;
}

Vec3 mixColor(Vec3 a, Vec3 b, double w) {
    return lerp(a, b, std::clamp(w, 0.0, 1.0));
}

// Number of fbm octaves whose wavelength is above two pixel footprints.
int lodOctaves(double baseWavelengthM, double footprintM, int maxOctaves) {
    int octaves = 0;
    double wavelength = baseWavelengthM;
    while (octaves < maxOctaves && wavelength > 2.0 * footprintM) {
        ++octaves;
        wavelength *= 0.5;
    }
    return std::max(1, octaves);
}

void boxOfSegment(Vec3 a, Vec3 b, double r, Vec3& lo, Vec3& hi) {
    lo = {std::min(a.x, b.x) - r, std::min(a.y, b.y) - r, std::min(a.z, b.z) - r};
    hi = {std::max(a.x, b.x) + r, std::max(a.y, b.y) + r, std::max(a.z, b.z) + r};
}

// Root of f in [a, b] with f(a) > 0 >= f(b): Illinois regula falsi.
template <typename F>
double refineRoot(const F& f, double a, double fa, double b, double fb) {
    constexpr int kRefineIterations = 12;
    constexpr double kToleranceM = 1e-5;  // 10 um: far below 1/256 px of disparity
    int side = 0;
    for (int it = 0; it < kRefineIterations && (b - a) > kToleranceM; ++it) {
        const double c = (a * fb - b * fa) / (fb - fa);
        const double fc = f(c);
        if (fc > 0.0) {
            a = c;
            fa = fc;
            if (side == -1) fb *= 0.5;
            side = -1;
        } else {
            b = c;
            fb = fc;
            if (side == 1) fa *= 0.5;
            side = 1;
        }
        if (std::fabs(fc) < kToleranceM) break;
    }
    return (a * fb - b * fa) / (fb - fa);
}

}  // namespace

Primitive makeTrunk(Vec3 base, double radiusM, double lengthM, double tiltDeg, double azimuthDeg,
                    uint32_t seed) {
    Primitive p;
    p.kind = Primitive::Kind::kTrunk;
    const double tilt = tiltDeg * kDegToRad;
    const double az = azimuthDeg * kDegToRad;
    p.axis = {std::sin(tilt) * std::cos(az), std::sin(tilt) * std::sin(az), std::cos(tilt)};
    p.anchor = base - p.axis * kTrunkBuryM;
    p.radiusM = radiusM;
    p.lengthM = lengthM + kTrunkBuryM;
    // Bark angle reference points forward (+x), so the texture seam faces
    // away from a camera approaching from -x.
    p.textureU = normalize(Vec3{1, 0, 0} - p.axis * p.axis.x);
    p.textureV = cross(p.axis, p.textureU);
    p.seed = seed;
    boxOfSegment(p.anchor, p.anchor + p.axis * p.lengthM, radiusM, p.boxMin, p.boxMax);
    return p;
}

Primitive makeBlob(Primitive::Kind kind, Vec3 centre, Vec3 radii, uint32_t seed) {
    Primitive p;
    p.kind = kind;
    p.anchor = centre;
    p.radii = radii;
    p.seed = seed;
    p.boxMin = centre - radii;
    p.boxMax = centre + radii;
    return p;
}

Primitive makeLog(Vec3 a, Vec3 b, double radiusM, uint32_t seed) {
    Primitive p;
    p.kind = Primitive::Kind::kLog;
    p.anchor = a;
    p.lengthM = length(b - a);
    p.axis = (b - a) * (1.0 / p.lengthM);
    p.radiusM = radiusM;
    // Bark angle measured from "up", so moss and seams sit the same on every log.
    p.textureU = normalize(Vec3{0, 0, 1} - p.axis * p.axis.z);
    p.textureV = cross(p.axis, p.textureU);
    p.seed = seed;
    boxOfSegment(a, b, radiusM, p.boxMin, p.boxMax);
    return p;
}

Primitive makeBox(Vec3 centre, Vec3 half, double yawDeg, uint32_t seed) {
    Primitive p;
    p.kind = Primitive::Kind::kBox;
    p.anchor = centre;
    p.radii = half;
    const double yaw = yawDeg * kDegToRad;
    p.textureU = {std::cos(yaw), std::sin(yaw), 0.0};
    p.textureV = {-std::sin(yaw), std::cos(yaw), 0.0};
    p.seed = seed;
    const Vec3 extent{std::fabs(p.textureU.x) * half.x + std::fabs(p.textureV.x) * half.y,
                      std::fabs(p.textureU.y) * half.x + std::fabs(p.textureV.y) * half.y, half.z};
    p.boxMin = centre - extent;
    p.boxMax = centre + extent;
    return p;
}

namespace {

// Capped cylinder (a log): the side, then the two end discs.
bool intersectLog(const Primitive& prim, Vec3 origin, Vec3 dir, double tMin, double tMax,
                  double& t) {
    const Vec3 w = origin - prim.anchor;
    const double wa = dot(w, prim.axis);
    const double da = dot(dir, prim.axis);
    const Vec3 wp = w - prim.axis * wa;
    const Vec3 dp = dir - prim.axis * da;
    const double a = dot(dp, dp);
    const double b = dot(wp, dp);
    const double r2 = prim.radiusM * prim.radiusM;
    const double c = dot(wp, wp) - r2;
    double best = tMax;
    bool found = false;
    if (c >= 0.0 && a > 1e-12) {
        const double disc = b * b - a * c;
        if (disc >= 0.0) {
            const double hit = (-b - std::sqrt(disc)) / a;
            const double s = wa + hit * da;
            if (hit > tMin && hit < best && s >= 0.0 && s <= prim.lengthM) {
                best = hit;
                found = true;
            }
        }
    }
    if (std::fabs(da) > 1e-12) {
        for (const double cap : {0.0, prim.lengthM}) {
            const double hit = (cap - wa) / da;
            if (hit <= tMin || hit >= best) continue;
            const Vec3 q = wp + dp * hit;
            if (dot(q, q) <= r2) {
                best = hit;
                found = true;
            }
        }
    }
    if (found) t = best;
    return found;
}

// Box yawed about z: slab test in its own frame.
bool intersectBox(const Primitive& prim, Vec3 origin, Vec3 dir, double tMin, double tMax,
                  double& t) {
    const Vec3 w = origin - prim.anchor;
    const double o[3] = {dot(w, prim.textureU), dot(w, prim.textureV), w.z};
    const double d[3] = {dot(dir, prim.textureU), dot(dir, prim.textureV), dir.z};
    const double h[3] = {prim.radii.x, prim.radii.y, prim.radii.z};
    double enter = -1e30;
    double exit = 1e30;
    for (int i = 0; i < 3; ++i) {
        if (std::fabs(d[i]) < 1e-12) {
            if (std::fabs(o[i]) > h[i]) return false;
            continue;
        }
        double t0 = (-h[i] - o[i]) / d[i];
        double t1 = (h[i] - o[i]) / d[i];
        if (t0 > t1) std::swap(t0, t1);
        enter = std::max(enter, t0);
        exit = std::min(exit, t1);
    }
    if (enter > exit || enter <= tMin || enter >= tMax) return false;
    t = enter;
    return true;
}

}  // namespace

bool intersectPrimitive(const Primitive& prim, Vec3 origin, Vec3 dir, double tMin, double tMax,
                        double& t) {
    if (prim.kind == Primitive::Kind::kLog) return intersectLog(prim, origin, dir, tMin, tMax, t);
    if (prim.kind == Primitive::Kind::kBox) return intersectBox(prim, origin, dir, tMin, tMax, t);
    if (prim.kind == Primitive::Kind::kTrunk) {
        const Vec3 w = origin - prim.anchor;
        const double wa = dot(w, prim.axis);
        const double da = dot(dir, prim.axis);
        const Vec3 wp = w - prim.axis * wa;
        const Vec3 dp = dir - prim.axis * da;
        const double a = dot(dp, dp);
        const double b = dot(wp, dp);
        const double c = dot(wp, wp) - prim.radiusM * prim.radiusM;
        if (c < 0.0 || a < 1e-12) return false;  // inside, or parallel to the axis
        const double disc = b * b - a * c;
        if (disc < 0.0) return false;
        const double hit = (-b - std::sqrt(disc)) / a;
        if (hit <= tMin || hit >= tMax) return false;
        const double s = wa + hit * da;
        if (s < 0.0 || s > prim.lengthM) return false;
        t = hit;
        return true;
    }
    const Vec3 inv{1.0 / prim.radii.x, 1.0 / prim.radii.y, 1.0 / prim.radii.z};
    const Vec3 o = mul(origin - prim.anchor, inv);
    const Vec3 d = mul(dir, inv);
    const double a = dot(d, d);
    const double b = dot(o, d);
    const double c = dot(o, o) - 1.0;
    if (c < 0.0) return false;
    const double disc = b * b - a * c;
    if (disc < 0.0) return false;
    const double hit = (-b - std::sqrt(disc)) / a;
    if (hit <= tMin || hit >= tMax) return false;
    t = hit;
    return true;
}

Vec3 primitiveNormal(const Primitive& prim, Vec3 point) {
    const Vec3 w = point - prim.anchor;
    if (prim.kind == Primitive::Kind::kLog) {
        constexpr double kCapToleranceM = 1e-6;
        const double s = dot(w, prim.axis);
        if (s < kCapToleranceM) return prim.axis * -1.0;
        if (s > prim.lengthM - kCapToleranceM) return prim.axis;
        return normalize(w - prim.axis * s);
    }
    if (prim.kind == Primitive::Kind::kBox) {
        const double l[3] = {dot(w, prim.textureU) / prim.radii.x,
                             dot(w, prim.textureV) / prim.radii.y, w.z / prim.radii.z};
        const Vec3 axes[3] = {prim.textureU, prim.textureV, {0, 0, 1}};
        int k = 0;
        for (int i = 1; i < 3; ++i) k = std::fabs(l[i]) > std::fabs(l[k]) ? i : k;
        return l[k] < 0.0 ? axes[k] * -1.0 : axes[k];
    }
    if (prim.kind == Primitive::Kind::kTrunk) return normalize(w - prim.axis * dot(w, prim.axis));
    const Vec3 r2{prim.radii.x * prim.radii.x, prim.radii.y * prim.radii.y,
                  prim.radii.z * prim.radii.z};
    return normalize(Vec3{w.x / r2.x, w.y / r2.y, w.z / r2.z});
}

World::World(const ScenePreset& preset, uint32_t seed) : preset_(preset), seed_(hash32(seed)) {
    switch (preset_.ground) {
        case GroundKind::kFlat:
        case GroundKind::kBumpy:
            break;
        case GroundKind::kSloped:
            slopeBefore_ = slopeAfter_ = preset_.slopeAlong;
            lateral_ = preset_.slopeLateral;
            break;
        case GroundKind::kDownhill: {
            constexpr double kCrestJitterM = 1.5;
            HashStream rng(hashCombine(seed_, kTagCrest));
            crestX_ = preset_.crestDistanceM + rng.range(-kCrestJitterM, kCrestJitterM);
            slopeAfter_ = preset_.downhillSlope;
            break;
        }
    }
    const double el = preset_.sunElevationDeg * kDegToRad;
    const double az = preset_.sunAzimuthDeg * kDegToRad;
    sunDir_ = {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
    // fbm of 3 octaves is roughly normal around 0.5 with sd ~0.1.
    constexpr double kGapSpread = 0.32;
    gapThreshold_ = 0.5 + (0.5 - preset_.canopyGapFraction) * kGapSpread;
    waterLevel_ = kWaterLevelM;
    buildFeatures();
    double maxDepth = 0.0;
    for (const auto& p : ponds_) maxDepth = std::max(maxDepth, p.depthM);
    for (const auto& s : streams_) maxDepth = std::max(maxDepth, s.depthM);
    double maxCut = 0.0;
    for (const NegativeObstacle& n : preset_.negativeObstacles) maxCut += n.depthM;
    reliefMin_ = -preset_.bumpAmplitudeM - maxDepth - maxCut;
    reliefMax_ = preset_.bumpAmplitudeM;
}

void World::buildFeatures() {
    if (preset_.water == WaterKind::kStanding) {
        for (int k = 0; k < kMaxSlots; ++k) {
            HashStream rng(hash2(seed_, kTagPond, k));
            Pond p;
            p.cx = kPondStartM + k * kPondSpacingM + rng.range(-0.5, 0.5);
            p.cy = rng.range(-0.6, 0.6);
            p.rx = rng.range(1.6, 2.4);
            p.ry = rng.range(1.6, 3.0);
            p.depthM = rng.range(0.2, 0.35);
            p.levelZ = kWaterLevelM;
            p.seed = hash2(seed_, kTagShore, k);
            ponds_.push_back(p);
        }
    } else if (preset_.water == WaterKind::kRunning) {
        for (int k = 0; k < kMaxSlots; ++k) {
            HashStream rng(hash2(seed_, kTagStream, k));
            StreamChannel s;
            s.x0 = kStreamStartM + k * kStreamSpacingM + rng.range(-0.5, 0.5);
            s.meanderAmpM = rng.range(0.3, 1.0);
            s.meanderPeriodM = rng.range(4.0, 8.0);
            s.phase = rng.range(0.0, 2.0 * std::numbers::pi);
            s.halfWidthM = rng.range(1.0, 1.5);
            s.depthM = rng.range(0.2, 0.3);
            s.levelZ = kWaterLevelM;
            s.flowSign = rng.next() < 0.5 ? -1.0 : 1.0;
            s.seed = hash2(seed_, kTagShore, k);
            streams_.push_back(s);
        }
    }
}

double World::baseHeight(double x, double y) const {
    const double slope = x < crestX_ ? slopeBefore_ : slopeAfter_;
    return lateral_ * y + slope * (x - crestX_);
}

double World::baseSlopeAlong(double x) const {
    return x < crestX_ ? slopeBefore_ : slopeAfter_;
}

double World::depression(double x, double y) const {
    // Ponds reach at most ~3.4 m from their centre and are 9 m apart; stream
    // beds at most ~3.1 m from their mean line and 14 m apart. So only the
    // nearest slot of each can contain (x, y).
    constexpr double kShoreNoise = 0.3;
    constexpr double kShoreScale = 0.8;
    constexpr double kBound = 1.4;
    auto wobble = [&](uint32_t seed) {
        return 1.0 + kShoreNoise * (valueNoise(seed, x * kShoreScale, y * kShoreScale) - 0.5);
    };
    double depth = 0.0;
    if (!ponds_.empty()) {
        const int k = static_cast<int>(std::lround((x - kPondStartM) / kPondSpacingM));
        if (k >= 0 && k < kMaxSlots) {
            const Pond& p = ponds_[static_cast<size_t>(k)];
            const double nx = (x - p.cx) / p.rx;
            const double ny = (y - p.cy) / p.ry;
            if (std::fabs(nx) < kBound && std::fabs(ny) < kBound) {
                const double rho = std::sqrt(nx * nx + ny * ny) * wobble(p.seed);
                depth += p.depthM * (1.0 - smoothStep(0.55, 1.0, rho));
            }
        }
    }
    if (!streams_.empty()) {
        const int k = static_cast<int>(std::lround((x - kStreamStartM) / kStreamSpacingM));
        if (k >= 0 && k < kMaxSlots) {
            const StreamChannel& s = streams_[static_cast<size_t>(k)];
            if (std::fabs(x - s.x0) < s.meanderAmpM + kBound * s.halfWidthM) {
                const double phase = y / s.meanderPeriodM * 2.0 * std::numbers::pi + s.phase;
                const double dist =
                    std::fabs(x - (s.x0 + s.meanderAmpM * std::sin(phase))) / s.halfWidthM;
                if (dist < kBound) {
                    depth += s.depthM * (1.0 - smoothStep(0.6, 1.0, dist * wobble(s.seed)));
                }
            }
        }
    }
    return depth;
}

double World::relief(double x, double y) const {
    double r = 0.0;
    if (preset_.bumpAmplitudeM > 0.0) {
        const double inv = 1.0 / preset_.bumpWavelengthM;
        r = preset_.bumpAmplitudeM *
            (2.0 * fbm(hashCombine(seed_, kTagBumps), x * inv, y * inv, 2) - 1.0);
    }
    if (hasWater()) r -= depression(x, y);
    if (hasNegatives()) r -= negativeDepth(x, y);
    return r;
}

double World::negativeDepth(double x, double y) const {
    double depth = 0.0;
    for (const NegativeObstacle& n : preset_.negativeObstacles) {
        const double yaw = n.yawDeg * kDegToRad;
        const double dx = x - n.xM;
        const double dy = y - n.yM;
        const double u = dx * std::cos(yaw) + dy * std::sin(yaw);   // across
        const double v = -dx * std::sin(yaw) + dy * std::cos(yaw);  // along
        const double hw = 0.5 * n.widthM;
        const double hl = 0.5 * n.lengthM;
        if (std::fabs(u) >= hw || std::fabs(v) >= hl) continue;
        const double ends = 1.0 - smoothStep(hl - n.wallM, hl, std::fabs(v));
        double across = 0.0;
        if (n.kind == NegativeObstacle::Kind::kDitch) {
            across = 1.0 - smoothStep(hw - n.wallM, hw, std::fabs(u));
        } else {  // steep near edge, flat lower ground, gentle ramp back up
            across = smoothStep(-hw, -hw + n.wallM, u) * (1.0 - smoothStep(hw - n.rampM, hw, u));
        }
        depth += n.depthM * across * ends;
    }
    return depth;
}

Vec3 World::groundNormal(double x, double y) const {
    return groundNormal(x, y, groundHeight(x, y));
}

Vec3 World::groundNormal(double x, double y, double heightM) const {
    const double h = heightM;
    const double hx = groundHeight(x + kNormalStepM, y);
    const double hy = groundHeight(x, y + kNormalStepM);
    return normalize(Vec3{-(hx - h) / kNormalStepM, -(hy - h) / kNormalStepM, 1.0});
}

void World::segmentLinear(Vec3 o, Vec3 d, bool beforeCrest, double offset, double& g0,
                          double& g1) const {
    const double slope = beforeCrest ? slopeBefore_ : slopeAfter_;
    g0 = o.z - lateral_ * o.y - slope * (o.x - crestX_) - offset;
    g1 = d.z - lateral_ * d.y - slope * d.x;
}

bool World::intersectGround(Vec3 o, Vec3 d, double tMin, double tMax, double& tHit) const {
    // Split the ray where it crosses the crest; on each piece the height
    // above the base is linear in t, so the relief slab [reliefMin_,
    // reliefMax_] bounds the search to a short interval, marched and refined.
    double cuts[3] = {tMin, tMax, tMax};
    int pieces = 1;
    if (std::fabs(d.x) > 1e-12) {
        const double tc = (crestX_ - o.x) / d.x;
        if (tc > tMin && tc < tMax) {
            cuts[1] = tc;
            cuts[2] = tMax;
            pieces = 2;
        }
    }
    for (int i = 0; i < pieces; ++i) {
        const double ta = cuts[i];
        const double tb = cuts[i + 1];
        const double mid = 0.5 * (ta + tb);
        double g0 = 0.0;
        double g1 = 0.0;
        segmentLinear(o, d, o.x + mid * d.x < crestX_, 0.0, g0, g1);
        auto f = [&](double t) { return g0 + g1 * t - relief(o.x + t * d.x, o.y + t * d.y); };
        double lo = ta;
        double hi = tb;
        if (std::fabs(g1) > 1e-12) {
            const double t1 = (reliefMax_ - g0) / g1;
            const double t2 = (reliefMin_ - g0) / g1;
            lo = std::max(ta, std::min(t1, t2));
            hi = std::min(tb, std::max(t1, t2));
        } else if (g0 > reliefMax_ || g0 < reliefMin_) {
            continue;
        }
        if (lo > hi) continue;
        if (reliefMax_ - reliefMin_ < 1e-9) {  // no relief: exact plane hit
            if (g1 >= 0.0) continue;
            tHit = (reliefMax_ - g0) / g1;
            if (tHit > ta && tHit < tb) return true;
            continue;
        }
        // March step: fine near the rig, coarser far away (bump wavelengths
        // are >= 1.3 m, their second octave >= 0.65 m).
        constexpr double kStepBaseM = 0.22;
        constexpr double kStepPerM = 0.015;
        double tPrev = lo;
        double fPrev = f(lo);
        if (fPrev <= 0.0) {
            if (lo > tMin) {
                tHit = lo;
                return true;
            }
            continue;
        }
        while (tPrev < hi) {
            const double tNext = std::min(hi, tPrev + kStepBaseM + kStepPerM * tPrev);
            const double fNext = f(tNext);
            if (fNext <= 0.0) {
                tHit = refineRoot(f, tPrev, fPrev, tNext, fNext);
                return true;
            }
            tPrev = tNext;
            fPrev = fNext;
        }
    }
    return false;
}

bool World::inWaterArea(double x, double y, double marginM) const {
    for (const auto& p : ponds_) {
        if (std::fabs(x - p.cx) > p.rx + marginM + 1.0) continue;
        const double nx = (x - p.cx) / (p.rx + marginM);
        const double ny = (y - p.cy) / (p.ry + marginM);
        if (nx * nx + ny * ny < 1.0) return true;
    }
    for (const auto& s : streams_) {
        if (std::fabs(x - s.x0) > s.halfWidthM + s.meanderAmpM + marginM + 1.0) continue;
        const double xc =
            s.x0 +
            s.meanderAmpM * std::sin(y / s.meanderPeriodM * 2.0 * std::numbers::pi + s.phase);
        if (std::fabs(x - xc) < s.halfWidthM + marginM) return true;
    }
    return false;
}

bool World::intersectWater(Vec3 o, Vec3 d, double tMin, double tMax, double& t,
                           bool& running) const {
    if (!hasWater() || d.z >= 0.0 || o.z <= waterLevel_) return false;
    const double hit = (waterLevel_ - o.z) / d.z;
    if (hit <= tMin || hit >= tMax) return false;
    const double x = o.x + hit * d.x;
    const double y = o.y + hit * d.y;
    if (groundHeight(x, y) >= waterLevel_) return false;
    t = hit;
    running = !streams_.empty();
    return true;
}

Vec3 World::runningWaterNormal(Vec3 p, double timeS) const {
    // Ripples drift downstream (along y, sign per world); slopes in m/m.
    constexpr int kWaves = 4;
    constexpr double kWavelengthM[kWaves] = {0.55, 0.31, 0.19, 0.12};
    constexpr double kSlope[kWaves] = {0.06, 0.05, 0.04, 0.03};
    constexpr double kAngleRad[kWaves] = {0.15, -0.5, 0.9, -1.2};
    constexpr double kFlowMps = 0.6;
    const double flow = streams_.empty() ? 1.0 : streams_.front().flowSign;
    double gx = 0.0;
    double gy = 0.0;
    for (int i = 0; i < kWaves; ++i) {
        const double k = 2.0 * std::numbers::pi / kWavelengthM[i];
        const double kx = k * std::sin(kAngleRad[i]);
        const double ky = k * std::cos(kAngleRad[i]) * flow;
        const double phase = kx * p.x + ky * (p.y - flow * kFlowMps * timeS) + i * 1.7;
        const double c = std::cos(phase) * kSlope[i];
        gx += c * std::sin(kAngleRad[i]);
        gy += c * std::cos(kAngleRad[i]);
    }
    const double turbulence = 0.04 * (valueNoise(hashCombine(seed_, kTagRipple), p.x * 4.0,
                                                 (p.y - flow * kFlowMps * timeS) * 4.0) -
                                      0.5);
    return normalize(Vec3{-gx - turbulence, -gy + turbulence, 1.0});
}

double World::canopyCrossing(Vec3 o, Vec3 d, double tMax) const {
    if (d.z <= 0.0) return -1.0;
    double g0 = 0.0;
    double g1 = 0.0;
    // Piece the ray starts on first, then the other side of the crest.
    for (const bool before : {o.x < crestX_, !(o.x < crestX_)}) {
        segmentLinear(o, d, before, preset_.canopyHeightM, g0, g1);
        if (g1 <= 1e-12) continue;
        const double t = -g0 / g1;
        if (t <= 0.0 || t > tMax) continue;
        if ((o.x + t * d.x < crestX_) == before) return t;
    }
    return -1.0;
}

double World::canopyGap(double x, double y) const {
    constexpr double kGapScaleM = 4.0;
    constexpr double kGapSoftness = 0.03;
    const double n = fbm(hashCombine(seed_, kTagCanopy), x / kGapScaleM, y / kGapScaleM, 2);
    return smoothStep(gapThreshold_ - kGapSoftness, gapThreshold_ + kGapSoftness, n);
}

double World::sunVisibility(Vec3 p) const {
    if (sunDir_.z <= 1e-3) return 0.0;
    const double rise = baseHeight(p.x, p.y) + preset_.canopyHeightM - p.z;
    const double s = std::max(0.0, rise) / sunDir_.z;
    return canopyGap(p.x + sunDir_.x * s, p.y + sunDir_.y * s);
}

void World::addLaneTrunk(int slot, double xMin, double xMax, double yMin, double yMax,
                         std::vector<Primitive>& out) const {
    HashStream rng(hash2(seed_, kTagLane, slot));
    double x = kLaneStartM + slot * kLaneSpacingM + rng.range(-0.5, 0.5);
    const double side = rng.next() < 0.5 ? -1.0 : 1.0;
    double y = side * rng.range(0.8, 1.6);
    const double r = rng.range(0.14, 0.32);
    const double tilt = rng.range(0.0, std::min(preset_.maxTrunkTiltDeg, 8.0));
    const double az = rng.range(0.0, 360.0);
    const uint32_t texSeed = hash2(seed_, kTagBark, slot);
    // Out of the water: first to its far shore (stays near the path and in
    // view), else sideways.
    constexpr double kPushStepM = 0.3;
    constexpr int kMaxPushes = 16;
    const double margin = r + 0.2;
    const double x0 = x;
    for (int i = 0; i < kMaxPushes && inWaterArea(x, y, margin); ++i) x += kPushStepM;
    if (inWaterArea(x, y, margin)) x = x0;
    for (int i = 0; i < kMaxPushes && inWaterArea(x, y, margin); ++i) y += side * kPushStepM;
    if (inWaterArea(x, y, margin)) return;
    if (x < xMin || x >= xMax || y < yMin || y >= yMax) return;
    out.push_back(
        makeTrunk({x, y, groundHeight(x, y)}, r, preset_.canopyHeightM + 1.0, tilt, az, texSeed));
}

void World::addCellObjects(int ix, int iy, std::vector<Primitive>& out) const {
    const double x0 = ix * kCellM;
    const double y0 = iy * kCellM;
    auto nearStart = [](double x, double y) { return x > -3.0 && x < 2.5 && std::fabs(y) < 2.0; };
    {
        HashStream rng(hash2(hashCombine(seed_, kTagCellTrunk), ix, iy));
        const int n = poisson(preset_.trunkDensity * kCellAreaPer100M2, rng);
        for (int i = 0; i < n; ++i) {
            const double x = x0 + rng.range(0.0, kCellM);
            const double y = y0 + rng.range(0.0, kCellM);
            const double u = rng.next();
            const double r = 0.1 + 0.5 * u * u;
            const double tilt = rng.range(0.0, preset_.maxTrunkTiltDeg);
            const double az = rng.range(0.0, 360.0);
            const uint32_t texSeed = rng.nextHash();
            if (std::fabs(y) < r + kCorridorHalfWidthM || nearStart(x, y)) continue;
            if (inWaterArea(x, y, r + 0.2)) continue;
            out.push_back(makeTrunk({x, y, groundHeight(x, y)}, r, preset_.canopyHeightM + 1.0,
                                    tilt, az, texSeed));
            const size_t trunkIndex = out.size() - 1;
            if (preset_.trunkBaseBushChance > 0.0) {
                const Primitive trunk = out[trunkIndex];
                addBaseBushes(trunk, hash2(hashCombine(seed_, kTagBaseBush), ix * 64 + i, iy), out);
            }
            if (preset_.variedBark || preset_.buttressChance > 0.0) {
                addTrunkVariety(trunkIndex, hash2(hashCombine(seed_, kTagVariety), ix * 64 + i, iy),
                                out);
            }
        }
    }
    for (const bool bush : {false, true}) {
        HashStream rng(hash2(hashCombine(seed_, bush ? kTagCellBush : kTagCellRock), ix, iy));
        const double density = bush ? preset_.bushDensity : preset_.rockDensity;
        const int n = poisson(density * kCellAreaPer100M2, rng);
        for (int i = 0; i < n; ++i) {
            const double x = x0 + rng.range(0.0, kCellM);
            const double y = y0 + rng.range(0.0, kCellM);
            const Vec3 radii =
                bush ? Vec3{rng.range(0.3, 0.8), rng.range(0.3, 0.8), rng.range(0.3, 0.7)}
                     : Vec3{rng.range(0.15, 0.5), rng.range(0.15, 0.5), rng.range(0.1, 0.35)};
            const uint32_t texSeed = rng.nextHash();
            if (nearStart(x, y) || inWaterArea(x, y, std::max(radii.x, radii.y))) continue;
            const double sink = bush ? 0.45 : 0.35;  // fraction of the height below ground
            const Vec3 c{x, y, groundHeight(x, y) + radii.z * (1.0 - 2.0 * sink)};
            out.push_back(makeBlob(bush ? Primitive::Kind::kBush : Primitive::Kind::kRock, c, radii,
                                   texSeed));
            out.back().groundLabel =
                preset_.stepRuleLabels && 2.0 * radii.z * (1.0 - sink) <= kTraversableStepM;
        }
    }
    addUndergrowth(ix, iy, out);
}

bool World::freeForObject(double x, double y, double radiusM, double topM) const {
    constexpr double kCameraClearanceM = 0.25;  // nothing reaches this close below the camera
    constexpr double kRigHalfWidthM = 0.6;
    auto nearStart = [](double px, double py) {
        return px > -3.0 && px < 2.5 && std::fabs(py) < 2.0;
    };
    if (nearStart(x, y) || inWaterArea(x, y, radiusM)) return false;
    if (hasNegatives()) {
        for (const double dx : {-radiusM, 0.0, radiusM}) {
            for (const double dy : {-radiusM, 0.0, radiusM}) {
                if (negativeDepth(x + dx, y + dy) > 0.0) return false;
            }
        }
    }
    const double mount = preset_.drawnMount ? preset_.mountHeightM : 1.3;
    const bool tall = topM > mount - kCameraClearanceM;
    return !(tall && std::fabs(y) < radiusM + kRigHalfWidthM);
}

// A rock of visible height h: rounded (ellipsoid, 30 % sunk) or angular (a
// yawed box sunk by 15 % of h plus what the slope needs), grey or mossy.
void World::addRock(Vec3 at, double h, uint32_t hash, std::vector<Primitive>& out) const {
    HashStream rng(hash);
    const double wide = h * rng.range(0.5, 1.1);
    const double deep = h * rng.range(0.5, 1.1);
    const bool angular = rng.next() < 0.5;
    const uint8_t style = rng.next() < 0.45 ? Primitive::kMossy : Primitive::kPlain;
    const double yaw = rng.range(0.0, 180.0);
    if (!freeForObject(at.x, at.y, std::max(wide, deep), at.z + h)) return;
    if (angular) {
        const double sinkM = 0.15 * h + 0.25 * std::max(wide, deep) + preset_.bumpAmplitudeM;
        const Vec3 half{wide, deep, 0.5 * (h + sinkM)};
        out.push_back(makeBox({at.x, at.y, at.z + h - half.z}, half, yaw, rng.nextHash()));
    } else {
        constexpr double kSink = 0.3;
        const double rz = h / (2.0 - 2.0 * kSink);
        out.push_back(makeBlob(Primitive::Kind::kRock,
                               {at.x, at.y, at.z + rz * (1.0 - 2.0 * kSink)}, {wide, deep, rz},
                               rng.nextHash()));
    }
    out.back().style = style;
    out.back().groundLabel = h <= kTraversableStepM;
}

// A bush (round) or fern (wide, flat, bright fronds) of visible height h.
void World::addBush(Vec3 at, double h, uint32_t hash, std::vector<Primitive>& out) const {
    HashStream rng(hash);
    constexpr double kSink = 0.3;
    const bool fern = rng.next() < 0.4;
    const double spread = fern ? rng.range(0.8, 1.3) : rng.range(0.4, 0.8);
    const Vec3 radii{h * spread, h * spread * rng.range(0.8, 1.2), h / (2.0 - 2.0 * kSink)};
    if (!freeForObject(at.x, at.y, std::max(radii.x, radii.y), at.z + h)) return;
    out.push_back(makeBlob(Primitive::Kind::kBush,
                           {at.x, at.y, at.z + radii.z * (1.0 - 2.0 * kSink)}, radii,
                           rng.nextHash()));
    out.back().style = fern ? Primitive::kFern : Primitive::kPlain;
}

// Bark kind, and 3-5 buttress roots: cylinders from the trunk at 0.4-1.1 m
// height slanting out and down into the ground at 50-70 deg from vertical.
void World::addTrunkVariety(size_t index, uint32_t hash, std::vector<Primitive>& out) const {
    HashStream rng(hash);
    if (preset_.variedBark) {
        const double kind = rng.next();
        out[index].style = kind < 0.35   ? Primitive::kPlain
                           : kind < 0.55 ? Primitive::kSmooth
                           : kind < 0.8  ? Primitive::kMossy
                                         : Primitive::kVine;
    }
    const Primitive trunk = out[index];
    constexpr double kMinButtressRadiusM = 0.15;
    if (trunk.radiusM < kMinButtressRadiusM || rng.next() >= preset_.buttressChance) return;
    const Vec3 base = trunk.anchor + trunk.axis * kTrunkBuryM;
    const int n = 3 + static_cast<int>(rng.next() * 3.0);
    const double phase = rng.range(0.0, 360.0);
    for (int k = 0; k < n; ++k) {
        const double az = phase + 360.0 * k / n + rng.range(-20.0, 20.0);
        const double slant = rng.range(50.0, 70.0);
        const double top = rng.range(0.4, 1.1) * (trunk.radiusM / 0.3);
        const double reach = top * std::tan(slant * kDegToRad);
        const double x = base.x + reach * std::cos(az * kDegToRad);
        const double y = base.y + reach * std::sin(az * kDegToRad);
        const double radius = trunk.radiusM * rng.range(0.25, 0.4);
        Primitive root =
            makeTrunk({x, y, groundHeight(x, y)}, radius, top / std::cos(slant * kDegToRad), slant,
                      az + 180.0, trunk.seed);
        root.root = true;
        root.style = trunk.style;
        out.push_back(root);
    }
}

// 1-3 bushes or ferns hugging a trunk's base, on any side (also in front).
void World::addBaseBushes(const Primitive& trunk, uint32_t hash,
                          std::vector<Primitive>& out) const {
    HashStream rng(hash);
    if (rng.next() >= preset_.trunkBaseBushChance) return;
    const int n = 1 + static_cast<int>(rng.next() * 3.0);
    const Vec3 base = trunk.anchor + trunk.axis * kTrunkBuryM;
    for (int k = 0; k < n; ++k) {
        const double angle = rng.range(0.0, 2.0 * std::numbers::pi);
        const double h = rng.range(0.3, 1.2);
        const double dist = trunk.radiusM + rng.range(0.0, 0.4);
        const double x = base.x + dist * std::cos(angle);
        const double y = base.y + dist * std::sin(angle);
        addBush({x, y, groundHeight(x, y)}, h, rng.nextHash(), out);
    }
}

// A fallen log: a capped cylinder lying on the ground (sunk by a fifth of
// its radius at both ends) or with one end propped on a rock.
void World::addLog(double x, double y, uint32_t hash, std::vector<Primitive>& out) const {
    HashStream rng(hash);
    const double lengthM = rng.range(1.5, 7.0);
    const double radius = 0.5 * rng.range(0.15, 0.6);
    const double yaw = rng.range(0.0, std::numbers::pi);
    const bool propped = rng.next() < preset_.proppedLogShare;
    const double lift = propped ? rng.range(0.2, 0.5) : 0.0;
    const Vec3 dir{std::cos(yaw), std::sin(yaw), 0.0};
    const double ax = x - 0.5 * lengthM * dir.x;
    const double ay = y - 0.5 * lengthM * dir.y;
    const double bx = x + 0.5 * lengthM * dir.x;
    const double by = y + 0.5 * lengthM * dir.y;
    const double sunk = 0.8 * radius;
    const Vec3 a{ax, ay, groundHeight(ax, ay) + sunk};
    const Vec3 b{bx, by, groundHeight(bx, by) + sunk + lift};
    // The whole log must be clear of water, the start and the camera.
    for (const double w : {0.0, 0.5, 1.0}) {
        const Vec3 q = lerp(a, b, w);
        if (!freeForObject(q.x, q.y, radius, q.z + radius)) return;
    }
    const uint32_t texSeed = rng.nextHash();
    out.push_back(makeLog(a, b, radius, texSeed));
    out.back().style = rng.next() < 0.5 ? Primitive::kMossy : Primitive::kPlain;
    if (propped) {  // the support under the raised end, its top at the log's underside
        const double support = groundHeight(bx, by);
        addRock({bx, by, support}, b.z - radius - support + 0.05, rng.nextHash(), out);
    }
}

void World::addUndergrowth(int ix, int iy, std::vector<Primitive>& out) const {
    const double x0 = ix * kCellM;
    const double y0 = iy * kCellM;
    HashStream rng(hash2(hashCombine(seed_, kTagUndergrowth), ix, iy));
    const int clumps = poisson(preset_.bushClumpDensity * kCellAreaPer100M2, rng);
    for (int i = 0; i < clumps; ++i) {
        const double cx = x0 + rng.range(0.0, kCellM);
        const double cy = y0 + rng.range(0.0, kCellM);
        const int n = 2 + static_cast<int>(rng.next() * 4.0);
        for (int k = 0; k < n; ++k) {
            const double x = cx + rng.range(-1.2, 1.2);
            const double y = cy + rng.range(-1.2, 1.2);
            addBush({x, y, groundHeight(x, y)}, rng.range(0.3, 1.5), rng.nextHash(), out);
        }
    }
    const int rocks = poisson(preset_.bigRockDensity * kCellAreaPer100M2, rng);
    for (int i = 0; i < rocks; ++i) {
        const double x = x0 + rng.range(0.0, kCellM);
        const double y = y0 + rng.range(0.0, kCellM);
        const double u = rng.next();
        addRock({x, y, groundHeight(x, y)}, 0.1 + 1.1 * u * u, rng.nextHash(), out);
    }
    const int fields = poisson(preset_.rockFieldDensity * kCellAreaPer100M2, rng);
    for (int i = 0; i < fields; ++i) {
        const double cx = x0 + rng.range(0.0, kCellM);
        const double cy = y0 + rng.range(0.0, kCellM);
        const double radius = rng.range(1.5, 4.0);
        const int n = 5 + static_cast<int>(rng.next() * 11.0);
        for (int k = 0; k < n; ++k) {
            const double x = cx + rng.range(-radius, radius);
            const double y = cy + rng.range(-radius, radius);
            addRock({x, y, groundHeight(x, y)}, rng.range(0.1, 0.45), rng.nextHash(), out);
        }
    }
    HashStream saplings(hash2(hashCombine(seed_, kTagSapling), ix, iy));
    const int young = poisson(preset_.saplingDensity * kCellAreaPer100M2, saplings);
    for (int i = 0; i < young; ++i) {
        const double x = x0 + saplings.range(0.0, kCellM);
        const double y = y0 + saplings.range(0.0, kCellM);
        const double radius = 0.5 * saplings.range(0.03, 0.08);
        const double heightM = saplings.range(2.0, 6.0);
        const double tilt = saplings.range(0.0, 10.0);
        const double az = saplings.range(0.0, 360.0);
        const uint32_t texSeed = saplings.nextHash();
        if (std::fabs(y) < radius + kCorridorHalfWidthM || !freeForObject(x, y, radius, 0.0)) {
            continue;
        }
        out.push_back(makeTrunk({x, y, groundHeight(x, y)}, radius, heightM, tilt, az, texSeed));
        out.back().style = Primitive::kSmooth;
    }
    HashStream logs(hash2(hashCombine(seed_, kTagLog), ix, iy));
    const int n = poisson(preset_.logDensity * kCellAreaPer100M2, logs);
    for (int i = 0; i < n; ++i) {
        const double x = x0 + logs.range(0.0, kCellM);
        const double y = y0 + logs.range(0.0, kCellM);
        addLog(x, y, logs.nextHash(), out);
    }
}

void World::gatherPrimitives(double xMin, double xMax, double yMin, double yMax,
                             std::vector<Primitive>& out) const {
    out.clear();
    for (const auto& placed : preset_.placedTrunks) {
        if (placed.xM < xMin || placed.xM >= xMax || placed.yM < yMin || placed.yM >= yMax)
            continue;
        out.push_back(makeTrunk({placed.xM, placed.yM, groundHeight(placed.xM, placed.yM)},
                                placed.radiusM, preset_.canopyHeightM + 1.0, placed.tiltDeg,
                                placed.tiltAzimuthDeg, hash2(seed_, kTagBark, -1)));
    }
    if (!preset_.randomObjects) return;
    if (preset_.laneTrunks) {
        const int kLo =
            std::max(0, static_cast<int>(std::floor((xMin - kLaneStartM) / kLaneSpacingM)));
        const int kHi = std::min(kMaxSlots - 1,
                                 static_cast<int>(std::ceil((xMax - kLaneStartM) / kLaneSpacingM)));
        for (int k = kLo; k <= kHi; ++k) addLaneTrunk(k, xMin, xMax, yMin, yMax, out);
    }
    const int ix0 = static_cast<int>(std::floor(xMin / kCellM));
    const int ix1 = static_cast<int>(std::floor(xMax / kCellM));
    const int iy0 = static_cast<int>(std::floor(yMin / kCellM));
    const int iy1 = static_cast<int>(std::floor(yMax / kCellM));
    for (int ix = ix0; ix <= ix1; ++ix) {
        for (int iy = iy0; iy <= iy1; ++iy) addCellObjects(ix, iy, out);
    }
}

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

TrunkTruth trunkTruth(const Primitive& p, Vec3 origin) {
    const Vec3 base = p.anchor + p.axis * kTrunkBuryM - origin;
    TrunkTruth t;
    t.xM = base.x;
    t.yM = base.y;
    t.zM = base.z;
    t.diameterM = 2.0 * p.radiusM;
    t.heightM = p.lengthM - kTrunkBuryM;
    t.tiltDeg = std::acos(std::clamp(p.axis.z, -1.0, 1.0)) * kRadToDeg;
    const double lean = std::hypot(p.axis.x, p.axis.y);
    t.tiltDirDeg = lean > 1e-9 ? std::atan2(p.axis.y, p.axis.x) * kRadToDeg : 0.0;
    if (t.tiltDirDeg < 0.0) t.tiltDirDeg += 360.0;
    return t;
}

// An axis-aligned ellipsoid sunk into the ground at height groundZ: its
// base is where it leaves the ground; the footprint is its widest section
// above that level.
ObstacleTruth blobTruth(const Primitive& p, double groundZ, Vec3 origin) {
    ObstacleTruth o;
    o.kind = p.kind == Primitive::Kind::kRock ? "rock"
             : p.style == Primitive::kFern    ? "fern"
                                              : "bush";
    const double below = (groundZ - p.anchor.z) / p.radii.z;  // > 0: centre under ground
    const double widest = below > 0.0 ? std::sqrt(std::max(0.0, 1.0 - below * below)) : 1.0;
    o.xM = p.anchor.x - origin.x;
    o.yM = p.anchor.y - origin.y;
    o.zM = groundZ - origin.z;
    o.sizeXM = 2.0 * p.radii.x * widest;
    o.sizeYM = 2.0 * p.radii.y * widest;
    o.sizeZM = p.anchor.z + p.radii.z - groundZ;
    return o;
}

// A log: base centre on the ground under its midpoint, x along its axis.
ObstacleTruth logTruth(const Primitive& p, const World& world, Vec3 origin) {
    const Vec3 mid = p.anchor + p.axis * (0.5 * p.lengthM);
    const double groundZ = world.groundHeight(mid.x, mid.y);
    ObstacleTruth o;
    o.kind = "log";
    o.xM = mid.x - origin.x;
    o.yM = mid.y - origin.y;
    o.zM = groundZ - origin.z;
    o.sizeXM = p.lengthM * std::hypot(p.axis.x, p.axis.y) + 2.0 * p.radiusM * std::fabs(p.axis.z);
    o.sizeYM = 2.0 * p.radiusM;
    o.sizeZM = mid.z + p.radiusM - groundZ;
    o.yawDeg = std::atan2(p.axis.y, p.axis.x) * kRadToDeg;
    return o;
}

// An angular rock (box): base centre where its axis leaves the ground.
ObstacleTruth boxTruth(const Primitive& p, double groundZ, Vec3 origin) {
    ObstacleTruth o;
    o.kind = "rock";
    o.xM = p.anchor.x - origin.x;
    o.yM = p.anchor.y - origin.y;
    o.zM = groundZ - origin.z;
    o.sizeXM = 2.0 * p.radii.x;
    o.sizeYM = 2.0 * p.radii.y;
    o.sizeZM = p.anchor.z + p.radii.z - groundZ;
    o.yawDeg = std::atan2(p.textureU.y, p.textureU.x) * kRadToDeg;
    return o;
}

}  // namespace

void World::truthObjects(double xMin, double xMax, double yMin, double yMax, Vec3 origin,
                         std::vector<TrunkTruth>& trunks,
                         std::vector<ObstacleTruth>& obstacles) const {
    std::vector<Primitive> prims;
    gatherPrimitives(xMin, xMax, yMin, yMax, prims);
    for (const Primitive& p : prims) {
        if (p.anchor.x < xMin || p.anchor.x >= xMax || p.anchor.y < yMin || p.anchor.y >= yMax) {
            continue;
        }
        switch (p.kind) {
            case Primitive::Kind::kTrunk:
                if (!p.root) trunks.push_back(trunkTruth(p, origin));
                break;
            case Primitive::Kind::kRock:
            case Primitive::Kind::kBush:
                obstacles.push_back(blobTruth(p, groundHeight(p.anchor.x, p.anchor.y), origin));
                break;
            case Primitive::Kind::kLog:
                obstacles.push_back(logTruth(p, *this, origin));
                break;
            case Primitive::Kind::kBox:
                obstacles.push_back(boxTruth(p, groundHeight(p.anchor.x, p.anchor.y), origin));
                break;
        }
    }
}

void World::negativeTruth(Vec3 origin, std::vector<ObstacleTruth>& obstacles) const {
    for (const NegativeObstacle& n : preset_.negativeObstacles) {
        ObstacleTruth o;
        o.kind = toString(n.kind);
        double bx = n.xM;
        double by = n.yM;
        if (n.kind == NegativeObstacle::Kind::kDropOff) {  // centre of the lower ground
            const double yaw = n.yawDeg * kDegToRad;
            const double shift = 0.5 * (n.wallM - n.rampM);
            bx += shift * std::cos(yaw);
            by += shift * std::sin(yaw);
        }
        o.xM = n.xM - origin.x;
        o.yM = n.yM - origin.y;
        o.zM = groundHeight(bx, by) - origin.z;
        o.sizeXM = n.widthM;
        o.sizeYM = n.lengthM;
        o.sizeZM = n.depthM;
        o.yawDeg = n.yawDeg;
        obstacles.push_back(o);
    }
}

void World::drawnValues(double xMin, double xMax, Vec3 origin, std::vector<DrawnValue>& out) const {
    if (preset_.ground == GroundKind::kDownhill) out.push_back({"crest_x_m", crestX_ - origin.x});
    out.push_back({"water_level_z_m", waterLevel_ - origin.z});
    int index = 0;
    for (const Pond& p : ponds_) {
        if (p.cx + p.rx < xMin || p.cx - p.rx > xMax) continue;
        const std::string key = "pond" + std::to_string(index++) + "_";
        out.push_back({key + "x_m", p.cx - origin.x});
        out.push_back({key + "y_m", p.cy - origin.y});
        out.push_back({key + "radius_x_m", p.rx});
        out.push_back({key + "radius_y_m", p.ry});
        out.push_back({key + "depth_m", p.depthM});
    }
    index = 0;
    for (const StreamChannel& s : streams_) {
        if (s.x0 + s.meanderAmpM + s.halfWidthM < xMin ||
            s.x0 - s.meanderAmpM - s.halfWidthM > xMax)
            continue;
        const std::string key = "stream" + std::to_string(index++) + "_";
        out.push_back({key + "x_m", s.x0 - origin.x});
        out.push_back({key + "half_width_m", s.halfWidthM});
        out.push_back({key + "meander_amplitude_m", s.meanderAmpM});
        out.push_back({key + "meander_period_m", s.meanderPeriodM});
        out.push_back({key + "meander_phase_rad", s.phase});
        out.push_back({key + "depth_m", s.depthM});
        out.push_back({key + "flow_sign", s.flowSign});
    }
}

Vec3 World::groundAlbedo(double x, double y, double footprintM) const {
    const Vec3 soil = palette::kSoil;
    const Vec3 darkSoil = palette::kDarkSoil;
    const Vec3 litterA = palette::kLitterA;
    const Vec3 litterB = palette::kLitterB;
    const Vec3 moss = palette::kMoss;
    const double patches = fbm(hashCombine(seed_, kTagSoil), x * 0.6, y * 0.6, 2);
    Vec3 base = mixColor(soil, litterB, smoothStep(0.42, 0.58, patches));
    const double mossy = valueNoise(hashCombine(seed_, kTagSoil + 100U), x * 0.35, y * 0.35);
    base = mixColor(base, moss, 0.6 * smoothStep(0.6, 0.72, mossy));
    // Leaves: thresholded value noise at leaf size (~6 cm) gives rounded
    // blobs of two litter tones; faded to their mean once a pixel covers
    // several leaves.
    constexpr double kLeafM = 0.06;
    const double xr = (0.866 * x - 0.5 * y) / kLeafM;
    const double yr = (0.5 * x + 0.866 * y) / (1.6 * kLeafM);  // leaves are elongated
    const double leafWeight = 1.0 - smoothStep(0.4 * kLeafM, 1.2 * kLeafM, footprintM);
    const double leafA = valueNoise(hashCombine(seed_, kTagLeaf), xr, yr);
    const double leafB = valueNoise(hashCombine(seed_, kTagLeaf + 7U), yr * 1.3 + 3.1, xr * 1.3);
    Vec3 leafColor = mixColor(darkSoil, litterA, smoothStep(0.45, 0.6, leafA));
    leafColor = mixColor(leafColor, litterB, smoothStep(0.55, 0.7, leafB));
    const Vec3 leafMean = (darkSoil + litterA + litterB) * (1.0 / 3.0);
    const double litterAmount = smoothStep(0.35, 0.6, patches);
    base = mixColor(base, mixColor(leafMean, leafColor, leafWeight), litterAmount * 0.8);
    // Fine grain: multi-octave noise down to ~2 cm, limited by footprint.
    // Fine grain (soil crumbs, twigs): octaves from 16 cm down to 1 cm,
    // limited by the pixel footprint so distant ground does not alias.
    constexpr double kGrainWavelengthM = 0.16;
    const int octaves = lodOctaves(kGrainWavelengthM, footprintM, 5);
    const double grain =
        fbm(hashCombine(seed_, kTagGrain), x / kGrainWavelengthM, y / kGrainWavelengthM, octaves);
    const Vec3 albedo = base * (0.35 + 1.3 * grain);
    if (preset_.mudFraction <= 0.0 && preset_.coverFraction <= 0.0) return albedo;
    return surfaceCover(x, y, footprintM, grain, albedo);
}

// Mud (smooth, dark, wet hollows) and low green cover (small leaves, flat:
// it stays ground) over the litter, as patches covering the preset's shares.
Vec3 World::surfaceCover(double x, double y, double footprintM, double grain, Vec3 albedo) const {
    constexpr double kPatchScale = 0.4;  // patches of a few metres
    constexpr double kEdge = 0.06;
    // fbm of 2 octaves is roughly normal around 0.5 with sd ~0.12: the
    // threshold that covers a share f sits near 0.5 + 0.12 * probit(1 - f).
    auto threshold = [](double share) { return 0.5 + 0.3 * (0.5 - share); };
    if (preset_.mudFraction > 0.0) {
        const double m = fbm(hashCombine(seed_, kTagMud), x * kPatchScale, y * kPatchScale, 2);
        const double w = smoothStep(threshold(preset_.mudFraction) - kEdge,
                                    threshold(preset_.mudFraction) + kEdge, m);
        const Vec3 mud = mixColor(palette::kMud, palette::kMudWet, smoothStep(0.6, 0.8, m)) *
                         (0.75 + 0.5 * grain);
        albedo = mixColor(albedo, mud, w);
    }
    if (preset_.coverFraction > 0.0) {
        const double c = fbm(hashCombine(seed_, kTagCover), x * kPatchScale, y * kPatchScale, 2);
        const double w = smoothStep(threshold(preset_.coverFraction) - kEdge,
                                    threshold(preset_.coverFraction) + kEdge, c);
        constexpr double kLeafletM = 0.03;
        const double leafWeight = 1.0 - smoothStep(0.4 * kLeafletM, 1.2 * kLeafletM, footprintM);
        const double leaflets =
            valueNoise(hashCombine(seed_, kTagCover + 3U), x / kLeafletM, y / (1.5 * kLeafletM));
        const Vec3 cover = mixColor(palette::kCoverDark, palette::kCoverLight,
                                    0.5 + leafWeight * (leaflets - 0.5)) *
                           (0.6 + 0.8 * grain);
        albedo = mixColor(albedo, cover, w);
    }
    return albedo;
}

Vec3 World::primitiveAlbedo(const Primitive& prim, Vec3 p, double footprintM) const {
    const Vec3 w = p - prim.anchor;
    if (prim.kind == Primitive::Kind::kTrunk || prim.kind == Primitive::Kind::kLog) {
        const double along = dot(w, prim.axis);
        const double angle = std::atan2(dot(w, prim.textureV), dot(w, prim.textureU));
        const double arc = angle * prim.radiusM;
        const double tone = unitFromHash(prim.seed);
        const Vec3 bark = mixColor(palette::kBarkDark, palette::kBarkGrey, tone);
        // Vertical bark furrows: stretched noise, plus fine grain.
        const double furrows = fbm(hashCombine(prim.seed, kTagBark), arc * 9.0, along * 1.2, 2);
        const int octaves = lodOctaves(0.1, footprintM, 3);
        const double grain =
            fbm(hashCombine(prim.seed, kTagGrain), arc * 10.0, along * 10.0, octaves);
        const double lichen =
            smoothStep(0.62, 0.7, fbm(hashCombine(prim.seed, kTagLeaf), arc * 2.0, along * 1.0, 2));
        Vec3 c = bark * (0.45 + 0.7 * furrows) * (0.7 + 0.6 * grain);
        c = mixColor(c, palette::kLichen, 0.5 * lichen);
        if (prim.style == Primitive::kPlain) return c;
        return barkStyle(prim, p, c, angle, along, furrows);
    }
    const double n = fbm(prim.seed, p.x * 6.0, (p.y + p.z) * 6.0, lodOctaves(0.16, footprintM, 4));
    if (prim.kind == Primitive::Kind::kRock || prim.kind == Primitive::Kind::kBox) {
        const Vec3 rock = mixColor(palette::kRockDark, palette::kRockLight, n);
        if (prim.style != Primitive::kMossy) return rock;
        return mossOver(prim, p, rock, n);
    }
    if (prim.style == Primitive::kFern) {
        // Fronds: fine stripes radiating from the centre, bright green.
        const double angle = std::atan2(w.y, w.x);
        const double fronds = fbm(hashCombine(prim.seed, kTagLeaf), angle * 9.0, length(w) * 20.0,
                                  lodOctaves(0.05, footprintM, 3));
        return mixColor(palette::kFernDark, palette::kFernLight, 0.3 * n + 0.7 * fronds);
    }
    const double leaves = fbm(hashCombine(prim.seed, kTagLeaf), p.x * 14.0, (p.y - p.z) * 14.0,
                              lodOctaves(0.07, footprintM, 3));
    return mixColor(palette::kBushDark, palette::kBushLight, 0.5 * n + 0.5 * leaves);
}

Vec3 World::barkStyle(const Primitive& prim, Vec3 p, Vec3 bark, double angle, double along,
                      double furrows) const {
    if (prim.kind == Primitive::Kind::kLog || prim.style == Primitive::kFern) {
        return mossOver(prim, p, bark, furrows);
    }
    switch (prim.style) {
        case Primitive::kSmooth:  // thin, pale, few furrows
            return palette::kSmoothBark * (0.8 + 0.4 * furrows);
        case Primitive::kMossy: {  // moss on one side, thickest low down
            const Vec3 n = primitiveNormal(prim, p);
            const double side = smoothStep(-0.2, 0.6, dot(n, prim.textureV));
            const double low = 1.0 - smoothStep(1.0, 4.0, along - kTrunkBuryM);
            return mixColor(bark, palette::kMoss * 1.3,
                            0.9 * smoothStep(0.35, 0.55, furrows) * std::max(side, low));
        }
        case Primitive::kVine: {  // two helical vines with leaves
            constexpr double kVinePitchM = 1.6;
            const double phase = 2.0 * angle + along * (2.0 * std::numbers::pi / kVinePitchM);
            const double vine = smoothStep(0.75, 0.9, std::cos(phase) * 0.7 + 0.3 * furrows + 0.2);
            return mixColor(bark, palette::kVine * (0.7 + 0.6 * furrows), vine);
        }
        default:
            return bark;
    }
}

Vec3 World::mossOver(const Primitive& prim, Vec3 p, Vec3 albedo, double noise) const {
    // Moss on the upper, wetter side.
    const Vec3 n = primitiveNormal(prim, p);
    const double w = smoothStep(0.0, 0.7, n.z) * smoothStep(0.3, 0.6, noise);
    return mixColor(albedo, palette::kMoss * 1.3, 0.85 * w);
}

Vec3 World::canopyAlbedo(double x, double y) const {
    const double n = fbm(hashCombine(seed_, kTagCanopy + 50U), x * 1.5, y * 1.5, 3);
    return mixColor(palette::kCanopyDark, palette::kCanopyLight, n);
}

}  // namespace canopy::sim
