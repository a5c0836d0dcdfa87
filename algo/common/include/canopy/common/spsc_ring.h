// Bounded lock-free single-producer / single-consumer ring of small values
// (Canopy passes slot indices through it, never the frames themselves).
//
// Threading: exactly one thread calls tryPush(), exactly one other thread
// calls tryPop(). Storage is allocated once in the constructor; push and pop
// never allocate, never lock and never block. A full ring makes tryPush()
// return false: the caller decides what to drop and counts it.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <optional>

namespace canopy {

// Keeps producer and consumer indices on separate cache lines.
inline constexpr size_t kCacheLineBytes = 64;

template <typename T>
class SpscRing {
    static_assert(std::is_trivially_copyable_v<T>, "ring carries small trivially copyable values");

  public:
    // capacity: the most values the ring holds at once (>= 1).
    explicit SpscRing(size_t capacity)
        : capacity_(capacity), slotCount_(capacity + 1), slots_(new T[capacity + 1]()) {}

    SpscRing(const SpscRing&) = delete;
    SpscRing& operator=(const SpscRing&) = delete;

    // Producer thread only. False when full (nothing is written).
    bool tryPush(T value) {
        const size_t tail = tail_.load(std::memory_order_relaxed);
        const size_t next = advance(tail);
        if (next == head_.load(std::memory_order_acquire)) return false;
        slots_[tail] = value;
        tail_.store(next, std::memory_order_release);
        return true;
    }

    // Consumer thread only. Empty optional when nothing is queued.
    std::optional<T> tryPop() {
        const size_t head = head_.load(std::memory_order_relaxed);
        if (head == tail_.load(std::memory_order_acquire)) return std::nullopt;
        const T value = slots_[head];
        head_.store(advance(head), std::memory_order_release);
        return value;
    }

    // Approximate when called concurrently; exact when the ring is quiet.
    size_t size() const {
        const size_t head = head_.load(std::memory_order_acquire);
        const size_t tail = tail_.load(std::memory_order_acquire);
        return tail >= head ? tail - head : tail + slotCount_ - head;
    }
    bool empty() const { return size() == 0; }
    size_t capacity() const { return capacity_; }

  private:
    size_t advance(size_t index) const { return index + 1 == slotCount_ ? 0 : index + 1; }

    const size_t capacity_;
    const size_t slotCount_;  // one slot stays free to tell full from empty
    std::unique_ptr<T[]> slots_;
    alignas(kCacheLineBytes) std::atomic<size_t> head_{0};  // consumer-owned
    alignas(kCacheLineBytes) std::atomic<size_t> tail_{0};  // producer-owned
};

}  // namespace canopy
