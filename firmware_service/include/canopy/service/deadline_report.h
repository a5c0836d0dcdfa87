// The deadline-miss report: JSON written on SIGUSR1 and at exit into the
// state directory. Schema: docs/deadline-report.md (schema id
// "canopy-deadline-report/1"). Supervisor thread only (allocates, does I/O).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "canopy/common/result.h"
#include "canopy/service/engine.h"

namespace canopy::service {

inline constexpr const char* kReportSchema = "canopy-deadline-report/1";

struct ReportContext {
    uint32_t sensorId = 0;
    std::string configFile;
    std::string sourceKind;
    int64_t startRealtimeNs = 0;
    int64_t startMonoNs = 0;
    int64_t framePeriodNs = 0;  // the source's frame period
    int64_t deadlineNs = 0;     // service.deadline_ms
    std::string reason;         // "exit", "sigusr1", ...
    bool allocationCounting = false;
    uint64_t watchdogPings = 0;
    uint64_t watchdogWithheld = 0;  // intervals where a stage made no progress
    uint64_t reloadsApplied = 0;
    uint64_t reloadsRejected = 0;
};

// Builds the report text (JSON).
std::string buildDeadlineReport(const Engine& engine, const ReportContext& context);

// Writes it atomically (temp file, fsync, rename) as
// <stateDir>/deadline-report-<sensor>-<UTC time>.json, then refreshes
// <stateDir>/deadline-report-latest.json the same way, so `latest` only
// ever holds a complete report. On failure the temp file is removed and the
// error names the file and the errno. Returns the path written.
Result<std::filesystem::path> writeDeadlineReport(const std::filesystem::path& stateDir,
                                                  const Engine& engine,
                                                  const ReportContext& context);

// Start-up (and --check-config): the state directory exists or can be
// made, and a file can be created and written in it. With
// `removeStaleTemps`, temp files left by a write cut short (a full disk, a
// kill) are removed; returns how many were.
Result<int> prepareStateDir(const std::filesystem::path& stateDir, bool removeStaleTemps);

}  // namespace canopy::service
