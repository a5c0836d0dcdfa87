// Fixed-size latency histogram with lock-free recording.
//
// 10 us bins up to 500 ms plus one overflow bin: enough resolution for the
// 66.7 ms frame budget and its misses. Storage is allocated once at
// construction. record() is wait-free (relaxed atomics) and may run on a
// real-time thread; percentiles are read by the supervisor or the report
// writer from any thread (a read racing a record is off by that one sample).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "canopy/common/health.h"  // LatencySummary

namespace canopy::service {

class LatencyHistogram {
  public:
    static constexpr int64_t kBinWidthNs = 10'000;                   // 10 us
    static constexpr int64_t kRangeNs = 500'000'000;                 // 500 ms
    static constexpr size_t kBinCount = kRangeNs / kBinWidthNs + 1;  // + overflow bin

    LatencyHistogram();

    // Any single writer thread. Negative values count as 0.
    void record(int64_t latencyNs);

    // Any thread. Percentile q in [0, 1]; returns the upper edge of the bin
    // holding the q-th sample (the exact max for q == 1).
    int64_t percentileNs(double q) const;
    LatencySummary summary() const;
    uint64_t count() const { return count_.load(std::memory_order_relaxed); }
    int64_t maxNs() const { return max_.load(std::memory_order_relaxed); }

    // Non-empty bins as (upper edge ns, count), for the report.
    std::vector<std::pair<int64_t, uint64_t>> nonEmptyBins() const;

    void reset();

  private:
    std::unique_ptr<std::atomic<uint32_t>[]> bins_;
    std::atomic<uint64_t> count_{0};
    std::atomic<int64_t> max_{0};
    std::atomic<int64_t> sumNs_{0};
};

// One stage's latency kept twice: since the daemon started (total(), for the
// deadline report) and over the current health period (closePeriod(), for
// the Health topic and STATUS=), so a stall shows in the period it happened
// in and in the report, never in a later period's statistics.
//
// The period histogram is double-buffered: the writer records into the
// current half, closePeriod() clears the idle half, makes it current and
// summarises the half it retired. Nothing is reset under a writer, so
// record() stays wait-free. A record() that read the old half just before the
// switch lands in the retired half (that period's summary may miss it, off
// by one sample as any racing read).
class StageLatency {
  public:
    // The stage's one writer thread (wait-free).
    void record(int64_t latencyNs) {
        total_.record(latencyNs);
        period_[current_.load(std::memory_order_acquire)].record(latencyNs);
    }
    // Any thread: everything since start.
    const LatencyHistogram& total() const { return total_; }
    // Supervisor thread only: the summary of the period since the previous
    // call (or since start), and a new period begins.
    LatencySummary closePeriod();

  private:
    LatencyHistogram total_;
    std::array<LatencyHistogram, 2> period_;
    std::atomic<uint32_t> current_{0};
};

}  // namespace canopy::service
