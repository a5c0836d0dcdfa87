// Acceptance figures over scored sequences (summary.h).
#include "canopy/eval/summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>

#include <nlohmann/json.hpp>

#include "canopy/eval/stats.h"

namespace canopy::eval {

namespace {

using Json = nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPercent = 100.0;

// Where a figure is: keys from the document root; a "@M" step picks, in an
// array, the element whose max_range_m is M.
struct FigurePath {
    Figure figure;
    std::vector<std::string> steps;
};

// The one table of acceptance figures (issue 21's targets).
const std::vector<FigurePath>& figurePaths() {
    static const std::vector<FigurePath> paths = {
        {{"ground.tpr@10m", true, true}, {"classes", "ground", "within", "@10", "tpr"}},
        {{"ground.fpr@10m", false, true}, {"classes", "ground", "within", "@10", "fpr"}},
        {{"trunk.tpr@7m", true, true}, {"classes", "trunk", "within", "@7", "tpr"}},
        {{"trunk.fpr@7m", false, true}, {"classes", "trunk", "within", "@7", "fpr"}},
        {{"water.tpr@7m", true, true}, {"classes", "water", "within", "@7", "tpr"}},
        {{"water.fpr@7m", false, true}, {"classes", "water", "within", "@7", "fpr"}},
        {{"obstacle.tpr@7m", true, true}, {"classes", "obstacle", "within", "@7", "tpr"}},
        {{"obstacle.fpr@7m", false, true}, {"classes", "obstacle", "within", "@7", "fpr"}},
        {{"hazard_recall@7m", true, true}, {"confusion", "within", "@7", "hazard_recall"}},
        {{"obstacle_as_trunk@7m", false, true}, {"confusion", "within", "@7", "obstacle_as_trunk"}},
        {{"obstacle_as_obstacle@7m", true, true},
         {"confusion", "within", "@7", "obstacle_as_obstacle"}},
        {{"ground_as_hazard@10m", false, true}, {"confusion", "within", "@10", "ground_as_hazard"}},
        {{"trunks.recall", true, true}, {"trunks", "recall"}},
        {{"trunks.false_per_frame", false, false}, {"trunks", "false_trunks_per_frame"}},
        {{"trunks.diameter_error", false, true}, {"trunks", "median_diameter_rel_error"}},
        {{"obstacles.recall@5m", true, true}, {"objects", "obstacles", "@5", "recall"}},
        {{"obstacles.recall@7m", true, true}, {"objects", "obstacles", "@7", "recall"}},
        {{"negative.recall@5m", true, true}, {"objects", "negative_obstacles", "@5", "recall"}},
    };
    return paths;
}

double valueAt(const Json& root, const std::vector<std::string>& steps) {
    const Json* node = &root;
    for (const auto& step : steps) {
        if (!step.empty() && step.front() == '@') {
            if (!node->is_array()) return kNaN;
            const double wanted = std::stod(step.substr(1));
            const Json* found = nullptr;
            for (const auto& item : *node) {
                const auto it = item.find("max_range_m");
                if (it != item.end() && it->is_number() && it->get<double>() == wanted) {
                    found = &item;
                }
            }
            if (found == nullptr) return kNaN;
            node = found;
            continue;
        }
        if (!node->is_object()) return kNaN;
        const auto it = node->find(step);
        if (it == node->end()) return kNaN;
        node = &*it;
    }
    return node->is_number() ? node->get<double>() : kNaN;
}

std::string shown(double value, const Figure& figure) {
    char text[32];
    if (std::isnan(value)) return "-";
    if (figure.isFraction) {
        std::snprintf(text, sizeof(text), "%.1f", value * kPercent);
    } else {
        std::snprintf(text, sizeof(text), "%.3f", value);
    }
    return text;
}

}  // namespace

const std::vector<Figure>& acceptanceFigures() {
    static const std::vector<Figure> figures = [] {
        std::vector<Figure> out;
        for (const auto& path : figurePaths()) out.push_back(path.figure);
        return out;
    }();
    return figures;
}

Result<ScoredDocument> readScoredDocument(const std::filesystem::path& path,
                                          const std::string& label) {
    std::ifstream file(path);
    if (!file) return Error{path.string() + ": cannot open"};
    const Json json = Json::parse(file, nullptr, false);
    if (json.is_discarded()) return Error{path.string() + ": not valid JSON"};
    if (!json.is_object() || json.value("schema", "") != "canopy-eval/1" ||
        json.value("mode", "") != "sequence") {
        return Error{path.string() + ": not a canopy-eval/1 sequence document"};
    }
    ScoredDocument document{label, path, {}};
    for (const auto& figurePath : figurePaths())
        document.values.push_back(valueAt(json, figurePath.steps));
    return document;
}

std::vector<FigureSummary> summarize(const std::vector<ScoredDocument>& sequences,
                                     const ScoredDocument* pooled) {
    std::vector<FigureSummary> out;
    const auto& figures = acceptanceFigures();
    for (size_t f = 0; f < figures.size(); ++f) {
        FigureSummary summary;
        summary.pooled = pooled != nullptr ? pooled->values[f] : kNaN;
        std::vector<std::pair<double, std::string>> defined;  // bad end first
        for (const auto& sequence : sequences) {
            if (!std::isnan(sequence.values[f]))
                defined.emplace_back(sequence.values[f], sequence.label);
        }
        const bool higher = figures[f].higherIsBetter;
        std::stable_sort(defined.begin(), defined.end(), [higher](const auto& a, const auto& b) {
            return higher ? a.first < b.first : a.first > b.first;
        });
        summary.sequences = static_cast<int>(defined.size());
        summary.median = summary.p10 = summary.worst = kNaN;
        if (!defined.empty()) {
            std::vector<double> values;
            for (const auto& [value, label] : defined) values.push_back(value);
            summary.median = median(values);
            const auto rank = static_cast<size_t>(std::max(
                1.0, std::ceil(kPercentileFraction * static_cast<double>(defined.size()))));
            summary.p10 = defined[rank - 1].first;
            summary.p10Label = defined[rank - 1].second;
            summary.worst = defined.front().first;
            summary.worstLabel = defined.front().second;
        }
        out.push_back(summary);
    }
    return out;
}

void printSummary(std::ostream& out, const std::vector<FigureSummary>& summary,
                  size_t sequenceCount) {
    const auto& figures = acceptanceFigures();
    char text[256];
    out << "Acceptance figures over " << sequenceCount
        << " sequence(s) (% unless per frame; p10: the 10th-percentile sequence from the bad "
           "end; n: sequences where defined)\n";
    std::snprintf(text, sizeof(text), "  %-24s %7s %7s %7s %-18s %7s %-18s %3s\n", "figure",
                  "pooled", "median", "p10", "(p10 sequence)", "worst", "(worst sequence)", "n");
    out << text;
    for (size_t f = 0; f < figures.size(); ++f) {
        const FigureSummary& s = summary[f];
        std::snprintf(text, sizeof(text), "  %-24s %7s %7s %7s %-18s %7s %-18s %3d\n",
                      figures[f].name, shown(s.pooled, figures[f]).c_str(),
                      shown(s.median, figures[f]).c_str(), shown(s.p10, figures[f]).c_str(),
                      s.p10Label.c_str(), shown(s.worst, figures[f]).c_str(), s.worstLabel.c_str(),
                      s.sequences);
        out << text;
    }
}

Status writeSequenceTable(const std::filesystem::path& path,
                          const std::vector<ScoredDocument>& sequences) {
    std::ofstream file(path);
    if (!file) return Error{path.string() + ": cannot write"};
    file << "sequence,json";
    for (const auto& figure : acceptanceFigures()) file << ',' << figure.name;
    file << '\n';
    char text[32];
    for (const auto& sequence : sequences) {
        file << sequence.label << ',' << sequence.path.string();
        for (double value : sequence.values) {
            file << ',';
            if (std::isnan(value)) continue;
            std::snprintf(text, sizeof(text), "%.6g", value);
            file << text;
        }
        file << '\n';
    }
    if (!file) return Error{path.string() + ": write failed"};
    return Status::success();
}

}  // namespace canopy::eval
