// A lock-free single-writer / single-reader mailbox that keeps only the
// newest value (a triple buffer): the writer never waits for the reader, the
// reader never sees a half-written value, and neither allocates or locks.
//
// Used to hand settings from the supervisor thread (writer: post()) to the
// capture thread (reader: take(), between frames). T must be copy-assignable
// plain data; the three copies live inside the mailbox.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace canopy {

template <typename T>
class LatestValueMailbox {
  public:
    // Writer thread only: publishes `value`, replacing any value not yet taken.
    void post(const T& value) {
        slots_[writeIndex_] = value;
        const uint8_t previous = middle_.exchange(static_cast<uint8_t>(writeIndex_ | kFreshBit),
                                                  std::memory_order_acq_rel);
        writeIndex_ = previous & kIndexMask;
    }

    // Reader thread only: copies the newest value into `out` and returns true
    // when one was posted since the last take(); false (out untouched) otherwise.
    bool take(T& out) {
        if ((middle_.load(std::memory_order_acquire) & kFreshBit) == 0) return false;
        const uint8_t previous = middle_.exchange(readIndex_, std::memory_order_acq_rel);
        readIndex_ = previous & kIndexMask;
        out = slots_[readIndex_];
        return true;
    }

  private:
    static constexpr uint8_t kFreshBit = 0x4;
    static constexpr uint8_t kIndexMask = 0x3;

    std::array<T, 3> slots_{};
    uint8_t writeIndex_ = 0;          // writer's private slot
    uint8_t readIndex_ = 1;           // reader's private slot
    std::atomic<uint8_t> middle_{2};  // shared slot index (+ fresh bit)
};

}  // namespace canopy
