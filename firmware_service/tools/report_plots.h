// canopy-report's plots (PNG, drawn on report_canvas): per stage a latency
// histogram, the deadline misses over time, and for a soak log the latency
// of every map and canopyd's RSS over the soak (docs/operations.md).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "report_data.h"

namespace canopy::report {

// Writes into `dir` (which exists): hist-<stage>.png per stage of `all` and
// timeline-misses.png (when `all` is not null: some deadline report was
// given), and per soak log timeline-latency.png and rss.png (numbered
// -1, -2, ... when there are several). Empty on success, else what failed.
std::string writePlots(const std::filesystem::path& dir, const Report* all,
                       const std::vector<SoakLogData>& soaks);

}  // namespace canopy::report
