// canopyd's STATUS= text parsed into named fields (daemon_status.h).
#include "daemon_status.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string_view>
#include <vector>

namespace canopy::soak {
namespace {

// The leading key=value tokens of `text`, up to the first token that is
// not one (the free text of a state detail or a reload message).
std::map<std::string, std::string> leadingPairs(const std::vector<std::string>& tokens) {
    std::map<std::string, std::string> pairs;
    for (const auto& token : tokens) {
        const size_t eq = token.find('=');
        if (eq == std::string::npos || eq == 0) break;
        pairs.emplace(token.substr(0, eq), token.substr(eq + 1));
    }
    return pairs;
}

std::vector<std::string> splitSpaces(const std::string& text) {
    std::vector<std::string> tokens;
    std::istringstream in(text);
    for (std::string token; in >> token;) tokens.push_back(token);
    return tokens;
}

// `value` as a finite number followed by exactly `unit` ("" for none).
bool readNumber(const std::string& value, const char* unit, double& out) {
    char* end = nullptr;
    errno = 0;
    out = std::strtod(value.c_str(), &end);
    return end != value.c_str() && errno == 0 && std::isfinite(out) && std::string(end) == unit;
}

bool readCount(const std::string& value, uint64_t& out) {
    if (value.empty() || value.find_first_not_of("0123456789") != std::string::npos) return false;
    char* end = nullptr;
    errno = 0;
    out = std::strtoull(value.c_str(), &end, 10);
    return errno == 0 && *end == '\0';
}

// The counters of a "fps=... source=..." line; false when one is missing or malformed.
bool readCounters(const std::map<std::string, std::string>& pairs, DaemonStatus& s) {
    const auto at = [&pairs](const char* key) {
        const auto it = pairs.find(key);
        return it == pairs.end() ? std::string() : it->second;
    };
    const std::string source = at("source");
    if (source.empty()) return false;
    s.source = source;
    return readNumber(at("fps"), "", s.fps) && readNumber(at("e2e_p99"), "ms", s.e2eP99Ms) &&
           readCount(at("misses"), s.misses) && readCount(at("drops"), s.drops) &&
           readCount(at("faults"), s.faults);
}

// The value of "stage=" in the token after "STALLED", anywhere in the line.
std::string stalledStages(const std::vector<std::string>& tokens) {
    constexpr std::string_view kStage = "stage=";
    for (size_t i = 0; i + 1 < tokens.size(); ++i) {
        if (tokens[i] == "STALLED" && tokens[i + 1].starts_with(kStage))
            return tokens[i + 1].substr(kStage.size());
    }
    return {};
}

}  // namespace

bool DaemonStatus::stalledIn(const std::string& stage) const {
    std::istringstream list(stalled);
    for (std::string s; std::getline(list, s, ',');) {
        if (s == stage) return true;
    }
    return false;
}

DaemonStatus parseDaemonStatus(const std::string& text) {
    DaemonStatus s;
    s.text = text;
    const std::vector<std::string> tokens = splitSpaces(text);
    s.reloadRejected = text.starts_with("reload rejected");
    s.stalled = stalledStages(tokens);
    if (!tokens.empty() && tokens.front().starts_with("fps=")) {
        DaemonStatus withCounters = s;
        withCounters.counters = readCounters(leadingPairs(tokens), withCounters);
        if (withCounters.counters) return withCounters;
    }
    return s;
}

}  // namespace canopy::soak
