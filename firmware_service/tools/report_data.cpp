// canopy-report's shared statistics (report_data.h).
#include "report_data.h"

#include <algorithm>
#include <cmath>

#include "canopy/common/stages.h"

namespace canopy::report {

double SoakFault::windowEndS() const {
    return recoveredS >= 0 ? recoveredS : std::max(endS, startS) + boundS;
}

int stageRank(const std::string& name) {
    const auto endToEnd = static_cast<int>(canopy::stageIndex(canopy::Stage::kEndToEnd));
    for (const canopy::StageInfo& stage : canopy::kStages) {
        if (name != stage.name) continue;
        const auto rank = static_cast<int>(canopy::stageIndex(stage.stage));
        return rank == endToEnd ? endToEnd + 1 : rank;
    }
    return endToEnd;
}

double percentileMs(const std::map<double, double>& bins, double q, double maxMs) {
    double total = 0;
    for (const auto& [edge, count] : bins) total += count;
    if (total <= 0) return 0;
    const double rank = std::ceil(q * total);
    double seen = 0;
    for (const auto& [edge, count] : bins) {
        seen += count;
        if (seen >= rank) return std::min(edge, maxMs);
    }
    return maxMs;
}

double sortedPercentile(std::vector<double> v, double q) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    const auto rank = static_cast<size_t>(std::ceil(q * static_cast<double>(v.size())));
    return v[std::min(v.size() - 1, rank > 0 ? rank - 1 : 0)];
}

std::vector<double> mapLatenciesMs(const SoakLogData& d) {
    std::vector<double> lat;
    lat.reserve(d.maps.size());
    for (const auto& m : d.maps) lat.push_back(m.latMs);
    return lat;
}

}  // namespace canopy::report
