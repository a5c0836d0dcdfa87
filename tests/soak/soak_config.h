// canopy-soak's canopyd config: the TOML the supervised daemon runs, written
// from the soak's options and changed by the faults (a new sim schedule per
// start, the reloadable key sighup-good changes, the [test] stall of
// perception-stall, a corrupt file for corrupt-config).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>

#include "soak_options.h"

namespace canopy::soak {

class DaemonConfig {
  public:
    DaemonConfig(const Options& o, std::filesystem::path file, std::filesystem::path reportsDir,
                 bool lockMemory)
        : o_(o),
          file_(std::move(file)),
          reportsDir_(std::move(reportsDir)),
          lockMemory_(lockMemory) {}

    // The config text; `forStart` leaves out the [test] stall (a start
    // never stalls, the stall comes with a reload).
    std::string text(bool forStart) const;
    // Replaces the file atomically (written beside it, renamed).
    void write(const std::string& text) const;
    void writeForStart() const { write(text(true)); }
    void writeCorrupt() const;

    const std::filesystem::path& file() const { return file_; }

    // The fault-driven parts, kept until changed.
    void setSimFaults(std::string schedule) { simFaults_ = std::move(schedule); }
    const std::string& simFaults() const { return simFaults_; }
    void applyGoodReload() { goodReloadApplied_ = true; }  // sighup-good, for the rest of the run
    void setStall(int64_t frame) {
        stallInConfig_ = true;
        stallFrame_ = frame;
    }
    void clearStall() { stallInConfig_ = false; }
    int64_t stallFrame() const { return stallFrame_; }

  private:
    const Options& o_;
    std::filesystem::path file_;
    std::filesystem::path reportsDir_;
    bool lockMemory_;
    std::string simFaults_;           // source.camera.sim_faults of this start
    bool goodReloadApplied_ = false;  // uniqueness_ratio_pct 10 -> 15
    bool stallInConfig_ = false;      // [test] stall_frame / stall_ms in reloads
    int64_t stallFrame_ = -1;
};

// The perception-stall fault's stall: this many watchdog periods.
inline constexpr double kStallWatchdogFactor = 3;

}  // namespace canopy::soak
