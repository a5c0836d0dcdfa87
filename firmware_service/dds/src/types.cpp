// Names of the plain C++ mirror types (canopy/dds/types.h).
#include "canopy/dds/types.h"

namespace canopy::dds {

const char* toString(SourceState state) {
    switch (state) {
        case SourceState::kStarting:
            return "starting";
        case SourceState::kRunning:
            return "running";
        case SourceState::kLost:
            return "lost";
        case SourceState::kRecovering:
            return "recovering";
        case SourceState::kEnded:
            return "ended";
    }
    return "unknown";
}

}  // namespace canopy::dds
