// canopyd's supervisor: start-up, signals (signalfd), the progress-gated
// systemd watchdog, STATUS= lines, health snapshots, config reload and the
// deadline-miss report. Runs on the process's main thread, which becomes
// the "supervisor" entry of the thread table.
#pragma once

#include <filesystem>
#include <string>

#include "canopy/service/config.h"

namespace canopy::service {

struct DaemonOptions {
    std::filesystem::path configFile;
    std::string stateDirOverride;   // --state-dir
    bool countAllocations = false;  // --count-allocations (needs the osrf interposer)
    bool allowTestKeys = false;     // --allow-test-keys: [test] fault injection (tests, soak)
};

// Runs the daemon until SIGTERM/SIGINT (or run_duration_s / exit_at_end).
// Returns the process exit code: 0 clean stop, 1 start-up failure.
int runDaemon(const DaemonOptions& options);

// canopyd --check-config: every check the daemon runs at start-up except
// opening the camera and DDS; 0 when the config would start.
int checkConfig(const DaemonOptions& options);

}  // namespace canopy::service
