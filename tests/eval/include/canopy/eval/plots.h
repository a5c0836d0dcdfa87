// canopy-eval plots, drawn with OpenCV drawing functions only:
//   DIR/error_vs_range.png    FPR and FNR against distance, one panel per class
//   DIR/performance_10m.png   TP/FP/FN/TN rates per class within 10 m (bars)
#pragma once

#include <filesystem>

#include "canopy/common/result.h"
#include "canopy/eval/label_metrics.h"

namespace canopy::eval {

inline constexpr const char* kErrorPlotName = "error_vs_range.png";
inline constexpr const char* kPerformancePlotName = "performance_10m.png";
inline constexpr double kPerformancePlotRangeM = 10.0;

// Writes both plots into `dir` (created if needed). Errors name the file.
Status writePlots(const std::filesystem::path& dir, const LabelScorer& labels);

}  // namespace canopy::eval
