// Result and error types shared by every Canopy library.
//
// Start-up code (config, calibration, file readers) returns Result<T>, whose
// error carries a human-readable message naming what failed and where.
// Frame-path code never builds strings: it returns a FrameStatus code and
// counts it (see style.md, "Errors and logs").
#pragma once

#include <string>
#include <utility>
#include <variant>

namespace canopy {

// A failure at a start-up edge. `message` names the file, key or resource.
struct Error {
    std::string message;
};

// Value-or-error, in the spirit of std::expected (C++23, not in GCC 12).
template <typename T>
class [[nodiscard]] Result {
  public:
    Result(T value) : storage_(std::move(value)) {}      // NOLINT(google-explicit-constructor)
    Result(Error error) : storage_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

    bool ok() const { return std::holds_alternative<T>(storage_); }
    explicit operator bool() const { return ok(); }

    T& value() & { return std::get<T>(storage_); }
    const T& value() const& { return std::get<T>(storage_); }
    T&& value() && { return std::get<T>(std::move(storage_)); }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }
    T& operator*() & { return value(); }
    const T& operator*() const& { return value(); }

    const Error& error() const { return std::get<Error>(storage_); }

  private:
    std::variant<T, Error> storage_;
};

// Result of an operation with no value.
class [[nodiscard]] Status {
  public:
    Status() = default;
    Status(Error error)
        : error_(std::move(error)), ok_(false) {}  // NOLINT(google-explicit-constructor)
    static Status success() { return {}; }

    bool ok() const { return ok_; }
    explicit operator bool() const { return ok_; }
    const Error& error() const { return error_; }

  private:
    Error error_;
    bool ok_ = true;
};

// Outcome of one frame-path step. No strings, no allocation.
enum class FrameStatus {
    kOk,
    kEndOfStream,    // the source has no more frames (replay without loop)
    kTimeout,        // nothing arrived within the poll timeout
    kSourceFault,    // missing/corrupt/mis-sized frame: counted, frame skipped
    kBadInput,       // input image has the wrong size or type
    kNotConfigured,  // called before successful configuration
};

inline const char* toString(FrameStatus status) {
    switch (status) {
        case FrameStatus::kOk:
            return "ok";
        case FrameStatus::kEndOfStream:
            return "end-of-stream";
        case FrameStatus::kTimeout:
            return "timeout";
        case FrameStatus::kSourceFault:
            return "source-fault";
        case FrameStatus::kBadInput:
            return "bad-input";
        case FrameStatus::kNotConfigured:
            return "not-configured";
    }
    return "unknown";
}

}  // namespace canopy
