// Monotonic time helpers. All timestamps in Canopy are CLOCK_MONOTONIC
// nanoseconds unless a name says otherwise (e.g. `realtimeNs`).
#pragma once

#include <cstdint>
#include <ctime>

namespace canopy {

inline constexpr int64_t kNsPerS = 1'000'000'000;
inline constexpr int64_t kNsPerMs = 1'000'000;
inline constexpr int64_t kNsPerUs = 1'000;

inline int64_t monotonicNs() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

inline int64_t realtimeNs() {
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

}  // namespace canopy
