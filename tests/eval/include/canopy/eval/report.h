// canopy-eval output: the readable text tables and the JSON document
// (schema in tests/eval/README.md).
#pragma once

#include <filesystem>
#include <ostream>
#include <vector>

#include "canopy/common/result.h"
#include "canopy/eval/middlebury.h"
#include "canopy/eval/sequence_eval.h"

namespace canopy::eval {

void printSequenceReport(std::ostream& out, const SequenceEvaluator& evaluator);
Status writeSequenceJson(const std::filesystem::path& path, const SequenceEvaluator& evaluator);

// One scored Middlebury scene with the facts the report shows.
struct MiddleburyEntry {
    MiddleburyScore score;
    double scale = 0.0;
    int maxDisparityPx = 0;
};

void printMiddleburyReport(std::ostream& out, const std::vector<MiddleburyEntry>& entries);
Status writeMiddleburyJson(const std::filesystem::path& path, const std::filesystem::path& root,
                           const std::vector<MiddleburyEntry>& entries);

}  // namespace canopy::eval
