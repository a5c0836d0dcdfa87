// How many objects of each kind one frame reports, defined once here where
// they are produced (FrameResult's fixed arrays). The DDS wire lists are
// sized by them: firmware_service/dds checks dds_idl/canopy.idl's MAX_TRUNKS,
// MAX_OBSTACLES, MAX_WATER_BODIES and MAX_WATER_OUTLINE against these at
// compile time. Plain constants, no OpenCV, so the DDS side can include it.
#pragma once

namespace canopy::algo {

inline constexpr int kMaxTrunks = 32;        // trunks per frame, nearest first
inline constexpr int kMaxObstacles = 64;     // obstacle cell groups per frame, in grid scan order
inline constexpr int kMaxWaterBodies = 8;    // water bodies per frame, nearest first
inline constexpr int kMaxWaterOutline = 16;  // outline vertices of one water body

}  // namespace canopy::algo
