// canopy-soak's command line: the options of a soak run and their parsing
// (docs/operations.md, "Soak runs").
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace canopy::soak {

struct Options {
    double durationS = 150;
    std::filesystem::path output;
    std::string source = "sim";     // "sim" or "dc1394"
    std::filesystem::path simPath;  // a canopy-sim --raw folder; empty: rendered into output
    int widthPx = 640;              // the Bumblebee2's resolution, as the vehicle runs it
    int heightPx = 480;
    double fps = 15;
    // The deadline (service.deadline_ms). Default (-1 until parsed): the
    // shipped one, service::kDefaultDeadlineMs, which the camera path at
    // 640x480 meets with its full-speed Format7 transfer.
    double deadlineMs = -1;
    double watchdogS = 2.0;
    double restartS = 1.0;
    int startLimitBurst = 5;
    double startLimitIntervalS = 120;
    std::string faults;  // "" = default schedule
    double cycleS = 0;   // default schedule repeats every cycleS (0: spread once)
    int64_t memoryMb = 1024;
    int domainId = -1;  // -1: from the pid
    std::string binDir;
    std::string guid;
    std::filesystem::path calibration;
    double mountHeightM = 0.9;
    double mountPitchDeg = -12;
    bool interactive = false;
    bool noReport = false;
    // false: the daemon's thread table as the unit runs it (capture FIFO 80
    // on CPU 0, perception FIFO 70 on CPU 1, mlockall). true: every thread
    // SCHED_OTHER, unpinned, pageable (a box without CAP_SYS_NICE).
    bool normalScheduling = false;
    double tolerancePct = 0;  // CheckLimits::tolerancePct
};

// Parses argv into `o` (`binDir` defaults to `defaultBinDir`). nullopt: run
// the soak; otherwise the exit code (0 after --help or --version, 2 after
// a bad command line, with the message printed).
std::optional<int> parseOptions(int argc, const char* const* argv, const std::string& defaultBinDir,
                                Options& o);

}  // namespace canopy::soak
