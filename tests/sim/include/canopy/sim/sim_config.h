// Configuration of the polarized-stereo scene simulator (canopy-sim).
//
// SimConfig says how the rig is built and driven (sizes, optics, mount,
// motion, polarizers, sensor); ScenePreset says what the world looks like
// (ground shape, trunks, obstacles, water, light). A preset name picks one
// of the built-in scenes; tests may pass their own ScenePreset.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "canopy/common/result.h"

namespace canopy::sim {

// scene.json "generator": canopy-sim and the version of its scene model;
// bumped whenever the same (preset, seed, options) renders differently.
inline constexpr const char* kGeneratorName = "canopy-sim";
inline constexpr const char* kGeneratorVersion = "2";

// Ground-truth traversable step (tests/sim/README.md, labelling rules): a
// rigid thing whose top stands more than this above the ground under it is
// an obstacle, ground lying more than this below the surrounding ground is
// a negative obstacle. Metres. (The detector's own tolerances are
// algo config keys, tuned separately.)
inline constexpr double kTraversableStepM = 0.15;

// Reference focal length at the reference width (Bumblebee2, 3.8 mm lens).
inline constexpr double kReferenceFocalPx = 500.0;
inline constexpr int kReferenceWidthPx = 640;

// Physics switches, so tests can isolate one effect (all on by default).
struct PhysicsKnobs {
    bool sensorNoise = true;      // shot + read noise
    bool gainMismatch = true;     // per-sequence right/left gain ratio + auto-gain drift
    double fixedRightGain = 0.0;  // > 0: use this right/left gain ratio instead of the drawn one
    bool poseJitter = true;       // rough-ground pitch/roll/height jitter
    double waterBodyScale = 1.0;  // scales light from below the water surface (0 = mirror only)
    bool haze = true;             // distance haze (unpolarized air light)
    double exposureScale = 1.0;   // multiplies the preset exposure
    double gamma = 2.2;           // sensor output gamma (encode: v^(1/gamma))
};

struct SimConfig {
    std::string preset = "moderate";
    uint32_t seed = 1;
    int widthPx = kReferenceWidthPx;
    int heightPx = 480;
    double focalPx = 0.0;  // <= 0: kReferenceFocalPx scaled with width
    double baselineM = 0.12;
    double mountHeightM = 1.3;
    double mountPitchDeg = -15.0;  // negative looks down
    double fps = 15.0;
    double speedMps = 1.0;          // forward speed along world +x
    double polarizerLeftDeg = 0.0;  // transmission axis, degrees from horizontal
    double polarizerRightDeg = 90.0;
    int threads = 1;  // rows are split over this many threads
    PhysicsKnobs physics;

    double effectiveFocalPx() const {
        return focalPx > 0.0 ? focalPx : kReferenceFocalPx * widthPx / kReferenceWidthPx;
    }
};

// Checks ranges; the error names the offending field.
Status validate(const SimConfig& config);

enum class GroundKind {
    kFlat,      // z = 0 plus small bumps
    kSloped,    // constant uphill slope along x plus a lateral tilt
    kDownhill,  // flat up to a crest, then downhill (non-linear profile)
    kBumpy,     // flat with large bumps
};

Result<GroundKind> parseGroundKind(std::string_view name);
const char* toString(GroundKind kind);

// A trunk placed by hand (tests): base on the ground at (xM, yM).
struct PlacedTrunk {
    double xM = 0.0;
    double yM = 0.0;
    double radiusM = 0.3;
    double tiltDeg = 0.0;  // from vertical
    double tiltAzimuthDeg = 0.0;
};

enum class WaterKind { kNone, kStanding, kRunning };

// A negative obstacle cut into the ground (tests/sim/README.md). Local x
// (yawDeg from world x towards y) runs across it, away from the start.
struct NegativeObstacle {
    enum class Kind { kDitch, kDropOff };
    Kind kind = Kind::kDitch;
    double xM = 0.0;  // centre, renderer frame
    double yM = 0.0;
    double yawDeg = 0.0;
    double widthM = 1.0;   // across (local x); a drop-off's lower ground included
    double lengthM = 6.0;  // along (local y)
    double depthM = 0.4;   // below the surrounding ground
    double wallM = 0.1;    // horizontal run of the steep walls
    double rampM = 0.0;    // drop-off: gentle rise back up at the far side
};
const char* toString(NegativeObstacle::Kind kind);

// Everything that makes a scene. Densities per 100 m^2 of ground.
struct ScenePreset {
    std::string name;
    GroundKind ground = GroundKind::kFlat;
    double bumpAmplitudeM = 0.03;
    double bumpWavelengthM = 1.6;
    double slopeAlong = 0.0;       // dz/dx (uphill > 0), sloped ground
    double slopeLateral = 0.0;     // dz/dy
    double crestDistanceM = 8.0;   // downhill: crest x
    double downhillSlope = -0.22;  // downhill: dz/dx after the crest
    double trunkDensity = 3.0;
    double maxTrunkTiltDeg = 5.0;
    bool laneTrunks = true;  // one trunk near the path every kLaneSpacingM
    double rockDensity = 1.0;
    double bushDensity = 1.0;
    WaterKind water = WaterKind::kNone;
    double canopyHeightM = 12.0;
    double canopyGapFraction = 0.25;  // fraction of canopy that is open sky
    double sunElevationDeg = 55.0;
    double sunAzimuthDeg = 40.0;  // from +x (ahead), towards +y (left)
    double sunRadiance = 2.5;
    double ambientRadiance = 0.55;
    double skyRadiance = 1.6;
    double glareStrength = 0.0;  // veiling glare around the sun (back-lit)
    double exposure = 1.9;
    double jitterPitchDeg = 1.2;  // amplitude of rough-ground pitch oscillation
    double jitterRollDeg = 0.8;
    double jitterHeightM = 0.02;
    std::vector<PlacedTrunk> placedTrunks;  // added to the random ones
    bool randomObjects = true;              // false: only placedTrunks (tests)

