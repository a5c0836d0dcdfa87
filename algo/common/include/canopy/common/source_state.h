// The state of the camera source feeding the pipeline, defined once: the
// drivers report it (drivers::FrameSource::state()), the daemon's health
// carries it and the DDS adapter maps it to the wire's canopy::msg::SourceState
// (same order, checked there). Header-only, any thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace canopy {

enum class SourceState : uint8_t {
    kStarting,    // opening the camera, no frame yet
    kRunning,     // frames arriving
    kLost,        // no frames within the timeout (unplugged, bus error)
    kRecovering,  // re-enumerating / restarting the camera
    kEnded,       // replay reached its end (no more frames will come)
};
inline constexpr int kSourceStateCount = static_cast<int>(SourceState::kEnded) + 1;

// Indexed by the state's value.
inline constexpr std::array<const char*, kSourceStateCount> kSourceStateNames = {
    "starting", "running", "lost", "recovering", "ended",
};

// The state's name; "unknown" for a value off the table.
constexpr const char* toString(SourceState state) {
    const auto index = static_cast<size_t>(state);
    return index < kSourceStateNames.size() ? kSourceStateNames[index] : "unknown";
}

}  // namespace canopy
