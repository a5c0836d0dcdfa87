// Names of the plain C++ mirror types (canopy/dds/types.h).
#include "canopy/dds/types.h"

#include "canopy/common/source_state_names.h"

namespace canopy::dds {

// The enum lists the states in kSourceStateNames' order.
static_assert(static_cast<int>(SourceState::kStarting) == 0 &&
              static_cast<int>(SourceState::kRunning) == 1 &&
              static_cast<int>(SourceState::kLost) == 2 &&
              static_cast<int>(SourceState::kRecovering) == 3 &&
              static_cast<size_t>(SourceState::kEnded) + 1 == kSourceStateNames.size());

const char* toString(SourceState state) {
    return sourceStateName(static_cast<int>(state));
}

}  // namespace canopy::dds
