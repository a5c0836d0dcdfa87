// Names of the camera source states, shared by the driver's enum
// (drivers::SourceState) and its DDS mirror (dds::SourceState): both list the
// states in this order, so one table names both.
#pragma once

#include <array>
#include <cstddef>

namespace canopy {

// Indexed by the state's value: starting, running, lost, recovering, ended.
inline constexpr std::array<const char*, 5> kSourceStateNames = {
    "starting", "running", "lost", "recovering", "ended",
};

// The name of the state with value `index`; "unknown" outside the table.
inline const char* sourceStateName(int index) {
    if (index < 0 || static_cast<size_t>(index) >= kSourceStateNames.size()) return "unknown";
    return kSourceStateNames[static_cast<size_t>(index)];
}

}  // namespace canopy
