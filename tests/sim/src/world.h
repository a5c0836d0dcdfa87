// The simulated world: ground height field, water bodies, trunks, rocks,
// bushes, canopy and sky, all procedural and fixed in WORLD coordinates
// (x forward along the drive, y left, z up; metres). Pure functions of
// (preset, seed): any view of the world at any time sees the same scene.
#pragma once

#include <cstdint>
#include <vector>

#include "canopy/sim/sim_config.h"
#include "vec3.h"

namespace canopy::sim {

struct TrunkTruth;
struct ObstacleTruth;
struct DrawnValue;

// Trunks start this far below their base point on the ground (metres along
// the axis), so a slanted trunk on sloped ground leaves no gap.
inline constexpr double kTrunkBuryM = 0.5;

// One scene object. Trunks and logs are finite cylinders (logs capped);
// rocks and bushes axis-aligned ellipsoids; angular rocks boxes yawed about
// z (textureU = their local x axis, radii = half extents).
struct Primitive {
    enum class Kind : uint8_t { kTrunk, kRock, kBush, kLog, kBox };
    enum Style : uint8_t { kPlain = 0, kMossy = 1, kFern = 2, kVine = 3, kSmooth = 4 };
    Kind kind = Kind::kTrunk;
    uint8_t style = kPlain;
    bool groundLabel = false;  // no taller than the step: labelled ground
    bool root = false;         // a buttress root: trunk class, not a listed trunk
    Vec3 anchor;               // trunk: base point on the axis; blob: centre
    Vec3 axis{0, 0, 1};        // trunk axis (unit)
    Vec3 radii;                // blob semi-axes
    Vec3 textureU;             // trunk: unit radial reference for the bark angle
    Vec3 textureV;             // trunk: axis x textureU
    double radiusM = 0.0;      // trunk radius
    double lengthM = 0.0;      // trunk length along the axis
    uint32_t seed = 0;
    Vec3 boxMin;  // world bounding box
    Vec3 boxMax;
};

// Ray-primitive test for t in (tMin, tMax); unit direction.
bool intersectPrimitive(const Primitive& prim, Vec3 origin, Vec3 dir, double tMin, double tMax,
                        double& t);
Vec3 primitiveNormal(const Primitive& prim, Vec3 point);

struct Pond {
    double cx = 0.0, cy = 0.0, rx = 1.0, ry = 1.0, depthM = 0.3, levelZ = 0.0;
    uint32_t seed = 0;
};

struct StreamChannel {
    double x0 = 0.0, meanderAmpM = 0.5, meanderPeriodM = 6.0, phase = 0.0;
    double halfWidthM = 1.0, depthM = 0.3, levelZ = 0.0, flowSign = 1.0;
    uint32_t seed = 0;
};

class World {
  public:
    World(const ScenePreset& preset, uint32_t seed);

    const ScenePreset& preset() const { return preset_; }
    bool hasWater() const { return preset_.water != WaterKind::kNone; }

    // Ground: base (piecewise-linear profile along x + lateral tilt) plus
    // relief (bumps and water depressions).
    double baseHeight(double x, double y) const;
    double baseSlopeAlong(double x) const;
    double relief(double x, double y) const;
    double groundHeight(double x, double y) const { return baseHeight(x, y) + relief(x, y); }
    // Depth of the ground below the surrounding (traversable) ground at
    // (x, y): ditches and drop-offs, 0 elsewhere. Metres, >= 0.
    double negativeDepth(double x, double y) const;
    bool hasNegatives() const { return !preset_.negativeObstacles.empty(); }
    Vec3 groundNormal(double x, double y) const;
    // Same, given the ground height at (x, y) (saves one evaluation).
    Vec3 groundNormal(double x, double y, double heightM) const;

    // First ground hit in (tMin, tMax).
    bool intersectGround(Vec3 origin, Vec3 dir, double tMin, double tMax, double& t) const;
    // First water-surface hit in (tMin, tMax): a horizontal surface at the
    // body's level where the ground lies below it. `running` tells the kind.
    bool intersectWater(Vec3 origin, Vec3 dir, double tMin, double tMax, double& t,
                        bool& running) const;
    // Level of the standing/running water surfaces (one level per world).
    double waterLevel() const { return waterLevel_; }
    // Rippled normal of running water at `p` at time `timeS`.
    Vec3 runningWaterNormal(Vec3 p, double timeS) const;

