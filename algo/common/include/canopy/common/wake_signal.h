// A futex-backed wake-up between two threads, with a timed wait.
//
// The consumer of a ring waits here instead of spinning or sleep-polling;
// the producer calls notify() after a push. notify() is one atomic increment
// plus a FUTEX_WAKE syscall only when a waiter is parked: no lock, no
// allocation (posixCall builds no text), safe on a real-time thread. Lost
// wake-ups are impossible because the waiter passes the generation it saw
// before checking the ring.
#pragma once

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <climits>
#include <cstdint>
#include <ctime>

#include "canopy/common/clock.h"
#include "canopy/common/posix_call.h"

namespace canopy {

class WakeSignal {
  public:
    // Current generation; read it BEFORE checking the condition.
    uint32_t generation() const { return generation_.load(std::memory_order_acquire); }

    // Any thread. Wakes every waiter.
    void notify() {
        generation_.fetch_add(1, std::memory_order_acq_rel);
        if (waiters_.load(std::memory_order_acquire) > 0) {
            // Fails only on a bad futex word, which futexWord() rules out.
            (void)posixCall(kFutexWake, [this] {
                return syscall(SYS_futex, futexWord(), FUTEX_WAKE_PRIVATE, INT_MAX, nullptr,
                               nullptr, 0);
            });
        }
    }

    // Waits until the generation differs from `seen` or timeoutNs passes.
    // Returns true when woken by a notify (or the generation already moved).
    bool waitFor(uint32_t seen, int64_t timeoutNs) {
        if (generation() != seen) return true;
        timespec rel = toTimespec(timeoutNs);
        waiters_.fetch_add(1, std::memory_order_acq_rel);
        const auto waited = posixCall(kFutexWait, [this, seen, &rel] {
            return syscall(SYS_futex, futexWord(), FUTEX_WAIT_PRIVATE, seen, &rel, nullptr, 0);
        });
        waiters_.fetch_sub(1, std::memory_order_acq_rel);
        // EAGAIN: the word no longer held `seen` when the kernel looked.
        if (waited.errnum() == 0 || waited.errnum() == EAGAIN) return generation() != seen;
        return false;  // ETIMEDOUT, EINTR (or a failure): caller re-checks its condition anyway
    }

  private:
    // Not retried on EINTR: the relative timeout would start again.
    static constexpr PosixCall kFutexWait{.name = "futex(FUTEX_WAIT)",
                                          .outcomeErrnos = {EAGAIN, ETIMEDOUT, EINTR}};
    static constexpr PosixCall kFutexWake{.name = "futex(FUTEX_WAKE)"};

    uint32_t* futexWord() { return reinterpret_cast<uint32_t*>(&generation_); }

    static_assert(sizeof(std::atomic<uint32_t>) == sizeof(uint32_t));
    std::atomic<uint32_t> generation_{0};
    std::atomic<int32_t> waiters_{0};
};

}  // namespace canopy