    // Drawn by --preset random (tests/sim/README.md lists the distributions);
    // the defaults keep the fixed presets' output byte for byte.
    std::string light = "preset";      // overcast, dappled, backlit, dusk (random)
    bool drawnMount = false;           // true: the mount below replaces SimConfig's
    double mountHeightM = 1.3;         // true camera height above the ground
    double mountPitchDeg = -15.0;      // true pitch, negative looks down
    double nominalMountHeightM = 1.3;  // what sequence.yaml says: the truth plus a mount error
    double nominalMountPitchDeg = -15.0;
    double mudFraction = 0.0;    // share of the ground that is bare wet mud
    double coverFraction = 0.0;  // share under low green cover (flat texture: ground)
    double noiseScale = 1.0;     // sensor noise multiplier (dusk: high gain)
    // Labels follow the step rule for every object (a rock no taller than
    // kTraversableStepM is ground). Off in the fixed presets, whose few
    // 0.13-0.15 m rocks stay obstacle so their output is unchanged.
    bool stepRuleLabels = false;
    // Undergrowth, rocks and logs (per 100 m^2; tests/sim/README.md).
    double bushClumpDensity = 0.0;     // clumps of 2-5 bushes and ferns, 0.3-1.5 m
    double trunkBaseBushChance = 0.0;  // probability of 1-3 bushes around a trunk's base
    double bigRockDensity = 0.0;       // single rocks 0.1-1.2 m, rounded or angular
    double rockFieldDensity = 0.0;     // fields of 5-15 rocks of 0.1-0.45 m
    double logDensity = 0.0;           // fallen logs, 0.15-0.6 m diameter
    double proppedLogShare = 0.0;      // share of logs with one end propped on a rock
    std::vector<NegativeObstacle> negativeObstacles;  // ditches and drop-offs
    // Trunk variety: buttress roots, bark kinds, thin saplings.
    double buttressChance = 0.0;  // probability of 3-5 buttress roots (trunks >= 0.15 m radius)
    bool variedBark = false;      // plain, smooth, mossy or vine-covered bark per trunk
    double saplingDensity = 0.0;  // per 100 m^2, 3-8 cm thick
    // Driven motion (replaces SimConfig's constant speed along x): speed
    // and yaw-rate segments drawn per segment from the seed, pitch and roll
    // from the ground under the wheels.
    bool drivenMotion = false;
    double cruiseMps = 1.0;       // mean speed of a moving segment
    double stopShare = 0.0;       // share of 3 s segments standing still
    double maxYawRateDegS = 0.0;  // yaw-rate segments drawn in +/- this
    double maxHeadingDeg = 20.0;  // turning eases off beyond half of this
};

// Built-in preset names, in a stable order ("random" last).
const std::vector<std::string>& presetNames();
// `seed` matters only for "random": every scene parameter drawn from it.
Result<ScenePreset> findPreset(std::string_view name, uint32_t seed = 1);
// The draw of --preset random for `seed` (a pure function of it).
ScenePreset randomPreset(uint32_t seed);
inline constexpr const char* kRandomPresetName = "random";

// Fresnel reflectance of a dielectric interface for the s (perpendicular)
// and p (parallel) components; `cosIncidence` in (0, 1], `n` relative index.
struct Reflectance {
    double rs = 0.0;
    double rp = 0.0;
};
Reflectance fresnelReflectance(double cosIncidence, double n);

inline constexpr double kWaterRefractiveIndex = 1.33;

}  // namespace canopy::sim
