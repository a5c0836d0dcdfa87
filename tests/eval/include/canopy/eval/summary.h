// The acceptance figures over many scored sequences: each figure's pooled
// value, its median, its 10th-percentile sequence and its worst sequence,
// read from canopy-eval/1 JSON documents (one per sequence, one pooled).
// The one table of figures lives in summary.cpp (kFigures).
//
// Offline code: allocates freely, never throws.
#pragma once

#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "canopy/common/result.h"

namespace canopy::eval {

// One acceptance figure: where it is in canopy-eval/1 JSON and which way is better.
struct Figure {
    const char* name;  // e.g. "ground.tpr@10m"
    bool higherIsBetter;
    bool isFraction;  // printed in percent; else as is (false trunks per frame)
};

const std::vector<Figure>& acceptanceFigures();

// One scored document: its label (e.g. "random-4711") and each figure's value
// (NaN when undefined or absent: a sequence without water has no water TPR).
struct ScoredDocument {
    std::string label;
    std::filesystem::path path;
    std::vector<double> values;  // in acceptanceFigures() order
};

Result<ScoredDocument> readScoredDocument(const std::filesystem::path& path,
                                          const std::string& label);

// Per figure over the sequences with a defined value. The 10th-percentile
// sequence is the nearest-rank one counted from the bad end (rank
// ceil(0.1 n)): with 10 sequences the worst, with 60 the 6th worst.
struct FigureSummary {
    double pooled = 0.0;
    double median = 0.0;
    double p10 = 0.0;
    std::string p10Label;
    double worst = 0.0;
    std::string worstLabel;
    int sequences = 0;  // with a defined value
};

inline constexpr double kPercentileFraction = 0.1;
std::vector<FigureSummary> summarize(const std::vector<ScoredDocument>& sequences,
                                     const ScoredDocument* pooled);

void printSummary(std::ostream& out, const std::vector<FigureSummary>& summary,
                  size_t sequenceCount);
// One row per sequence: label, json, then every figure (empty when undefined).
Status writeSequenceTable(const std::filesystem::path& path,
                          const std::vector<ScoredDocument>& sequences);

}  // namespace canopy::eval
