// Trunk detector, step 3c: the trunk verification (see verification.h).
#include "trunks/verification.h"

namespace canopy::algo::trunks {

bool reachesAboveObstacles(const TrunkContext& context, const Candidate& c, bool topCutOff) {
    if (topCutOff || context.geometry == nullptr) return true;
    const double dTop = c.disparityAt(c.vTop);
    if (!(dTop > 0.0)) return true;
    return context.geometry->heightAboveGroundM(c.vTop, dTop) > context.obstacleLimitM;
}

}  // namespace canopy::algo::trunks
