// SpscRing and WakeSignal: unit behaviour and a two-thread stress test
// (run under TSan in CI).
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "canopy/common/spsc_ring.h"
#include "canopy/common/wake_signal.h"

namespace canopy {
namespace {

constexpr size_t kCapacity = 4;

TEST(SpscRing, PopOnEmptyReturnsNothing) {
    SpscRing<uint32_t> sut(kCapacity);
    EXPECT_FALSE(sut.tryPop().has_value());
    EXPECT_TRUE(sut.empty());
}

TEST(SpscRing, KeepsFifoOrder) {
    SpscRing<uint32_t> sut(kCapacity);
    for (uint32_t i = 0; i < kCapacity; ++i) ASSERT_TRUE(sut.tryPush(i));
    for (uint32_t i = 0; i < kCapacity; ++i) EXPECT_EQ(sut.tryPop(), i);
}

TEST(SpscRing, PushFailsWhenFullAndLeavesContentsIntact) {
    SpscRing<uint32_t> sut(kCapacity);
    for (uint32_t i = 0; i < kCapacity; ++i) ASSERT_TRUE(sut.tryPush(i));
    constexpr uint32_t kRejected = 99;
    EXPECT_FALSE(sut.tryPush(kRejected));
    EXPECT_EQ(sut.size(), kCapacity);
    EXPECT_EQ(sut.tryPop(), 0u);
    EXPECT_TRUE(sut.tryPush(kRejected));
}

TEST(SpscRing, WrapsAroundManyTimes) {
    SpscRing<uint32_t> sut(kCapacity);
    constexpr uint32_t kRounds = 1000;
    for (uint32_t i = 0; i < kRounds; ++i) {
        ASSERT_TRUE(sut.tryPush(i));
        ASSERT_TRUE(sut.tryPush(i + kRounds));
        EXPECT_EQ(sut.tryPop(), i);
        EXPECT_EQ(sut.tryPop(), i + kRounds);
    }
    EXPECT_TRUE(sut.empty());
}

// Producer pushes a known sequence as fast as it can; consumer waits on the
// WakeSignal. Every value must arrive exactly once, in order.
TEST(SpscRingStress, TwoThreadsTransferEveryValueInOrder) {
    constexpr uint32_t kValues = 200'000;
    constexpr int64_t kWaitNs = 10'000'000;
    SpscRing<uint32_t> sut(kCapacity);
    WakeSignal dataReady;
    WakeSignal spaceFreed;
    std::atomic<uint64_t> producerFullCount{0};

    std::thread producer([&] {
        for (uint32_t v = 0; v < kValues;) {
            const uint32_t seen = spaceFreed.generation();
            if (sut.tryPush(v)) {
                ++v;
                dataReady.notify();
            } else {
                producerFullCount.fetch_add(1, std::memory_order_relaxed);
                spaceFreed.waitFor(seen, kWaitNs);
            }
        }
    });
    uint32_t expected = 0;
    bool inOrder = true;
    while (expected < kValues) {
        const uint32_t seen = dataReady.generation();
        if (const auto v = sut.tryPop()) {
            inOrder = inOrder && *v == expected;
            ++expected;
            spaceFreed.notify();
        } else {
            dataReady.waitFor(seen, kWaitNs);
        }
    }
    producer.join();
    EXPECT_TRUE(inOrder);
    EXPECT_EQ(expected, kValues);
    EXPECT_TRUE(sut.empty());
}

TEST(WakeSignal, TimesOutWithoutNotify) {
    WakeSignal sut;
    constexpr int64_t kShortNs = 5'000'000;
    EXPECT_FALSE(sut.waitFor(sut.generation(), kShortNs));
}

TEST(WakeSignal, ReturnsAtOnceWhenGenerationAlreadyMoved) {
    WakeSignal sut;
    const uint32_t seen = sut.generation();
    sut.notify();
    constexpr int64_t kLongNs = 10'000'000'000;
    EXPECT_TRUE(sut.waitFor(seen, kLongNs));
}

TEST(WakeSignal, WakesAWaitingThread) {
    WakeSignal sut;
    std::atomic<bool> woke{false};
    const uint32_t seen = sut.generation();
    constexpr int64_t kLongNs = 10'000'000'000;
    std::thread waiter([&] { woke = sut.waitFor(seen, kLongNs); });
    sut.notify();
    waiter.join();
    EXPECT_TRUE(woke);
}

}  // namespace
}  // namespace canopy
