// Category logging for NON-real-time threads (start-up, supervisor, replay
// decoder, tools). Real-time threads never log: they count, and the
// supervisor reports the counters.
//
// Lines go to a process-wide sink; the default writes sd-daemon style
// "<N>category: message" to stderr, which journald turns into priorities.
#pragma once

#include <cstdio>
#include <string>

namespace canopy {

enum class LogLevel : int { kError = 3, kWarning = 4, kNotice = 5, kInfo = 6, kDebug = 7 };

// What a structured sink (the daemon's journald sink) attaches to a line;
// null members are left out. The default stderr sink ignores them.
struct LogFields {
    const char* messageId = nullptr;  // 32 hex digits, one per event kind (a catalog explains it)
    const char* stage = nullptr;      // the stage or thread concerned ("capture", "perception")
    const char* fault = nullptr;      // the fault kind ("camera_lost", "stall", ...)
};

using LogSink = void (*)(LogLevel level, const char* category, const char* message,
                         const LogFields& fields);

namespace detail {
inline void stderrSink(LogLevel level, const char* category, const char* message,
                       const LogFields& /*fields*/) {
    std::fprintf(stderr, "<%d>%s: %s\n", static_cast<int>(level), category, message);
    std::fflush(stderr);
}
inline LogSink& logSink() {
    static LogSink sink = &stderrSink;
    return sink;
}
}  // namespace detail

inline void setLogSink(LogSink sink) {
    detail::logSink() = sink ? sink : &detail::stderrSink;
}

inline void logMessage(LogLevel level, const char* category, const std::string& message,
                       const LogFields& fields = {}) {
    detail::logSink()(level, category, message.c_str(), fields);
}

}  // namespace canopy
