#include "canopy/service/latency_histogram.h"

#include <algorithm>
#include <cmath>

namespace canopy::service {

LatencyHistogram::LatencyHistogram() : bins_(new std::atomic<uint32_t>[kBinCount]) {
    reset();
}

void LatencyHistogram::reset() {
    for (size_t i = 0; i < kBinCount; ++i) bins_[i].store(0, std::memory_order_relaxed);
    count_.store(0, std::memory_order_relaxed);
    max_.store(0, std::memory_order_relaxed);
    sumNs_.store(0, std::memory_order_relaxed);
}

void LatencyHistogram::record(int64_t latencyNs) {
    const int64_t ns = std::max<int64_t>(0, latencyNs);
    const auto bin = static_cast<size_t>(std::min<int64_t>(ns / kBinWidthNs, kBinCount - 1));
    bins_[bin].fetch_add(1, std::memory_order_relaxed);
    count_.fetch_add(1, std::memory_order_relaxed);
    sumNs_.fetch_add(ns, std::memory_order_relaxed);
    int64_t prev = max_.load(std::memory_order_relaxed);
    while (ns > prev && !max_.compare_exchange_weak(prev, ns, std::memory_order_relaxed)) {
    }
}

int64_t LatencyHistogram::percentileNs(double q) const {
    const uint64_t total = count();
    if (total == 0) return 0;
    if (q >= 1.0) return maxNs();
    const auto rank =
        static_cast<uint64_t>(std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(total)));
    uint64_t seen = 0;
    for (size_t i = 0; i < kBinCount; ++i) {
        seen += bins_[i].load(std::memory_order_relaxed);
        if (seen >= std::max<uint64_t>(rank, 1)) {
            if (i == kBinCount - 1) return maxNs();  // overflow bin: only the max is known
            // Upper bin edge, but never above the true maximum.
            return std::min(static_cast<int64_t>(i + 1) * kBinWidthNs, maxNs());
        }
    }
    return maxNs();
}

LatencySummary LatencyHistogram::summary() const {
    LatencySummary s;
    s.count = count();
    s.p50Ns = percentileNs(0.50);
    s.p90Ns = percentileNs(0.90);
    s.p99Ns = percentileNs(0.99);
    s.p999Ns = percentileNs(0.999);
    s.maxNs = maxNs();
    s.meanNs = s.count ? static_cast<double>(sumNs_.load(std::memory_order_relaxed)) /
                             static_cast<double>(s.count)
                       : 0.0;
    return s;
}

std::vector<std::pair<int64_t, uint64_t>> LatencyHistogram::nonEmptyBins() const {
    std::vector<std::pair<int64_t, uint64_t>> out;
    for (size_t i = 0; i < kBinCount; ++i) {
        const uint32_t c = bins_[i].load(std::memory_order_relaxed);
        if (c) out.emplace_back(static_cast<int64_t>(i + 1) * kBinWidthNs, c);
    }
    return out;
}

LatencySummary StageLatency::closePeriod() {
    const uint32_t retired = current_.load(std::memory_order_relaxed);
    const uint32_t next = 1U - retired;
    period_[next].reset();  // idle since the previous call
    current_.store(next, std::memory_order_release);
    return period_[retired].summary();
}

}  // namespace canopy::service
