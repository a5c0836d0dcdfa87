// canopyd's STATUS= text (sd_notify), parsed once into named fields.
//
// The daemon sends a human-readable status line: every status interval a
// counters line ("fps=15.0 e2e_p99=41.2ms misses=0 drops=0 faults=0
// source=running ..."), and event lines ("STALLED stage=perception (...)",
// "reload rejected: FILE:LINE:COL ...", "start-up failed: ...").
// canopy-soak reads it here, from key=value tokens, and logs the counters
// as a structured `status` record; nothing else reads the text.
#pragma once

#include <cstdint>
#include <string>

namespace canopy::soak {

struct DaemonStatus {
    std::string text;  // as sent, without "STATUS="
    // A periodic counters line: the fields below are set (all of them, or
    // this is false and they are 0 / "").
    bool counters = false;
    double fps = 0;
    double e2eP99Ms = 0;          // end-to-end p99 since start
    uint64_t misses = 0;          // deadline misses since that process started
    uint64_t drops = 0;           // frames dropped, every cause
    uint64_t faults = 0;          // source faults
    std::string source;           // the source's state: "running", "lost", ...
    std::string stalled;          // "STALLED stage=A,B": "A,B" ("" when not stalled)
    bool reloadRejected = false;  // "reload rejected: ..."

    // True when `stage` is one of the stalled stages.
    bool stalledIn(const std::string& stage) const;
};

DaemonStatus parseDaemonStatus(const std::string& text);

}  // namespace canopy::soak
