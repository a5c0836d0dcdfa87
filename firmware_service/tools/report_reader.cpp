// canopy-report's reader (report_reader.h).
#include "report_reader.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace canopy::report {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;  // keeps the report's stage order

// Typed fields of one JSON object by dotted key. The strict accessors
// remember the first problem, so one message names the file and the key;
// the `...Or` accessors give the fallback for an absent or mistyped field
// (soak log records, whose fields grew over time).
class Fields {
  public:
    Fields(const Json& root, std::string where) : root_(root), where_(std::move(where)) {}

    const Json* find(const Json& from, const std::string& dotted, const std::string& shown) {
        const Json* node = &from;
        std::stringstream parts(dotted);
        for (std::string part; std::getline(parts, part, '.');) {
            if (!node->is_object() || !node->contains(part)) {
                fail("missing key '" + shown + "'");
                return nullptr;
            }
            node = &(*node)[part];
        }
        return node;
    }
    double number(const std::string& key) { return numberIn(root_, key, key); }
    // A top-level key newer daemons write: `fallback` when absent, an error when not a number.
    double optionalNumber(const std::string& key, double fallback) {
        return root_.contains(key) ? number(key) : fallback;
    }
    double numberIn(const Json& from, const std::string& key, const std::string& shown) {
        const Json* n = find(from, key, shown);
        if (n && !n->is_number()) fail("key '" + shown + "' is not a number");
        return n && n->is_number() ? n->get<double>() : 0.0;
    }
    std::string text(const std::string& key) { return textIn(root_, key, key); }
    std::string textIn(const Json& from, const std::string& key, const std::string& shown) {
        const Json* n = find(from, key, shown);
        if (n && !n->is_string()) fail("key '" + shown + "' is not a string");
        return n && n->is_string() ? n->get<std::string>() : std::string();
    }
    double numberOr(const char* key, double fallback = 0) const {
        const auto it = root_.find(key);
        return it != root_.end() && it->is_number() ? it->get<double>() : fallback;
    }
    std::string textOr(const char* key, const std::string& fallback = {}) const {
        const auto it = root_.find(key);
        return it != root_.end() && it->is_string() ? it->get<std::string>() : fallback;
    }
    void fail(const std::string& why) {
        if (error_.empty()) error_ = where_ + ": " + why;
    }
    const std::string& error() const { return error_; }
    bool ok() const { return error_.empty(); }

  private:
    const Json& root_;
    std::string where_;
    std::string error_;
};

// ---- deadline reports -----------------------------------------------------------

void readStage(Fields& in, const std::string& name, const Json& node, StageStats& s) {
    const std::string at = "stages." + name + ".";
    s.name = name;
    s.count = in.numberIn(node, "count", at + "count");
    s.p50Ms = in.numberIn(node, "p50_ms", at + "p50_ms");
    s.p99Ms = in.numberIn(node, "p99_ms", at + "p99_ms");
    s.p999Ms = in.numberIn(node, "p999_ms", at + "p999_ms");
    s.maxMs = in.numberIn(node, "max_ms", at + "max_ms");
    const Json* bins = in.find(node, "histogram", at + "histogram");
    if (!bins) return;
    if (!bins->is_array()) return in.fail("key '" + at + "histogram' is not an array");
    for (const auto& bin : *bins) {
        if (!bin.is_array() || bin.size() != 2 || !bin[0].is_number() || !bin[1].is_number()) {
            return in.fail("key '" + at + "histogram' has a bin that is not [upper_ms, count]");
        }
        s.histogram[bin[0].get<double>()] += bin[1].get<double>();
    }
}

void readStages(Fields& in, const Json& root, Report& r) {
    const Json* stages = in.find(root, "stages", "stages");
    if (!stages) return;
    if (!stages->is_object()) return in.fail("key 'stages' is not an object");
    if (!stages->contains(kEndToEnd)) return in.fail("missing key 'stages.end_to_end'");
    for (const auto& [name, node] : stages->items()) {
        StageStats s;
        readStage(in, name, node, s);
        r.stages.push_back(std::move(s));
    }
    std::stable_sort(r.stages.begin(), r.stages.end(),
                     [](const StageStats& a, const StageStats& b) {
                         return stageRank(a.name) < stageRank(b.name);
                     });
}

void readMissEvents(Fields& in, const Json& root, Report& r) {
    const Json* events = in.find(root, "miss_events", "miss_events");
    if (!events) return;
    if (!events->is_array()) return in.fail("key 'miss_events' is not an array");
    for (size_t i = 0; i < events->size() && in.ok(); ++i) {
        const std::string at = "miss_events[" + std::to_string(i) + "].";
        const Json& e = (*events)[i];
        MissEvent m;
        m.frame = in.numberIn(e, "frame", at + "frame");
        m.tS = in.numberIn(e, "t_s", at + "t_s");
        m.endToEndMs = in.numberIn(e, "end_to_end_ms", at + "end_to_end_ms");
        m.latenessMs = in.numberIn(e, "lateness_ms", at + "lateness_ms");
        m.stage = in.textIn(e, "stage", at + "stage");
        m.stageMs = in.numberIn(e, "stage_ms", at + "stage_ms");
        r.missEvents.push_back(m);
    }
}