    // Ray parameter where the ray meets the canopy layer (base + canopy
    // height) going up, or a negative value if it never does.
    double canopyCrossing(Vec3 origin, Vec3 dir, double tMax) const;
    // Openness of the canopy above (x, y): 1 = sky gap, 0 = leaves.
    double canopyGap(double x, double y) const;
    // Fraction of direct sun reaching `p` through the canopy (light map).
    double sunVisibility(Vec3 p) const;
    Vec3 sunDirection() const { return sunDir_; }

    // Objects whose anchors lie in the given x/y window.
    void gatherPrimitives(double xMin, double xMax, double yMin, double yMax,
                          std::vector<Primitive>& out) const;

    // Ground truth of the objects whose anchors lie in the window, shifted
    // by -origin (the sequence's world frame), and the world's own draws
    // (crest, water bodies with their centres within the window).
    void truthObjects(double xMin, double xMax, double yMin, double yMax, Vec3 origin,
                      std::vector<TrunkTruth>& trunks, std::vector<ObstacleTruth>& obstacles) const;
    void negativeTruth(Vec3 origin, std::vector<ObstacleTruth>& obstacles) const;
    void drawnValues(double xMin, double xMax, Vec3 origin, std::vector<DrawnValue>& out) const;

    // Linear-RGB albedos. `footprintM`: pixel size on the surface (texture LOD).
    Vec3 groundAlbedo(double x, double y, double footprintM) const;
    Vec3 primitiveAlbedo(const Primitive& prim, Vec3 point, double footprintM) const;
    Vec3 canopyAlbedo(double x, double y) const;

  private:
    void buildFeatures();
    double depression(double x, double y) const;
    Vec3 mossOver(const Primitive& prim, Vec3 p, Vec3 albedo, double noise) const;
    Vec3 surfaceCover(double x, double y, double footprintM, double grain, Vec3 albedo) const;
    void addLaneTrunk(int slot, double xMin, double xMax, double yMin, double yMax,
                      std::vector<Primitive>& out) const;
    void addCellObjects(int ix, int iy, std::vector<Primitive>& out) const;
    // Undergrowth, rocks and logs of --preset random (the presets have none).
    void addUndergrowth(int ix, int iy, std::vector<Primitive>& out) const;
    void addTrunkVariety(size_t index, uint32_t hash, std::vector<Primitive>& out) const;
    Vec3 barkStyle(const Primitive& prim, Vec3 p, Vec3 bark, double angle, double along,
                   double furrows) const;
    void addBaseBushes(const Primitive& trunk, uint32_t hash, std::vector<Primitive>& out) const;
    void addRock(Vec3 at, double heightM, uint32_t hash, std::vector<Primitive>& out) const;
    void addBush(Vec3 at, double heightM, uint32_t hash, std::vector<Primitive>& out) const;
    void addLog(double x, double y, uint32_t hash, std::vector<Primitive>& out) const;
    bool freeForObject(double x, double y, double radiusM, double topM) const;
    bool inWaterArea(double x, double y, double marginM) const;
    // Height of the ray above (base + offset) on one side of the crest: g0 + g1 * t.
    void segmentLinear(Vec3 origin, Vec3 dir, bool beforeCrest, double offset, double& g0,
                       double& g1) const;

    ScenePreset preset_;
    uint32_t seed_;
    double crestX_ = 0.0;
    double slopeBefore_ = 0.0;
    double slopeAfter_ = 0.0;
    double lateral_ = 0.0;
    double reliefMin_ = 0.0;
    double reliefMax_ = 0.0;
    double gapThreshold_ = 0.5;
    double waterLevel_ = 0.0;
    Vec3 sunDir_;
    std::vector<Pond> ponds_;
    std::vector<StreamChannel> streams_;
};

// Helpers to build primitives (tests place trunks by hand).
Primitive makeTrunk(Vec3 base, double radiusM, double lengthM, double tiltDeg, double azimuthDeg,
                    uint32_t seed);
Primitive makeBlob(Primitive::Kind kind, Vec3 centre, Vec3 radii, uint32_t seed);
// Capped cylinder from a to b (a fallen log).
Primitive makeLog(Vec3 a, Vec3 b, double radiusM, uint32_t seed);
// Box of half extents `half`, its x axis yawDeg from world x (an angular rock).
Primitive makeBox(Vec3 centre, Vec3 half, double yawDeg, uint32_t seed);

}  // namespace canopy::sim
