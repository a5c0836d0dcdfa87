// Class ids of the label images, as fixed by shared/spec/sequence-format.md.
// Ground truth, canopy-replay output, the map and DDS all use these values.
#pragma once

#include <cstdint>

namespace canopy {

enum class ClassId : uint8_t {
    kUnknown = 0,   // no decision (no disparity, out of range, unclassified)
    kGround = 1,    // traversable load-bearing surface
    kTrunk = 2,     // tree trunk (vertical or near-vertical)
    kWater = 3,     // standing or running water
    kObstacle = 4,  // any other non-traversable object
    kIgnore = 255,  // ground truth only: not scored
};

inline constexpr int kScoredClassCount = 4;  // ground, trunk, water, obstacle

inline constexpr uint8_t toByte(ClassId id) {
    return static_cast<uint8_t>(id);
}

}  // namespace canopy
