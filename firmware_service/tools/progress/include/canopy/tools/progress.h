// Progress of a long-running offline tool on stderr: "frames 120/1000
// 12.0/s ETA 73 s", redrawn in place at most kProgressIntervalNs apart and
// ended with a newline. Quiet unless both stdout and stderr are terminals
// (scripts, ctest and pipes see no progress), and quiet for a run that ends
// before the first interval. Rate and ETA come from the average since start.
//
// Used by canopy-sim, canopy-replay, canopy-record and canopy-eval; one
// meter per loop, on the thread that runs the loop. Header-only (interface
// library canopy_tool_progress).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <utility>

#include <time.h>
#include <unistd.h>

namespace canopy::tools {

// At most four redraws a second: readable, and free next to a frame's work.
inline constexpr int64_t kProgressIntervalNs = 250'000'000;
inline constexpr double kNsPerS = 1e9;

// "frames 120/1000 12.0/s ETA 73 s"; before any rate is known "ETA ? s".
inline std::string formatProgress(const std::string& unit, int done, int total, int64_t elapsedNs) {
    const double rate =
        elapsedNs > 0 ? static_cast<double>(done) * kNsPerS / static_cast<double>(elapsedNs) : 0.0;
    char text[128];
    if (rate > 0.0) {
        const double etaS = static_cast<double>(total > done ? total - done : 0) / rate;
        std::snprintf(text, sizeof text, "%s %d/%d %.1f/s ETA %.0f s", unit.c_str(), done, total,
                      rate, std::round(etaS));
    } else {
        std::snprintf(text, sizeof text, "%s %d/%d %.1f/s ETA ? s", unit.c_str(), done, total,
                      rate);
    }
    return text;
}

class ProgressMeter {
  public:
    using Clock = std::function<int64_t()>;                // monotonic ns
    using Sink = std::function<void(const std::string&)>;  // writes the text as given

    // A meter for `total` items of `unit` with an injected clock and sink;
    // `enabled` false makes every call a no-op (tests, pipes).
    ProgressMeter(std::string unit, int total, bool enabled, Clock clock, Sink sink)
        : unit_(std::move(unit)),
          total_(total),
          enabled_(enabled),
          clock_(std::move(clock)),
          sink_(std::move(sink)),
          startNs_(enabled_ ? clock_() : 0),
          lastNs_(startNs_) {}

    // The tools' meter: monotonic clock, stderr, enabled only on a terminal.
    ProgressMeter(std::string unit, int total)
        : ProgressMeter(std::move(unit), total, onTerminal(), monotonicNs, writeStderr) {}
    static ProgressMeter forTerminal(std::string unit, int total) {
        return ProgressMeter(std::move(unit), total);
    }

    // `done` items finished; redraws when kProgressIntervalNs passed since
    // the last draw (or the start).
    void update(int done) {
        if (!enabled_) return;
        done_ = done;
        const int64_t nowNs = clock_();
        if (nowNs - lastNs_ < kProgressIntervalNs) return;
        lastNs_ = nowNs;
        draw(nowNs);
    }

    // Draws the final figures and the newline, once, if anything was drawn.
    void finish() {
        if (!enabled_ || !drawn_ || finished_) return;
        finished_ = true;
        draw(clock_());
        sink_("\n");
    }

    ~ProgressMeter() { finish(); }
    // Not copied or moved: forTerminal() returns by guaranteed elision.
    ProgressMeter(const ProgressMeter&) = delete;
    ProgressMeter& operator=(const ProgressMeter&) = delete;

  private:
    void draw(int64_t nowNs) {
        // "\r" returns to the line start; "\033[K" clears what a longer
        // previous line left.
        sink_("\r" + formatProgress(unit_, done_, total_, nowNs - startNs_) + "\033[K");
        drawn_ = true;
    }

    static bool onTerminal() { return isatty(STDOUT_FILENO) == 1 && isatty(STDERR_FILENO) == 1; }

    static int64_t monotonicNs() {
        timespec ts{};
        clock_gettime(CLOCK_MONOTONIC, &ts);
        return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
    }

    static void writeStderr(const std::string& text) {
        std::fputs(text.c_str(), stderr);
        std::fflush(stderr);
    }

    std::string unit_;
    int total_;
    bool enabled_;
    Clock clock_;
    Sink sink_;
    int64_t startNs_;
    int64_t lastNs_;
    int done_ = 0;
    bool drawn_ = false;
    bool finished_ = false;
};

}  // namespace canopy::tools
