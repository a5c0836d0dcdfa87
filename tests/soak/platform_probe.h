// canopy-soak's platform probe: how much CPU the machine really gives.
//
// On a shared host (a virtual machine, a CI box) the hypervisor can take a
// virtual CPU away for part of every millisecond without the guest seeing
// it as steal time: a thread's CPU clock then runs at the wall clock while
// its work takes several times longer. A soak there would blame canopyd
// for deadline misses the host caused. The probe measures it: one thread per
// CPU the soak may use, pinned, SCHED_FIFO above every canopyd thread, runs
// a fixed register-only workload every kProbePeriodS and records its wall
// time over the fastest run (the slowdown: 1 = the CPU was all ours). It
// costs about 1 % of each CPU.
//
// When real-time scheduling is refused the probe still runs, at normal
// priority, but its samples then also measure canopyd's own load, so
// realtime() is false and the checks use none of it.
#pragma once

#include <atomic>
#include <mutex>
#include <thread>
#include <vector>

#include "soak_checks.h"

namespace canopy::soak {

class PlatformProbe {
  public:
    // Starts one thread per CPU in our affinity mask; times are seconds
    // since mono0S on the steady clock (the soak's clock).
    explicit PlatformProbe(double mono0S);
    ~PlatformProbe();
    PlatformProbe(const PlatformProbe&) = delete;
    PlatformProbe& operator=(const PlatformProbe&) = delete;

    // Samples since the last call, in time order per CPU.
    std::vector<PlatformSample> drain();
    bool realtime() const { return realtime_.load(); }
    int cpus() const { return static_cast<int>(threads_.size()); }
    // The fastest workload run of each CPU so far (ms): the probe's "1x".
    std::vector<double> baseMs() const;

  private:
    void loop(int cpu, size_t index);

    double mono0S_;
    std::atomic<bool> stop_{false};
    std::atomic<bool> realtime_{true};
    mutable std::mutex mutex_;
    std::vector<PlatformSample> pending_;
    std::vector<double> baseMs_;
    std::vector<std::thread> threads_;
};

}  // namespace canopy::soak
