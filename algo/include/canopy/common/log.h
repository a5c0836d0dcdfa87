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

using LogSink = void (*)(LogLevel level, const char* category, const char* message);

namespace detail {
inline void stderrSink(LogLevel level, const char* category, const char* message) {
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

inline void logMessage(LogLevel level, const char* category, const std::string& message) {
    detail::logSink()(level, category, message.c_str());
}

}  // namespace canopy
