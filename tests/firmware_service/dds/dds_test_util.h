// Helpers shared by the DDS tests: patterned grids and bounded waits.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <thread>

#include "canopy/algo/terrain_grid.h"
#include "canopy/common/clock.h"
#include "canopy/dds/subscriber.h"

namespace canopy::dds::test {

inline constexpr int kGridCells = 200;  // default 200 x 200 map
inline constexpr float kCellM = 0.1f;
inline constexpr int kClassCount = 5;  // ids 0..4
inline constexpr int kConfidenceLevels = 256;
inline constexpr int kCostLevels = 102;  // -1..100
inline constexpr float kHeightStepM = 0.001f;
// Sanitizers slow memcpy, serialisation and scheduling by an order of
// magnitude: timing bounds are multiplied by this (1 in normal builds).
#if defined(__SANITIZE_THREAD__)
inline constexpr int64_t kTimingScale = 20;
#elif defined(__SANITIZE_ADDRESS__)
inline constexpr int64_t kTimingScale = 4;
#else
inline constexpr int64_t kTimingScale = 1;
#endif
inline constexpr int64_t kDiscoveryTimeoutNs = 5 * kNsPerS * kTimingScale;
inline constexpr int64_t kPollPeriodNs = 2 * kNsPerMs;

// A full-size grid whose every layer differs from cell to cell, salted so
// two grids made with different salts differ everywhere.
inline algo::TerrainGrid makeGrid(int salt = 0, int width = kGridCells, int height = kGridCells) {
    algo::TerrainGrid grid;
    grid.allocate(width, height);
    grid.cellM = kCellM;
    grid.originXM = 0.0f;
    grid.originYM = -static_cast<float>(width) * kCellM / 2.0f;
    for (size_t i = 0; i < grid.cellCount(); ++i) {
        const auto v = static_cast<int>(i) + salt;
        grid.classId[i] = static_cast<uint8_t>(v % kClassCount);
        grid.confidence[i] = static_cast<uint8_t>(v % kConfidenceLevels);
        grid.heightM[i] = static_cast<float>(v % 1000) * kHeightStepM;
        grid.cost[i] = static_cast<int8_t>(v % kCostLevels - 1);
    }
    return grid;
}

// Polls `condition` until it holds or timeoutNs passes. Returns its last value.
inline bool waitUntil(const std::function<bool()>& condition,
                      int64_t timeoutNs = kDiscoveryTimeoutNs) {
    const int64_t deadlineNs = monotonicNs() + timeoutNs;
    while (!condition()) {
        if (monotonicNs() >= deadlineNs) {
            return condition();
        }
        std::this_thread::sleep_for(std::chrono::nanoseconds(kPollPeriodNs));
    }
    return true;
}

// Waits on the subscriber's waitset until a map arrives or timeoutNs passes.
inline bool receiveMap(Subscriber& sub, ReceivedMap& out, int64_t timeoutNs = kDiscoveryTimeoutNs) {
    const int64_t deadlineNs = monotonicNs() + timeoutNs;
    for (;;) {
        if (sub.takeMap(out)) {
            return true;
        }
        const int64_t leftNs = deadlineNs - monotonicNs();
        if (leftNs <= 0) {
            return false;
        }
        sub.waitForData(leftNs, WaitFor::kMap);
    }
}

inline bool receiveHealth(Subscriber& sub, ReceivedHealth& out,
                          int64_t timeoutNs = kDiscoveryTimeoutNs) {
    const int64_t deadlineNs = monotonicNs() + timeoutNs;
    for (;;) {
        if (sub.takeHealth(out)) {
            return true;
        }
        const int64_t leftNs = deadlineNs - monotonicNs();
        if (leftNs <= 0) {
            return false;
        }
        sub.waitForData(leftNs, WaitFor::kHealth);
    }
}

}  // namespace canopy::dds::test
