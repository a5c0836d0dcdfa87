// PlatformProbe (see platform_probe.h).
#include "platform_probe.h"

#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <cstdint>
#include <limits>

namespace canopy::soak {

namespace {

constexpr int kProbePriority = 99;  // above canopyd's capture (80) and perception (70)
constexpr int64_t kNsPerS = 1'000'000'000;
constexpr double kNsPerMs = 1e6;
constexpr int64_t kPeriodNs = static_cast<int64_t>(kProbePeriodS * 1e9);
constexpr int kWorkloadSteps = 200'000;  // about 0.5 ms on a 2026 server core
constexpr int kCalibrationRuns = 20;     // the first base: the fastest of these

int64_t nowNs(clockid_t clock) {
    timespec t{};
    clock_gettime(clock, &t);
    return static_cast<int64_t>(t.tv_sec) * kNsPerS + t.tv_nsec;
}

// Register-only work (a linear congruential generator with a shift): no
// memory traffic, so only the CPU's availability changes its time.
uint64_t workload() {
    uint64_t x = 1;
    for (int i = 0; i < kWorkloadSteps; ++i) {
        constexpr uint64_t kMultiplier = 6364136223846793005ULL;
        constexpr uint64_t kIncrement = 1442695040888963407ULL;
        constexpr int kShift = 17;
        x = x * kMultiplier + kIncrement;
        x ^= x >> kShift;
    }
    return x;
}

int64_t timedWorkload(volatile uint64_t& sink) {
    const int64_t start = nowNs(CLOCK_MONOTONIC);
    sink = workload();
    return nowNs(CLOCK_MONOTONIC) - start;
}

}  // namespace

PlatformProbe::PlatformProbe(double mono0S) : mono0S_(mono0S) {
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    std::vector<int> cpus;
    if (sched_getaffinity(0, sizeof(allowed), &allowed) == 0) {
        for (int c = 0; c < CPU_SETSIZE; ++c)
            if (CPU_ISSET(c, &allowed)) cpus.push_back(c);
    }
    if (cpus.empty()) cpus.push_back(0);
    baseMs_.assign(cpus.size(), 0.0);
    for (size_t i = 0; i < cpus.size(); ++i)
        threads_.emplace_back([this, cpu = cpus[i], i] { loop(cpu, i); });
}

PlatformProbe::~PlatformProbe() {
    stop_ = true;
    for (auto& t : threads_) t.join();
}

std::vector<PlatformSample> PlatformProbe::drain() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<PlatformSample> out;
    out.swap(pending_);
    return out;
}

std::vector<double> PlatformProbe::baseMs() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return baseMs_;
}

void PlatformProbe::loop(int cpu, size_t index) {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    (void)pthread_setaffinity_np(pthread_self(), sizeof(one), &one);
    sched_param param{};
    param.sched_priority = kProbePriority;
    if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &param) != 0) realtime_ = false;

    volatile uint64_t sink = 0;
    int64_t baseNs = std::numeric_limits<int64_t>::max();
    for (int i = 0; i < kCalibrationRuns; ++i) baseNs = std::min(baseNs, timedWorkload(sink));
    {
        std::lock_guard<std::mutex> lock(mutex_);
        baseMs_[index] = static_cast<double>(baseNs) / kNsPerMs;
    }
    int64_t next = nowNs(CLOCK_MONOTONIC);
    while (!stop_) {
        next += kPeriodNs;
        const timespec wake{static_cast<time_t>(next / kNsPerS), static_cast<long>(next % kNsPerS)};
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake, nullptr);
        const int64_t startNs = nowNs(CLOCK_MONOTONIC);
        const int64_t wallNs = timedWorkload(sink);
        PlatformSample s;
        // steady_clock is CLOCK_MONOTONIC on Linux: the soak's clock.
        s.tS = static_cast<double>(startNs) / 1e9 - mono0S_;
        s.cpu = cpu;
        s.durationS = static_cast<double>(wallNs) / 1e9;
        std::lock_guard<std::mutex> lock(mutex_);
        if (wallNs < baseNs) {
            baseNs = wallNs;
            baseMs_[index] = static_cast<double>(baseNs) / kNsPerMs;
        }
        s.slowdown = static_cast<double>(wallNs) / static_cast<double>(baseNs);
        pending_.push_back(s);
        // Late by more than a period (we were held): restart the grid, no burst.
        if (startNs - next > kPeriodNs) next = startNs;
    }
}

}  // namespace canopy::soak
