// canopy-report's reader: canopyd deadline reports (canopy-deadline-report/1)
// and canopy-soak logs (canopy-soak-log/1, one JSON record a line) into
// report_data.h's structs, through nlohmann_json and one field reader.
// Errors are returned as a message naming the file and the key (report) or
// the line (soak log); nothing is thrown for bad input.
#pragma once

#include <filesystem>
#include <string>

#include "report_data.h"

namespace canopy::report {

inline constexpr const char* kReportSchema = "canopy-deadline-report/1";
inline constexpr const char* kSoakLogSchema = "canopy-soak-log/1";

// Empty on success, else "FILE: missing key 'frames.published'" and the like.
std::string loadReport(const std::filesystem::path& file, Report& r);

// True when the file's first line is a canopy-soak log start record.
bool isSoakLog(const std::filesystem::path& file);
// Empty on success, else "FILE:LINE: not a JSON object". A partial last
// line (a soak killed mid-write) is tolerated.
std::string loadSoakLog(const std::filesystem::path& file, SoakLogData& d);

}  // namespace canopy::report
