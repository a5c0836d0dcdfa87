// Trunk detector, step 3c (issue 21): a trunk is a verified kind of
// hazard. Besides the shape test's upright axis (within trunk.max_tilt_deg)
// and elongation, its top stands above the obstacle limit
// (ground.max_obstacle_height_m): a bush or rock standing upright in the
// image is lower than that, a trunk is taller. A region whose top the image
// cuts off (the frame's top, an image side, the left band) is exempt: the
// trunk goes on beyond what the camera sees.
// Frame path: allocation-free.
#pragma once

#include "trunks/context.h"

namespace canopy::algo::trunks {

// The top of c (row vTop at its fitted disparity) stands above
// context.obstacleLimitM over the ground plane, or topCutOff.
bool reachesAboveObstacles(const TrunkContext& context, const Candidate& c, bool topCutOff);

}  // namespace canopy::algo::trunks
