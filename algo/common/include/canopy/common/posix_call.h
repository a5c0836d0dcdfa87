// The one wrapper for POSIX and Linux calls (style.md, "Wrap each C library
// call once"), after Eclipse iceoryx's IOX_POSIX_CALL, in our own words.
//
// posixCall(call, fn, args...) runs fn(args...) and sorts its return value:
//  - by the call's failure convention: -1 with the reason in errno (open,
//    poll, signalfd, syscall), or the error number as the return value and
//    0 on success (pthread_*);
//  - EINTR retried when the call may simply be repeated (retryEintr);
//  - errnos that are an outcome rather than a failure (ETIMEDOUT of a timed
//    wait, EINTR of a wait whose caller re-checks its own deadline) reported
//    beside the value, with ok() still true.
//
// Any thread. No allocation, no lock: an outcome holds the value, the errno
// and the call's name (a string literal). Only error(), toStatus() and
// toResult() build text ("close: Bad file descriptor"), and they are for
// start-up edges; frame-path callers (the futex wait, the capture ppoll) test
// ok() / errnum() and count.
#pragma once

#include <array>
#include <cerrno>
#include <cstring>
#include <functional>
#include <string>
#include <type_traits>

#include "canopy/common/result.h"

namespace canopy {

// How a call reports that it failed.
enum class PosixFailure {
    kMinusOneSetsErrno,  // returns -1, the reason in errno
    kReturnsErrno,       // returns the error number; 0 is success
};

// How to run one call. Declare one per call site as a constexpr constant.
struct PosixCall {
    const char* name = "";  // for messages; a string literal (outcomes keep the pointer)
    PosixFailure failure = PosixFailure::kMinusOneSetsErrno;
    bool retryEintr = false;             // repeat the call, same arguments, on EINTR
    std::array<int, 3> outcomeErrnos{};  // errnos that are results, not failures (0: unused)

    bool isOutcome(int errnum) const {
        for (const int e : outcomeErrnos) {
            if (e != 0 && e == errnum) return true;
        }
        return false;
    }
};

// The description of an errno ("Bad file descriptor"): a static string, not
// localised, no allocation, safe on any thread (unlike strerror()).
inline const char* errnoText(int errnum) {
    const char* text = strerrordesc_np(errnum);
    return text != nullptr ? text : "Unknown error";
}

// What one call returned: its value, and the errno when it failed or ended
// with one of the call's outcome errnos.
template <typename T>
class [[nodiscard]] PosixOutcome {
  public:
    PosixOutcome(const char* call, T value, int errnum, bool failed)
        : call_(call), value_(value), errnum_(errnum), failed_(failed) {}

    // True unless the call failed (an outcome errno counts as success).
    bool ok() const { return !failed_; }
    explicit operator bool() const { return ok(); }

    // The call's return value (on failure: -1, or the error number).
    T value() const { return value_; }
    // 0 after a clean success; else the errno (an outcome's or the failure's).
    int errnum() const { return errnum_; }
    const char* call() const { return call_; }
    const char* errnoText() const { return canopy::errnoText(errnum_); }

    // "name: description". Builds a string: start-up edges only.
    Error error() const { return Error{std::string(call_) + ": " + errnoText()}; }
    Status toStatus() const { return ok() ? Status::success() : Status(error()); }
    Result<T> toResult() const { return ok() ? Result<T>(value_) : Result<T>(error()); }

  private:
    const char* call_;
    T value_;
    int errnum_;
    bool failed_;
};

namespace detail {

template <typename T>
int failureErrno(PosixFailure failure, T rc) {
    if (failure == PosixFailure::kReturnsErrno) return static_cast<int>(rc);
    return rc == static_cast<T>(-1) ? errno : 0;
}

}  // namespace detail

// Runs fn(args...) as `call` describes. The arguments (descriptors, flags,
// pointers) are taken by value, so an EINTR retry repeats the very same call.
template <typename Fn, typename... Args>
auto posixCall(const PosixCall& call, Fn&& fn, Args... args)
    -> PosixOutcome<std::invoke_result_t<Fn&, Args&...>> {
    using T = std::invoke_result_t<Fn&, Args&...>;
    static_assert(std::is_integral_v<T>, "posixCall wraps calls that return an integer");
    for (;;) {
        const T rc = std::invoke(fn, args...);
        const int errnum = detail::failureErrno(call.failure, rc);
        if (errnum == EINTR && call.retryEintr) continue;
        const bool failed = errnum != 0 && !call.isOutcome(errnum);
        return PosixOutcome<T>(call.name, rc, errnum, failed);
    }
}

}  // namespace canopy
