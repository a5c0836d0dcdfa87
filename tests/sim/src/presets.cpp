// Built-in scenes matching the thesis test sets, config validation, Fresnel.
#include <algorithm>
#include <cmath>

#include "canopy/sim/sim_config.h"
#include "noise.h"

namespace canopy::sim {
namespace {

ScenePreset simplePreset() {
    ScenePreset p;
    p.name = "simple";
    p.ground = GroundKind::kFlat;
    p.bumpAmplitudeM = 0.015;
    p.trunkDensity = 0.6;
    p.rockDensity = 0.3;
    p.bushDensity = 0.2;
    p.canopyGapFraction = 0.45;
    p.ambientRadiance = 0.75;
    p.sunRadiance = 1.8;
    p.exposure = 2.2;
    p.jitterPitchDeg = 0.5;
    p.jitterRollDeg = 0.3;
    p.jitterHeightM = 0.01;
    return p;
}

ScenePreset moderatePreset() {
    ScenePreset p;
    p.name = "moderate";
    p.ground = GroundKind::kSloped;
    p.slopeAlong = 0.06;
    p.slopeLateral = 0.03;
    p.bumpAmplitudeM = 0.04;
    p.trunkDensity = 3.0;
    p.maxTrunkTiltDeg = 8.0;
    p.rockDensity = 1.0;
    p.bushDensity = 1.2;
    return p;
}

ScenePreset complexPreset() {
    ScenePreset p;
    p.name = "complex";
    p.ground = GroundKind::kBumpy;
    p.bumpAmplitudeM = 0.12;
    p.bumpWavelengthM = 1.3;
    p.trunkDensity = 6.0;
    p.maxTrunkTiltDeg = 20.0;
    p.rockDensity = 2.0;
    p.bushDensity = 3.0;
    p.canopyHeightM = 10.0;
    p.canopyGapFraction = 0.15;
    p.sunRadiance = 3.0;
    p.ambientRadiance = 0.45;
    p.exposure = 2.8;
    p.jitterPitchDeg = 2.0;
    p.jitterRollDeg = 1.5;
    p.jitterHeightM = 0.04;
    return p;
}

ScenePreset standingWaterPreset() {
    ScenePreset p = moderatePreset();
    p.name = "standing-water";
    p.ground = GroundKind::kFlat;
    p.bumpAmplitudeM = 0.03;
    p.water = WaterKind::kStanding;
    p.trunkDensity = 2.5;
    p.canopyGapFraction = 0.3;
    return p;
}

ScenePreset runningWaterPreset() {
    ScenePreset p = standingWaterPreset();
    p.name = "running-water";
    p.water = WaterKind::kRunning;
    return p;
}

ScenePreset backlitPreset() {
    ScenePreset p = moderatePreset();
    p.name = "backlit";
    p.ground = GroundKind::kFlat;
    p.sunElevationDeg = 6.0;
    p.sunAzimuthDeg = 4.0;
    p.sunRadiance = 3.0;
    p.canopyGapFraction = 0.4;
    p.glareStrength = 0.6;
    p.exposure = 3.2;
    return p;
}

// Stream tags of the random draw, one per group, so adding a parameter to
// one group leaves the others' draws unchanged.
enum RandomTag : uint32_t {
    kTagRandomGround = 201,
    kTagRandomObjects,
    kTagRandomWater,
    kTagRandomLight,
    kTagRandomMount,
    kTagRandomSurface,
    kTagRandomNegative,
    kTagRandomMotion,
};

// Ditches and drop-offs across the first metres of the path (dry draws).
void drawNegatives(HashStream& rng, ScenePreset& p) {
    using Kind = NegativeObstacle::Kind;
    auto ditch = [&](double xLo, double xHi) {
        NegativeObstacle n;
        n.kind = Kind::kDitch;
        n.xM = rng.range(xLo, xHi);
        n.yM = rng.range(-2.0, 2.0);
        n.yawDeg = rng.range(-30.0, 30.0);
        n.widthM = rng.range(0.5, 2.0);
        n.lengthM = rng.range(3.0, 20.0);
        n.depthM = rng.range(0.15, 1.0);
        n.wallM = std::min(0.3 * n.widthM, rng.range(0.05, 0.4));
        return n;
    };
    const double first = rng.next();
    const double second = rng.next();
    const double drop = rng.next();
    if (first < 0.5) p.negativeObstacles.push_back(ditch(3.0, 12.0));
    if (second < 0.3) p.negativeObstacles.push_back(ditch(15.0, 35.0));
    if (drop < 0.25) {
        NegativeObstacle n;
        n.kind = Kind::kDropOff;
        n.xM = rng.range(6.0, 16.0);
        n.yM = rng.range(-3.0, 3.0);
        n.yawDeg = rng.range(-30.0, 30.0);
        n.widthM = rng.range(3.0, 6.0);
        n.lengthM = rng.range(6.0, 25.0);
        n.depthM = rng.range(0.2, 1.2);
        n.wallM = rng.range(0.05, 0.3);
        n.rampM = rng.range(1.5, 2.5);
        p.negativeObstacles.push_back(n);
    }
}

void drawGround(HashStream& rng, ScenePreset& p) {
    const double kind = rng.next();
    p.bumpWavelengthM = rng.range(1.3, 2.5);
    p.bumpAmplitudeM = rng.range(0.01, 0.06);
    p.slopeAlong = rng.range(-0.2, 0.2);
    p.slopeLateral = rng.range(-0.12, 0.12);
    p.crestDistanceM = rng.range(5.0, 15.0);
    p.downhillSlope = rng.range(-0.2, -0.06);
    if (kind < 0.25) {
        p.ground = GroundKind::kFlat;
    } else if (kind < 0.6) {
        p.ground = GroundKind::kSloped;
    } else if (kind < 0.8) {
        p.ground = GroundKind::kDownhill;
    } else {
        p.ground = GroundKind::kBumpy;
        p.bumpAmplitudeM = rng.range(0.06, 0.14);
    }
}

void drawLight(HashStream& rng, ScenePreset& p) {
    const double kind = rng.next();
    p.sunElevationDeg = rng.range(35.0, 75.0);
    p.sunAzimuthDeg = rng.range(0.0, 360.0);
    p.canopyHeightM = rng.range(8.0, 16.0);
    if (kind < 0.25) {
        p.light = "overcast";
        p.canopyGapFraction = rng.range(0.3, 0.5);
        p.sunRadiance = rng.range(0.2, 0.6);
        p.ambientRadiance = rng.range(0.8, 1.1);
        p.exposure = rng.range(1.6, 2.2);
    } else if (kind < 0.6) {
        p.light = "dappled";
        p.canopyGapFraction = rng.range(0.1, 0.35);
        p.sunRadiance = rng.range(2.0, 3.2);
        p.ambientRadiance = rng.range(0.4, 0.65);
        p.exposure = rng.range(1.8, 2.8);
    } else if (kind < 0.8) {
        p.light = "backlit";
        p.sunElevationDeg = rng.range(3.0, 12.0);
        p.sunAzimuthDeg = rng.range(-15.0, 15.0);
        p.canopyGapFraction = rng.range(0.3, 0.5);
        p.sunRadiance = 3.0;
        p.glareStrength = rng.range(0.3, 0.8);
        p.exposure = rng.range(2.8, 3.6);
    } else {
        p.light = "dusk";
        p.sunElevationDeg = rng.range(2.0, 8.0);
        p.canopyGapFraction = rng.range(0.2, 0.45);
        p.sunRadiance = rng.range(0.3, 0.8);
        p.ambientRadiance = rng.range(0.12, 0.25);
        p.skyRadiance = rng.range(0.4, 0.8);
        p.exposure = rng.range(5.0, 9.0);
        p.noiseScale = rng.range(2.0, 3.5);
    }
}

void drawMount(HashStream& rng, ScenePreset& p) {
    constexpr double kHeightErrorSdM = 0.03;
    constexpr double kMaxHeightErrorM = 0.08;
    constexpr double kPitchErrorSdDeg = 1.5;
    constexpr double kMaxPitchErrorDeg = 4.0;
    p.drawnMount = true;
    p.mountHeightM = rng.range(0.8, 1.8);
    p.mountPitchDeg = rng.range(-25.0, -5.0);
    p.nominalMountHeightM = p.mountHeightM + std::clamp(kHeightErrorSdM * gaussian(rng),
                                                        -kMaxHeightErrorM, kMaxHeightErrorM);
    p.nominalMountPitchDeg = p.mountPitchDeg + std::clamp(kPitchErrorSdDeg * gaussian(rng),
                                                          -kMaxPitchErrorDeg, kMaxPitchErrorDeg);
    p.jitterPitchDeg = rng.range(0.3, 2.0);
    p.jitterRollDeg = rng.range(0.2, 1.5);
    p.jitterHeightM = rng.range(0.005, 0.04);
}

}  // namespace

ScenePreset randomPreset(uint32_t seed) {
    ScenePreset p;
    p.name = kRandomPresetName;
    const uint32_t base = hash32(seed ^ 0x7a2d0f1bU);
    HashStream ground(hashCombine(base, kTagRandomGround));
    drawGround(ground, p);
    HashStream water(hashCombine(base, kTagRandomWater));
    const double waterKind = water.next();
    if (waterKind < 0.25) {
        p.water = WaterKind::kStanding;
    } else if (waterKind < 0.5) {
        p.water = WaterKind::kRunning;
    }
    if (p.water != WaterKind::kNone) {
        // One water level per world: water needs ground near that level.
        p.ground = GroundKind::kFlat;
        p.bumpAmplitudeM = std::min(p.bumpAmplitudeM, 0.04);
    }
    HashStream objects(hashCombine(base, kTagRandomObjects));
    p.trunkDensity = objects.range(0.5, 7.0);
    p.maxTrunkTiltDeg = objects.range(5.0, 30.0);
    p.rockDensity = objects.range(0.0, 2.5);
    p.bushDensity = objects.range(0.0, 3.0);
    p.stepRuleLabels = true;
    p.bushClumpDensity = objects.range(0.0, 2.5);
    p.trunkBaseBushChance = objects.range(0.0, 0.6);
    p.bigRockDensity = objects.range(0.0, 2.0);
    p.rockFieldDensity = objects.next() < 0.4 ? objects.range(0.1, 0.6) : 0.0;
    p.logDensity = objects.range(0.0, 1.5);
    p.proppedLogShare = objects.range(0.0, 0.5);
    p.buttressChance = objects.range(0.0, 0.7);
    p.variedBark = true;
    p.saplingDensity = objects.range(0.0, 4.0);
    HashStream light(hashCombine(base, kTagRandomLight));
    drawLight(light, p);
    HashStream mount(hashCombine(base, kTagRandomMount));
    drawMount(mount, p);
    if (p.water == WaterKind::kNone) {  // a dry cut would fill with water: one level per world
        HashStream negative(hashCombine(base, kTagRandomNegative));
        drawNegatives(negative, p);
    }
    HashStream motion(hashCombine(base, kTagRandomMotion));
    p.drivenMotion = true;
    p.cruiseMps = motion.range(0.5, 2.5);
    p.stopShare = motion.range(0.0, 0.3);
    p.maxYawRateDegS = motion.range(10.0, 30.0);
    HashStream surface(hashCombine(base, kTagRandomSurface));
    p.mudFraction = surface.range(0.0, 0.4);
    p.coverFraction = surface.range(0.0, 0.5);
    return p;
}

const std::vector<std::string>& presetNames() {
    static const std::vector<std::string> kNames = {
        "simple", "moderate", "complex", "standing-water", "running-water", "backlit", "random"};
    return kNames;
}

Result<ScenePreset> findPreset(std::string_view name, uint32_t seed) {
    if (name == kRandomPresetName) return randomPreset(seed);
    if (name == "simple") return simplePreset();
    if (name == "moderate") return moderatePreset();
    if (name == "complex") return complexPreset();
    if (name == "standing-water") return standingWaterPreset();
    if (name == "running-water") return runningWaterPreset();
    if (name == "backlit") return backlitPreset();
    std::string known;
    for (const auto& n : presetNames()) known += (known.empty() ? "" : ", ") + n;
    return Error{"preset '" + std::string(name) + "': unknown (known: " + known + ")"};
}

const char* toString(NegativeObstacle::Kind kind) {
    return kind == NegativeObstacle::Kind::kDitch ? "ditch" : "drop-off";
}

Result<GroundKind> parseGroundKind(std::string_view name) {
    if (name == "flat") return GroundKind::kFlat;
    if (name == "sloped") return GroundKind::kSloped;
    if (name == "downhill") return GroundKind::kDownhill;
    if (name == "bumpy") return GroundKind::kBumpy;
    return Error{"ground '" + std::string(name) + "': expected flat, sloped, downhill or bumpy"};
}

const char* toString(GroundKind kind) {
    switch (kind) {
        case GroundKind::kFlat:
            return "flat";
        case GroundKind::kSloped:
            return "sloped";
        case GroundKind::kDownhill:
            return "downhill";
        case GroundKind::kBumpy:
            return "bumpy";
    }
    return "flat";
}

Status validate(const SimConfig& c) {
    constexpr int kMinSizePx = 16;
    constexpr int kMaxSizePx = 4096;
    constexpr double kMaxAbsPitchDeg = 60.0;
    constexpr int kMaxThreads = 64;
    auto bad = [](const char* field, const std::string& what) {
        return Error{std::string(field) + ": " + what};
    };
    if (c.widthPx < kMinSizePx || c.widthPx > kMaxSizePx || c.widthPx % 2 != 0) {
        return bad("width", "must be even and in [16, 4096], got " + std::to_string(c.widthPx));
    }
    if (c.heightPx < kMinSizePx || c.heightPx > kMaxSizePx || c.heightPx % 2 != 0) {
        return bad("height", "must be even and in [16, 4096], got " + std::to_string(c.heightPx));
    }
    if (!(c.focalPx >= 0.0) || !std::isfinite(c.focalPx)) return bad("focal-px", "must be > 0");
    if (!(c.baselineM > 0.0) || c.baselineM > 2.0) return bad("baseline-m", "must be in (0, 2]");
    if (!(c.mountHeightM > 0.1) || c.mountHeightM > 5.0) {
        return bad("mount-height-m", "must be in (0.1, 5]");
    }
    if (!(std::fabs(c.mountPitchDeg) <= kMaxAbsPitchDeg)) {
        return bad("mount-pitch-deg", "must be in [-60, 60]");
    }
    if (!(c.fps > 0.0) || c.fps > 1000.0) return bad("fps", "must be in (0, 1000]");
    if (!(c.speedMps >= 0.0) || c.speedMps > 20.0) return bad("speed-mps", "must be in [0, 20]");
    const bool leftRef = std::fabs(c.polarizerLeftDeg) < 1e-6;
    const bool rightRef = std::fabs(c.polarizerRightDeg) < 1e-6;
    if (leftRef == rightRef) {
        return bad("polarizer-left-deg", "exactly one of the two polarizers must be at 0 deg");
    }
    if (c.threads < 1 || c.threads > kMaxThreads) return bad("threads", "must be in [1, 64]");
    if (!(c.physics.gamma > 0.0)) return bad("gamma", "must be > 0");
    return {};
}

Reflectance fresnelReflectance(double cosIncidence, double n) {
    const double ci = std::clamp(cosIncidence, 0.0, 1.0);
    const double si2 = 1.0 - ci * ci;
    const double ct = std::sqrt(std::max(0.0, 1.0 - si2 / (n * n)));
    const double rsAmp = (ci - n * ct) / (ci + n * ct);
    const double rpAmp = (ct - n * ci) / (ct + n * ci);
    return {rsAmp * rsAmp, rpAmp * rpAmp};
}

}  // namespace canopy::sim
