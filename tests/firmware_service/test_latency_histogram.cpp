#include <gtest/gtest.h>

#include "canopy/service/latency_histogram.h"

namespace canopy::service {
namespace {

constexpr int64_t kMs = 1'000'000;

TEST(LatencyHistogram, EmptyReportsZero) {
    LatencyHistogram sut;
    EXPECT_EQ(sut.count(), 0u);
    EXPECT_EQ(sut.percentileNs(0.99), 0);
}

TEST(LatencyHistogram, PercentilesOfUniformSamplesWithinOneBin) {
    LatencyHistogram sut;
    constexpr int kSamples = 1000;
    for (int i = 1; i <= kSamples; ++i) sut.record(i * kMs / 10);  // 0.1 .. 100 ms
    const LatencySummary s = sut.summary();
    EXPECT_EQ(s.count, static_cast<uint64_t>(kSamples));
    EXPECT_NEAR(static_cast<double>(s.p50Ns), 50.0 * kMs, LatencyHistogram::kBinWidthNs);
    EXPECT_NEAR(static_cast<double>(s.p99Ns), 99.0 * kMs, LatencyHistogram::kBinWidthNs);
    EXPECT_NEAR(static_cast<double>(s.p999Ns), 99.9 * kMs, LatencyHistogram::kBinWidthNs);
    EXPECT_EQ(s.maxNs, 100 * kMs);
    EXPECT_NEAR(s.meanNs, 50.05 * kMs, 1.0);
}

TEST(LatencyHistogram, OverflowKeepsExactMax) {
    LatencyHistogram sut;
    constexpr int64_t kHuge = 2'000 * kMs;  // beyond the 500 ms range
    sut.record(kHuge);
    EXPECT_EQ(sut.maxNs(), kHuge);
    EXPECT_EQ(sut.percentileNs(0.5), kHuge);
    EXPECT_EQ(sut.nonEmptyBins().size(), 1u);
}

TEST(LatencyHistogram, NegativeCountsAsZero) {
    LatencyHistogram sut;
    sut.record(-5);
    EXPECT_EQ(sut.count(), 1u);
    EXPECT_EQ(sut.maxNs(), 0);
}

TEST(LatencyHistogram, ResetClears) {
    LatencyHistogram sut;
    sut.record(3 * kMs);
    sut.reset();
    EXPECT_EQ(sut.count(), 0u);
    EXPECT_TRUE(sut.nonEmptyBins().empty());
}

TEST(StageLatency, AStallSetsTheMaxOfItsPeriodOnlyAndStaysInTheTotal) {
    // Arrange
    StageLatency sut;
    constexpr int64_t kFrameNs = 5 * kMs;
    constexpr int64_t kStallNs = 300 * kMs;
    constexpr int kLaterFrames = 3;
    sut.record(kFrameNs);
    sut.record(kStallNs);
    // Act
    const LatencySummary stalled = sut.closePeriod();
    for (int i = 0; i < kLaterFrames; ++i) sut.record(kFrameNs);
    const LatencySummary later = sut.closePeriod();
    // Assert
    EXPECT_EQ(stalled.maxNs, kStallNs);
    EXPECT_EQ(stalled.count, 2u);
    EXPECT_EQ(later.maxNs, kFrameNs);
    EXPECT_EQ(later.p99Ns, kFrameNs);
    EXPECT_EQ(later.count, static_cast<uint64_t>(kLaterFrames));
    EXPECT_EQ(sut.total().maxNs(), kStallNs);
    EXPECT_EQ(sut.total().count(), static_cast<uint64_t>(2 + kLaterFrames));
}

TEST(StageLatency, APeriodWithoutSamplesIsAllZeroEvenAfterBothHalvesWereUsed) {
    StageLatency sut;
    sut.record(7 * kMs);
    (void)sut.closePeriod();
    sut.record(9 * kMs);
    (void)sut.closePeriod();
    const LatencySummary empty = sut.closePeriod();
    EXPECT_EQ(empty.count, 0u);
    EXPECT_EQ(empty.maxNs, 0);
    EXPECT_EQ(empty.p50Ns, 0);
    EXPECT_EQ(sut.total().count(), 2u);
}

}  // namespace
}  // namespace canopy::service