void readCounters(Fields& in, Report& r) {
    r.reason = in.text("reason");
    r.startedUtc = in.text("started_utc");
    r.sensorId = in.number("sensor_id");
    r.configFile = in.text("config_file");
    r.durationS = in.number("duration_s");
    r.periodMs = in.number("frame_period_ms");
    r.deadlineMs = in.optionalNumber("deadline_ms", r.periodMs);
    r.fps = in.number("fps");
    r.captured = in.number("frames.captured");
    r.processed = in.number("frames.processed");
    r.published = in.number("frames.published");
    r.badInput = in.number("frames.bad_input");
    r.publishFailures = in.number("frames.publish_failures");
    r.dropsNoFrameSlot = in.number("drops.no_frame_slot");
    r.dropsNoMapSlot = in.number("drops.no_map_slot");
    r.dropsStale = in.number("drops.stale");
    r.misses = in.number("deadline_misses");
    r.sourceKind = in.text("source.kind");
    r.sourceState = in.text("source.state");
    r.sourceFaults = in.number("source.faults");
    r.sourceTimeouts = in.number("source.timeouts");
    r.sourceSkipped = in.number("source.skipped");
}

// ---- soak logs ------------------------------------------------------------------

void readSoakStart(const Fields& j, SoakLogData& d) {
    d.source = j.textOr("source");
    d.durationS = j.numberOr("duration_s");
    d.fps = j.numberOr("fps");
    d.deadlineMs = j.numberOr("deadline_ms", d.fps > 0 ? 1000.0 / d.fps : 0.0);
    d.utc = j.textOr("utc");
}

SoakFault readSoakFault(const Fields& j) {
    return {j.textOr("kind"),
            j.textOr("result"),
            j.textOr("detected_by"),
            j.textOr("note"),
            j.numberOr("at_s"),
            j.numberOr("start_s", -1),
            j.numberOr("end_s", -1),
            j.numberOr("recovered_s", -1),
            j.numberOr("recovery_s", -1),
            j.numberOr("bound_s")};
}

void readSoakRecord(const Fields& j, SoakLogData& d) {
    const std::string type = j.textOr("type");
    if (type == "map") {
        d.maps.push_back({j.numberOr("t"), j.numberOr("lat_ms"),
                          static_cast<int>(j.numberOr("run")), j.numberOr("seq")});
    } else if (type == "miss") {
        d.misses.push_back({j.numberOr("t"), j.numberOr("late_ms")});
    } else if (type == "proc") {
        d.procs.push_back({j.numberOr("t"), j.numberOr("rss_kb"), j.numberOr("fds")});
    } else if (type == "state" && j.textOr("state") == "starting") {
        d.startsS.push_back(j.numberOr("t"));
    } else if (type == "fault_result") {
        d.faults.push_back(readSoakFault(j));
    } else if (type == "status") {
        // The daemon's counters (canopy-soak's record of each STATUS= line):
        // totals since that process started, so the last one per run counts.
        d.lastCounters[static_cast<int>(j.numberOr("run"))] = {j.numberOr("misses"),
                                                               j.numberOr("drops")};
    } else if (type == "platform_summary") {
        d.platform = j.textOr("text");
    } else if (type == "check") {
        d.checks.push_back(j.textOr("result") + " " + j.textOr("name") + ": " + j.textOr("detail"));
    } else if (type == "end") {
        d.result = j.textOr("result");
        d.endS = j.numberOr("t");
        d.starts = j.numberOr("starts");
    }
}

}  // namespace

std::string loadReport(const fs::path& file, Report& r) {
    std::ifstream stream(file);
    if (!stream) return file.string() + ": cannot open";
    const Json root = Json::parse(stream, nullptr, /*allow_exceptions=*/false);
    if (root.is_discarded()) return file.string() + ": not valid JSON";
    if (!root.is_object()) return file.string() + ": not a JSON object";
    Fields in(root, file.string());
    if (const std::string schema = in.text("schema"); in.ok() && schema != kReportSchema) {
        return file.string() + ": schema '" + schema + "', expected '" + kReportSchema + "'";
    }
    r.file = file;
    readCounters(in, r);
    if (in.ok()) readStages(in, root, r);
    if (in.ok()) readMissEvents(in, root, r);
    return in.error();
}

bool isSoakLog(const fs::path& file) {
    std::ifstream in(file);
    std::string first;
    if (!std::getline(in, first)) return false;
    const Json j = Json::parse(first, nullptr, false);
    return j.is_object() && Fields(j, file.string()).textOr("schema") == kSoakLogSchema;
}

std::string loadSoakLog(const fs::path& file, SoakLogData& d) {
    std::ifstream in(file);
    if (!in) return file.string() + ": cannot open";
    d.file = file;
    int lineNo = 0;
    for (std::string line; std::getline(in, line);) {
        ++lineNo;
        if (line.empty()) continue;
        const Json j = Json::parse(line, nullptr, false);
        if (!j.is_object()) {
            // A soak killed mid-write leaves a partial last line: tolerated there only.
            if (in.peek() == EOF) break;
            return file.string() + ":" + std::to_string(lineNo) + ": not a JSON object";
        }
        const Fields record(j, file.string() + ":" + std::to_string(lineNo));
        if (lineNo == 1) {
            readSoakStart(record, d);
            continue;
        }
        readSoakRecord(record, d);
    }
    if (d.endS <= 0 && !d.maps.empty()) d.endS = d.maps.back().tS;
    return {};
}

}  // namespace canopy::report
