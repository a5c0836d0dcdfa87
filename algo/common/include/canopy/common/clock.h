// Monotonic time helpers. All timestamps in Canopy are CLOCK_MONOTONIC
// nanoseconds unless a name says otherwise (e.g. `realtimeNs`).
#pragma once

#include <cerrno>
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

// A duration (or a CLOCK_* time point) in nanoseconds as a timespec.
inline timespec toTimespec(int64_t ns) {
    return {static_cast<time_t>(ns / kNsPerS), static_cast<long>(ns % kNsPerS)};
}

// Sleeps until CLOCK_MONOTONIC reaches deadlineNs (at once if it has),
// through signal interruptions.
inline void sleepUntilMonotonicNs(int64_t deadlineNs) {
    const timespec at = toTimespec(deadlineNs);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, nullptr) == EINTR) {
    }
}

}  // namespace canopy
