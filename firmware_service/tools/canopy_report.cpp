// canopy-report: turns canopyd deadline reports (canopy-deadline-report/1,
// docs/deadline-report.md) into a summary a person reads in a minute and
// PNG plots.
//
//   canopy-report [SOAK-LOG.jsonl] REPORT.json... [--output DIR]
//
// A canopy-soak log (canopy-soak-log/1, tests/soak/) among the inputs adds a
// soak section: maps, fps, planner-side latency percentiles, misses inside
// and outside fault windows, each fault with its time to recover, RSS and
// open fds at start and end, the soak's checks; and DIR/timeline-latency.png
// (latency of every map over the soak, misses, fault windows and restarts
// marked) and DIR/rss.png (canopyd's RSS over the soak).
//
// Prints the summary to stdout. With --output also writes DIR/summary.txt,
// DIR/hist-<stage>.png (latency histogram per stage, from the report's bins)
// and DIR/timeline-misses.png (end-to-end latency of each deadline miss over
// time, deadline marked). Several reports: one section each, then a combined
// section whose percentiles come from the merged histograms; the timeline
// puts the runs one after the other (argument order). Reports of one run
// (same start, sensor and config: a SIGUSR1 snapshot and the exit report)
// are not added up: the latest stands for the run.
// Exit 0 ok, 1 a report is missing or malformed (the message names the file
// and the key), 2 usage.
#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;  // keeps the report's stage order

constexpr int kExitOk = 0;
constexpr int kExitData = 1;
constexpr int kExitUsage = 2;
constexpr const char* kSchema = "canopy-deadline-report/1";
constexpr const char* kEndToEnd = "end_to_end";
constexpr int kWorstMissesShown = 5;
constexpr double kPercent = 100.0;

struct Options {
    std::vector<fs::path> reports;
    fs::path output;
};

struct StageStats {
    std::string name;
    double count = 0;
    double p50Ms = 0, p99Ms = 0, p999Ms = 0, maxMs = 0;
    std::map<double, double> histogram;  // bin upper edge ms -> count
};

struct MissEvent {
    double frame = 0, tS = 0, endToEndMs = 0, latenessMs = 0, stageMs = 0;
    std::string stage;
};

struct Report {
    fs::path file;
    std::string reason, startedUtc, configFile;
    double sensorId = 0;
    double durationS = 0, periodMs = 0, fps = 0;
    double deadlineMs = 0;  // deadline_ms, else frame_period_ms (reports before issue 19)
    double captured = 0, processed = 0, published = 0, badInput = 0, publishFailures = 0;
    double dropsNoFrameSlot = 0, dropsNoMapSlot = 0, dropsStale = 0, misses = 0;
    std::string sourceKind, sourceState;
    double sourceFaults = 0, sourceTimeouts = 0, sourceSkipped = 0;
    std::vector<StageStats> stages;
    std::vector<MissEvent> missEvents;
    std::vector<double> runStartsS;  // combined: where each later run starts on the timeline
};

// Reads typed values by dotted key, remembering the first problem so one
// message names the file and the key.
class Reader {
  public:
    Reader(const Json& root, std::string file) : root_(root), file_(std::move(file)) {}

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
    void fail(const std::string& why) {
        if (error_.empty()) error_ = file_ + ": " + why;
    }
    const std::string& error() const { return error_; }
    bool ok() const { return error_.empty(); }

  private:
    const Json& root_;
    std::string file_;
    std::string error_;
};

void readStage(Reader& in, const std::string& name, const Json& node, StageStats& s) {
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

// Pipeline order for the table and plots; stages canopyd adds later sort
// just before end_to_end, in file order.
int stageRank(const std::string& name) {
    static const char* const kOrder[] = {"capture",      "queue_wait", "rectify", "disparity",
                                         "vdisparity",   "ground",     "labels",  "map",
                                         "publish_wait", "publish",    kEndToEnd};
    constexpr int kUnknownRank = 10;  // the index of end_to_end: unknown stages go before it
    const auto* it = std::find(std::begin(kOrder), std::end(kOrder), name);
    const int rank = static_cast<int>(it - std::begin(kOrder));
    return name == kEndToEnd ? rank + 1 : it == std::end(kOrder) ? kUnknownRank : rank;
}

void readStages(Reader& in, const Json& root, Report& r) {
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

void readMissEvents(Reader& in, const Json& root, Report& r) {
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

void readCounters(Reader& in, Report& r) {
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

// Returns an empty string on success, else the message naming file and key.
std::string loadReport(const fs::path& file, Report& r) {
    std::ifstream stream(file);
    if (!stream) return file.string() + ": cannot open";
    const Json root = Json::parse(stream, nullptr, /*allow_exceptions=*/false);
    if (root.is_discarded()) return file.string() + ": not valid JSON";
    if (!root.is_object()) return file.string() + ": not a JSON object";
    Reader in(root, file.string());
    if (const std::string schema = in.text("schema"); in.ok() && schema != kSchema) {
        return file.string() + ": schema '" + schema + "', expected '" + kSchema + "'";
    }
    r.file = file;
    readCounters(in, r);
    if (in.ok()) readStages(in, root, r);
    if (in.ok()) readMissEvents(in, root, r);
    return in.error();
}

// Percentile from histogram bins: the upper edge of the bin holding the
// q-th sample (same convention as canopyd), capped at the maximum.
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

bool sameRun(const Report& a, const Report& b) {
    return a.startedUtc == b.startedUtc && a.sensorId == b.sensorId && a.configFile == b.configFile;
}

// Counters in a report are totals since its run started, so a SIGUSR1
// snapshot and the exit report of one run overlap: keep each run's latest.
std::vector<Report> latestPerRun(const std::vector<Report>& reports, std::string& notes) {
    std::vector<Report> runs;
    for (const auto& r : reports) {
        auto it =
            std::find_if(runs.begin(), runs.end(), [&](const Report& x) { return sameRun(x, r); });
        if (it == runs.end()) {
            runs.push_back(r);
            continue;
        }
        const Report& older = it->durationS <= r.durationS ? *it : r;
        const Report& newer = it->durationS <= r.durationS ? r : *it;
        notes += "note: " + older.file.string() + " and " + newer.file.string() +
                 " are snapshots of one run (started " + r.startedUtc + "); using the later, " +
                 newer.file.string() + "\n";
        *it = Report(newer);
    }
    return runs;
}

// All reports as one run: counters summed, histograms merged, percentiles recomputed.
Report combine(const std::vector<Report>& reports) {
    Report all;
    all.file = "all " + std::to_string(reports.size()) + " reports";
    all.periodMs = reports.front().periodMs;
    all.deadlineMs = reports.front().deadlineMs;
    double offsetS = 0;
    for (const auto& r : reports) {
        all.durationS += r.durationS;
        all.captured += r.captured;
        all.processed += r.processed;
        all.published += r.published;
        all.badInput += r.badInput;
        all.publishFailures += r.publishFailures;
        all.dropsNoFrameSlot += r.dropsNoFrameSlot;
        all.dropsNoMapSlot += r.dropsNoMapSlot;
        all.dropsStale += r.dropsStale;
        all.misses += r.misses;
        all.sourceFaults += r.sourceFaults;
        all.sourceTimeouts += r.sourceTimeouts;
        all.sourceSkipped += r.sourceSkipped;
        all.periodMs = std::min(all.periodMs, r.periodMs);
        all.deadlineMs = std::min(all.deadlineMs, r.deadlineMs);
        for (const auto& s : r.stages) {
            auto it = std::find_if(all.stages.begin(), all.stages.end(),
                                   [&](const StageStats& a) { return a.name == s.name; });
            if (it == all.stages.end()) {
                it = all.stages.insert(all.stages.end(), StageStats{});
                it->name = s.name;
            }
            it->count += s.count;
            it->maxMs = std::max(it->maxMs, s.maxMs);
            for (const auto& [edge, count] : s.histogram) it->histogram[edge] += count;
        }
        if (offsetS > 0) all.runStartsS.push_back(offsetS);
        for (auto m : r.missEvents) {
            m.tS += offsetS;
            all.missEvents.push_back(m);
        }
        offsetS += r.durationS;
    }
    constexpr double kP50 = 0.5, kP99 = 0.99, kP999 = 0.999;
    for (auto& s : all.stages) {
        s.p50Ms = percentileMs(s.histogram, kP50, s.maxMs);
        s.p99Ms = percentileMs(s.histogram, kP99, s.maxMs);
        s.p999Ms = percentileMs(s.histogram, kP999, s.maxMs);
    }
    all.fps = all.durationS > 0 ? all.published / all.durationS : 0;
    all.sourceKind = reports.front().sourceKind;
    all.sourceState = reports.back().sourceState;
    return all;
}

[[gnu::format(printf, 1, 2)]] std::string format(const char* fmt, ...) {
    char line[512];
    va_list args;
    va_start(args, fmt);
    std::vsnprintf(line, sizeof(line), fmt, args);
    va_end(args);
    return line;
}

void summarizeStages(const Report& r, std::string& out) {
    out += format("  %-12s %9s %9s %9s %9s %9s\n", "stage", "count", "p50 ms", "p99 ms", "p99.9 ms",
                  "max ms");
    for (const auto& s : r.stages) {
        out += format("  %-12s %9.0f %9.2f %9.2f %9.2f %9.2f%s\n", s.name.c_str(), s.count, s.p50Ms,
                      s.p99Ms, s.p999Ms, s.maxMs,
                      s.maxMs > r.deadlineMs ? "  (max over deadline)" : "");
    }
}

void summarizeMisses(const Report& r, std::string& out) {
    std::vector<MissEvent> worst = r.missEvents;
    std::sort(worst.begin(), worst.end(),
              [](const MissEvent& a, const MissEvent& b) { return a.latenessMs > b.latenessMs; });
    if (worst.size() > kWorstMissesShown) worst.resize(kWorstMissesShown);
    for (const auto& m : worst) {
        out += format("    frame %.0f at %.2f s: %.2f ms (+%.2f), over its share: %s %.2f ms\n",
                      m.frame, m.tS, m.endToEndMs, m.latenessMs, m.stage.c_str(), m.stageMs);
    }
}

std::string summarize(const Report& r) {
    std::string out = r.file.string() + "\n";
    if (!r.reason.empty()) {
        out += format("  written on %s, started %s\n", r.reason.c_str(), r.startedUtc.c_str());
    }
    out += format("  %.1f s, deadline %.2f ms, fps %.2f\n", r.durationS, r.deadlineMs, r.fps);
    out += format(
        "  frames captured %.0f  processed %.0f  published %.0f  bad_input %.0f  "
        "publish_failures %.0f\n",
        r.captured, r.processed, r.published, r.badInput, r.publishFailures);
    const double missPct = r.published > 0 ? kPercent * r.misses / r.published : 0;
    out += format("  deadline misses %.0f (%.2f %% of published)\n", r.misses, missPct);
    out += format("  drops %.0f: no_frame_slot %.0f  no_map_slot %.0f  stale %.0f\n",
                  r.dropsNoFrameSlot + r.dropsNoMapSlot + r.dropsStale, r.dropsNoFrameSlot,
                  r.dropsNoMapSlot, r.dropsStale);
    out +=
        format("  source %s (%s): faults %.0f  timeouts %.0f  skipped %.0f\n", r.sourceKind.c_str(),
               r.sourceState.c_str(), r.sourceFaults, r.sourceTimeouts, r.sourceSkipped);
    summarizeStages(r, out);
    if (!r.missEvents.empty()) {
        out += format("  worst misses (of %zu kept):\n", r.missEvents.size());
        summarizeMisses(r, out);
    }
    return out;
}

// --- plots -----------------------------------------------------------------

constexpr int kPlotWidthPx = 900;
constexpr int kPlotHeightPx = 420;
constexpr int kMarginLeftPx = 70, kMarginRightPx = 20, kMarginTopPx = 40, kMarginBottomPx = 50;
constexpr int kHistogramColumns = 120;
constexpr double kFontScale = 0.45;
constexpr double kHeadroom = 1.1;
const cv::Scalar kWhite{255, 255, 255}, kBlack{0, 0, 0}, kGrey{200, 200, 200};
const cv::Scalar kBlue{200, 110, 30}, kRed{40, 40, 220}, kGreen{60, 160, 60};

// A plot area: data coordinates to pixels; y linear, or logarithmic when
// logY (then y0 must be > 0).
struct Axes {
    cv::Rect area{kMarginLeftPx, kMarginTopPx, kPlotWidthPx - kMarginLeftPx - kMarginRightPx,
                  kPlotHeightPx - kMarginTopPx - kMarginBottomPx};
    double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
    bool logY = false;
    int px(double x) const { return area.x + static_cast<int>((x - x0) / (x1 - x0) * area.width); }
    int py(double y) const {
        const double t = logY ? std::log10(y / y0) / std::log10(y1 / y0) : (y - y0) / (y1 - y0);
        return area.y + area.height - static_cast<int>(t * area.height);
    }
};

// A 1-2-5 step giving about `ticks` ticks over `span`.
double niceStep(double span, int ticks) {
    const double raw = span / ticks;
    const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
    for (double m : {1.0, 2.0, 5.0}) {
        if (raw <= m * magnitude) return m * magnitude;
    }
    return 10.0 * magnitude;
}

void text(cv::Mat& img, const std::string& s, cv::Point at, const cv::Scalar& colour = kBlack) {
    cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, kFontScale, colour, 1, cv::LINE_AA);
}

// y tick values: 1-2-5 steps, or each power of ten on a log axis.
std::vector<double> yTicks(const Axes& ax, int ticks) {
    std::vector<double> out;
    if (ax.logY) {
        for (double y = std::pow(10.0, std::ceil(std::log10(ax.y0))); y <= ax.y1; y *= 10) {
            out.push_back(y);
        }
        return out;
    }
    const double ys = niceStep(ax.y1 - ax.y0, ticks);
    for (double y = std::ceil(ax.y0 / ys) * ys; y <= ax.y1; y += ys) out.push_back(y);
    return out;
}

cv::Mat drawAxes(const Axes& ax, const std::string& title, const std::string& xLabel,
                 const std::string& yLabel) {
    constexpr int kTicks = 8, kTickPx = 4, kLabelGapPx = 18;
    cv::Mat img(kPlotHeightPx, kPlotWidthPx, CV_8UC3, kWhite);
    const double xs = niceStep(ax.x1 - ax.x0, kTicks);
    for (double x = std::ceil(ax.x0 / xs) * xs; x <= ax.x1; x += xs) {
        cv::line(img, {ax.px(x), ax.area.y}, {ax.px(x), ax.area.br().y}, kGrey);
        text(img, format("%g", x), {ax.px(x) - kTickPx * 2, ax.area.br().y + kLabelGapPx});
    }
    for (double y : yTicks(ax, kTicks)) {
        cv::line(img, {ax.area.x, ax.py(y)}, {ax.area.br().x, ax.py(y)}, kGrey);
        text(img, format("%g", y), {kTickPx, ax.py(y) + kTickPx});
    }
    cv::rectangle(img, ax.area, kBlack);
    text(img, title, {ax.area.x, kMarginTopPx - kLabelGapPx / 2});
    text(img, xLabel, {ax.area.x + ax.area.width / 2, kPlotHeightPx - kTickPx * 2});
    text(img, yLabel, {kTickPx, kMarginTopPx - kLabelGapPx / 2 - kLabelGapPx});
    return img;
}

// A vertical marker line at data x with its label.
struct Marker {
    double x = 0;
    std::string label;
    cv::Scalar colour;
};

constexpr int kLabelPadPx = 3;

// A label box beside the line at `linePx`, clear of every marker line in
// `linesPx`: to the right of the line and of any line it would cover, or,
// when that runs past the plot's right edge, to the left likewise.
cv::Rect besideLines(cv::Size size, int linePx, std::vector<int> linesPx, const cv::Rect& area) {
    std::sort(linesPx.begin(), linesPx.end());
    cv::Rect box{linePx + kLabelPadPx, area.y + kLabelPadPx, size.width, size.height};
    for (int x : linesPx) {
        if (x >= box.x - kLabelPadPx && x < box.br().x + kLabelPadPx) box.x = x + kLabelPadPx;
    }
    if (box.br().x <= area.br().x) return box;
    box.x = linePx - kLabelPadPx - box.width;
    for (auto x = linesPx.rbegin(); x != linesPx.rend(); ++x) {
        if (*x > box.x - kLabelPadPx && *x <= box.br().x + kLabelPadPx)
            box.x = *x - kLabelPadPx - box.width;
    }
    return box;
}

// Label boxes for markers drawn at pixel columns `xPx`: each beside its
// line and clear of the other marker lines, in the top row where it
// overlaps no earlier label, so labels never overprint each other or a line
// (p99 and the deadline are often a pixel apart).
std::vector<cv::Rect> placeLabels(const std::vector<std::string>& labels,
                                  const std::vector<int>& xPx, const cv::Rect& area) {
    std::vector<cv::Rect> boxes;
    for (size_t i = 0; i < labels.size(); ++i) {
        int baseline = 0;
        const cv::Size textPx =
            cv::getTextSize(labels[i], cv::FONT_HERSHEY_SIMPLEX, kFontScale, 1, &baseline);
        cv::Rect box = besideLines(
            {textPx.width + 2 * kLabelPadPx, textPx.height + baseline + 2 * kLabelPadPx}, xPx[i],
            xPx, area);
        const auto overlaps = [&] {
            return std::any_of(boxes.begin(), boxes.end(),
                               [&](const cv::Rect& b) { return !(b & box).empty(); });
        };
        while (overlaps()) box.y += box.height;
        boxes.push_back(box);
    }
    return boxes;
}

// Marker lines, then their labels on white boxes placed by placeLabels().
void drawMarkers(cv::Mat& img, const Axes& ax, const std::vector<Marker>& markers) {
    std::vector<std::string> labels;
    std::vector<int> xPx;
    std::vector<cv::Scalar> colours;
    for (const auto& m : markers) {
        if (m.x < ax.x0 || m.x > ax.x1) continue;
        cv::line(img, {ax.px(m.x), ax.area.y}, {ax.px(m.x), ax.area.br().y}, m.colour, 2);
        labels.push_back(m.label);
        xPx.push_back(ax.px(m.x));
        colours.push_back(m.colour);
    }
    const std::vector<cv::Rect> boxes = placeLabels(labels, xPx, ax.area);
    for (size_t i = 0; i < boxes.size(); ++i) {
        cv::rectangle(img, boxes[i], kWhite, cv::FILLED);
        cv::rectangle(img, boxes[i], colours[i]);
        text(img, labels[i], {boxes[i].x + kLabelPadPx, boxes[i].br().y - 2 * kLabelPadPx},
             colours[i]);
    }
}

// Bins regrouped into kHistogramColumns display columns from 0 to the
// maximum. The count axis is logarithmic: a stage's tail (the frames that
// miss) is a few frames beside thousands at the mode, one pixel high or
// less on a linear axis; on a log axis a single frame is a visible bar. The
// x axis stays linear so the gap to the deadline reads in milliseconds.
cv::Mat plotHistogram(const StageStats& s, double deadlineMs) {
    constexpr double kLogFloor = 0.5;     // below 1 frame: a count of 1 has height
    constexpr double kLogHeadroom = 2.0;  // a factor above the highest column
    Axes ax;
    ax.logY = true;
    ax.x1 = std::max(s.maxMs, s.histogram.empty() ? 1.0 : s.histogram.rbegin()->first);
    if (s.name == kEndToEnd) ax.x1 = std::max(ax.x1, deadlineMs);
    ax.x1 *= kHeadroom;
    std::vector<double> columns(kHistogramColumns, 0.0);
    for (const auto& [edge, count] : s.histogram) {
        const auto c = static_cast<size_t>(edge / ax.x1 * kHistogramColumns);
        columns[std::min(c, columns.size() - 1)] += count;
    }
    ax.y0 = kLogFloor;
    ax.y1 = std::max(1.0, *std::max_element(columns.begin(), columns.end())) * kLogHeadroom;
    cv::Mat img = drawAxes(ax,
                           format("%s: %.0f samples, p50 %.2f ms, p99 %.2f ms, max %.2f ms",
                                  s.name.c_str(), s.count, s.p50Ms, s.p99Ms, s.maxMs),
                           "latency (ms)", "frames (log)");
    const double colMs = ax.x1 / kHistogramColumns;
    for (size_t c = 0; c < columns.size(); ++c) {
        if (columns[c] <= 0) continue;
        const double left = static_cast<double>(c) * colMs;
        cv::rectangle(img, cv::Point{ax.px(left), ax.py(columns[c])},
                      cv::Point{ax.px(left + colMs) - 1, ax.py(ax.y0)}, kBlue, cv::FILLED);
    }
    drawMarkers(img, ax,
                {{s.p99Ms, format("p99 %.2f ms", s.p99Ms), kGreen},
                 {deadlineMs, format("deadline %.2f ms", deadlineMs), kRed}});
    return img;
}

// One fixed colour (BGR) per stage a miss is blamed on, in pipeline order.
struct StageColour {
    const char* stage;
    cv::Scalar bgr;
};
const StageColour kStageColours[] = {
    {"capture", {180, 119, 31}},  {"queue_wait", {14, 127, 255}},  {"rectify", {44, 160, 44}},
    {"disparity", {40, 39, 214}}, {"vdisparity", {189, 103, 148}}, {"ground", {75, 86, 140}},
    {"labels", {194, 119, 227}},  {"map", {34, 189, 188}},         {"publish_wait", {207, 190, 23}},
    {"publish", {127, 127, 127}}, {kEndToEnd, {0, 0, 0}},
};
const cv::Scalar kOtherStageBgr{190, 190, 190};  // a stage name this tool does not know

cv::Scalar stageColour(const std::string& stage) {
    for (const auto& c : kStageColours) {
        if (stage == c.stage) return c.bgr;
    }
    return kOtherStageBgr;
}

// The stages blamed in `events`, one row each (pipeline order), right of the plot area.
void drawStageLegend(cv::Mat& img, const Axes& ax, const std::vector<MissEvent>& events) {
    constexpr int kRowPx = 18, kDotPx = 4;
    std::vector<std::string> stages;
    for (const auto& m : events) {
        if (std::find(stages.begin(), stages.end(), m.stage) == stages.end())
            stages.push_back(m.stage);
    }
    std::stable_sort(stages.begin(), stages.end(), [](const std::string& a, const std::string& b) {
        return stageRank(a) < stageRank(b);
    });
    const int x = ax.area.br().x + kLabelPadPx * 4;
    int y = ax.area.y + kRowPx / 2;
    text(img, "blamed stage", {x, y});
    for (const auto& stage : stages) {
        y += kRowPx;
        cv::circle(img, {x + kDotPx, y - kDotPx}, kDotPx, stageColour(stage), cv::FILLED);
        text(img, stage, {x + kDotPx * 3, y});
    }
}

cv::Mat plotTimeline(const Report& all) {
    constexpr int kDotRadiusPx = 3, kLegendColumnPx = 130;
    Axes ax;
    ax.area.width -= kLegendColumnPx;
    ax.x1 = std::max(all.durationS, 1.0);
    double yMax = all.deadlineMs;
    for (const auto& m : all.missEvents) {
        ax.x1 = std::max(ax.x1, m.tS);
        yMax = std::max(yMax, m.endToEndMs);
    }
    ax.y1 = yMax * kHeadroom;
    cv::Mat img = drawAxes(ax,
                           format("deadline misses: %.0f (%zu kept), end-to-end latency by the "
                                  "stage blamed; deadline %.2f ms",
                                  all.misses, all.missEvents.size(), all.deadlineMs),
                           "time since start (s)", "end to end (ms)");
    cv::line(img, {ax.area.x, ax.py(all.deadlineMs)}, {ax.area.br().x, ax.py(all.deadlineMs)}, kRed,
             2);
    text(img, "deadline", {ax.area.x + 4, ax.py(all.deadlineMs) - 4}, kRed);
    std::vector<Marker> runs;
    for (double startS : all.runStartsS) runs.push_back({startS, "next run", kGreen});
    drawMarkers(img, ax, runs);
    for (const auto& m : all.missEvents) {
        cv::circle(img, {ax.px(m.tS), ax.py(m.endToEndMs)}, kDotRadiusPx, stageColour(m.stage),
                   cv::FILLED);
    }
    drawStageLegend(img, ax, all.missEvents);
    if (all.missEvents.empty()) {
        text(img, all.misses > 0 ? "misses counted, no miss events kept" : "no deadline misses",
             {ax.area.x + ax.area.width / 3, ax.area.y + ax.area.height / 2});
    }
    return img;
}

// --- soak logs (canopy-soak-log/1) -------------------------------------------

constexpr const char* kSoakSchema = "canopy-soak-log/1";

struct SoakMap {
    double tS = 0, latMs = 0;
    int run = 0;
    double seq = 0;
};
struct SoakMiss {
    double tS = 0, lateMs = 0;
};
struct SoakFault {
    std::string kind, result, detectedBy, note;
    double atS = 0, startS = -1, endS = -1, recoveredS = -1, recoveryS = -1, boundS = 0;
};
struct SoakProc {
    double tS = 0, rssKb = 0, fds = 0;
};
struct SoakLogData {
    fs::path file;
    std::string source, result = "unfinished (no end record)", utc;
    double durationS = 0, fps = 0, deadlineMs = 0, endS = 0, starts = 0;
    std::vector<SoakMap> maps;
    std::vector<SoakMiss> misses;
    std::vector<SoakFault> faults;
    std::vector<SoakProc> procs;
    std::vector<double> startsS;  // each daemon start
    std::vector<std::string> checks;
    std::string platform;  // the platform probe's summary line (canopy-soak)
    std::map<int, std::pair<double, double>> lastStatus;  // run -> (misses, drops), status records
};

// True when the file's first line is a canopy-soak log start record.
bool isSoakLog(const fs::path& file) {
    std::ifstream in(file);
    std::string first;
    if (!std::getline(in, first)) return false;
    const Json j = Json::parse(first, nullptr, false);
    return j.is_object() && j.value("schema", "") == kSoakSchema;
}

double num(const Json& j, const char* key, double fallback = 0) {
    const auto it = j.find(key);
    return it != j.end() && it->is_number() ? it->get<double>() : fallback;
}

void readSoakRecord(const Json& j, SoakLogData& d) {
    const std::string type = j.value("type", "");
    if (type == "map") {
        d.maps.push_back(
            {num(j, "t"), num(j, "lat_ms"), static_cast<int>(num(j, "run")), num(j, "seq")});
    } else if (type == "miss") {
        d.misses.push_back({num(j, "t"), num(j, "late_ms")});
    } else if (type == "proc") {
        d.procs.push_back({num(j, "t"), num(j, "rss_kb"), num(j, "fds")});
    } else if (type == "state" && j.value("state", "") == "starting") {
        d.startsS.push_back(num(j, "t"));
    } else if (type == "fault_result") {
        SoakFault f{j.value("kind", ""),
                    j.value("result", ""),
                    j.value("detected_by", ""),
                    j.value("note", ""),
                    num(j, "at_s"),
                    num(j, "start_s", -1),
                    num(j, "end_s", -1),
                    num(j, "recovered_s", -1),
                    num(j, "recovery_s", -1),
                    num(j, "bound_s")};
        d.faults.push_back(f);
    } else if (type == "status") {
        // The daemon's counters (canopy-soak's record of each STATUS= line):
        // totals since that process started, so the last one per run counts.
        d.lastStatus[static_cast<int>(num(j, "run"))] = {num(j, "misses"), num(j, "drops")};
    } else if (type == "platform_summary") {
        d.platform = j.value("text", "");
    } else if (type == "check") {
        d.checks.push_back(j.value("result", "") + " " + j.value("name", "") + ": " +
                           j.value("detail", ""));
    } else if (type == "end") {
        d.result = j.value("result", "");
        d.endS = num(j, "t");
        d.starts = num(j, "starts");
    }
}

// Returns an empty string on success, else the message naming the file and line.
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
        if (lineNo == 1) {
            d.source = j.value("source", "");
            d.durationS = num(j, "duration_s");
            d.fps = num(j, "fps");
            d.deadlineMs = num(j, "deadline_ms", d.fps > 0 ? 1000.0 / d.fps : 0.0);
            d.utc = j.value("utc", "");
            continue;
        }
        readSoakRecord(j, d);
    }
    if (d.endS <= 0 && !d.maps.empty()) d.endS = d.maps.back().tS;
    return {};
}

double sortedPercentile(std::vector<double> v, double q) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    const auto rank = static_cast<size_t>(std::ceil(q * static_cast<double>(v.size())));
    return v[std::min(v.size() - 1, rank > 0 ? rank - 1 : 0)];
}

bool inFaultWindow(const SoakLogData& d, double tS, double graceS) {
    for (const auto& f : d.faults) {
        if (f.startS < 0) continue;
        const double end = f.recoveredS >= 0 ? f.recoveredS : std::max(f.endS, f.startS) + f.boundS;
        if (tS >= f.startS && tS <= end + graceS) return true;
    }
    return false;
}

// One line per fault kind: how many, how many passed, recovery median and worst.
void summarizeFaultKinds(const SoakLogData& d, std::string& out) {
    std::vector<std::string> kinds;
    for (const auto& f : d.faults) {
        if (std::find(kinds.begin(), kinds.end(), f.kind) == kinds.end()) kinds.push_back(f.kind);
    }
    if (kinds.size() == d.faults.size()) return;  // each once: the per-fault table says it all
    out += format("  %-18s %6s %6s %8s %13s %13s %9s\n", "fault kind", "count", "pass", "skipped",
                  "recovery p50", "recovery max", "bound s");
    for (const auto& k : kinds) {
        std::vector<double> rec;
        int count = 0, pass = 0, skipped = 0;
        double bound = 0;
        for (const auto& f : d.faults) {
            if (f.kind != k) continue;
            ++count;
            pass += f.result == "PASS" ? 1 : 0;
            skipped += f.result == "SKIPPED" ? 1 : 0;
            bound = f.boundS;
            if (f.recoveryS >= 0) rec.push_back(f.recoveryS);
        }
        const std::string p50 = rec.empty() ? "-" : format("%.2f s", sortedPercentile(rec, 0.5));
        const std::string worst =
            rec.empty() ? "-" : format("%.2f s", *std::max_element(rec.begin(), rec.end()));
        out += format("  %-18s %6d %6d %8d %13s %13s %9.1f\n", k.c_str(), count, pass, skipped,
                      p50.c_str(), worst.c_str(), bound);
    }
}

std::string summarizeSoak(const SoakLogData& d) {
    constexpr double kKbPerMb = 1024.0, kGraceS = 2.0;
    std::string out = "soak " + d.file.string() + "\n";
    out += format("  %s, started %s, %.1f s of %.0f planned, %zu daemon starts: %s\n",
                  d.source.c_str(), d.utc.c_str(), d.endS, d.durationS, d.startsS.size(),
                  d.result.c_str());
    double missingFrames = 0;
    for (size_t i = 1; i < d.maps.size(); ++i) {
        if (d.maps[i].run == d.maps[i - 1].run && d.maps[i].seq > d.maps[i - 1].seq + 1)
            missingFrames += d.maps[i].seq - d.maps[i - 1].seq - 1;
    }
    out += format(
        "  maps received %zu (%.2f fps over the soak, nominal %.1f), %.0f frames missing "
        "from the sequence; deadline %.1f ms\n",
        d.maps.size(), d.endS > 0 ? static_cast<double>(d.maps.size()) / d.endS : 0.0, d.fps,
        missingFrames, d.deadlineMs);
    std::vector<double> lat;
    for (const auto& m : d.maps) lat.push_back(m.latMs);
    out += format(
        "  capture -> publish, planner side (every map, all runs): p50 %.2f  p99 %.2f  "
        "p99.9 %.2f  max %.2f ms\n",
        sortedPercentile(lat, 0.5), sortedPercentile(lat, 0.99), sortedPercentile(lat, 0.999),
        lat.empty() ? 0.0 : *std::max_element(lat.begin(), lat.end()));
    size_t outside = 0;
    for (const auto& m : d.misses) outside += inFaultWindow(d, m.tS, kGraceS) ? 0 : 1;
    out += format(
        "  deadline misses seen by the planner %zu: %zu inside fault windows (+%.0f s "
        "grace), %zu outside\n",
        d.misses.size(), d.misses.size() - outside, kGraceS, outside);
    double statusMisses = 0, statusDrops = 0;
    for (const auto& [run, counts] : d.lastStatus) {
        statusMisses += counts.first;
        statusDrops += counts.second;
    }
    out += format(
        "  daemon counters (last STATUS= of each of %zu processes): misses %.0f, drops "
        "%.0f\n",
        d.lastStatus.size(), statusMisses, statusDrops);
    if (!d.platform.empty()) out += "  " + d.platform + "\n";
    if (!d.procs.empty()) {
        double maxRss = 0;
        for (const auto& p : d.procs) maxRss = std::max(maxRss, p.rssKb);
        out += format(
            "  canopyd RSS start %.1f MB, end %.1f MB (max %.1f); open fds start %.0f, end "
            "%.0f\n",
            d.procs.front().rssKb / kKbPerMb, d.procs.back().rssKb / kKbPerMb, maxRss / kKbPerMb,
            d.procs.front().fds, d.procs.back().fds);
    }
    summarizeFaultKinds(d, out);
    // Every fault when few; on long soaks only the ones that did not pass.
    constexpr size_t kAllFaultsUpTo = 20;
    const bool all = d.faults.size() <= kAllFaultsUpTo;
    out += format("  %-18s %8s %8s %12s %9s  %s%s\n", "fault", "at s", "result", "recovery s",
                  "bound s", "detected by", all ? "" : " (faults that did not pass only)");
    for (const auto& f : d.faults) {
        if (!all && f.result == "PASS") continue;
        out += format("  %-18s %8.1f %8s %12s %9.1f  %s\n", f.kind.c_str(), f.atS, f.result.c_str(),
                      f.recoveryS >= 0 ? format("%.2f", f.recoveryS).c_str() : "-", f.boundS,
                      (f.note.empty() ? f.detectedBy : f.note).substr(0, 90).c_str());
    }
    for (const auto& c : d.checks) out += "  " + c + "\n";
    return out;
}

cv::Mat plotSoakTimeline(const SoakLogData& d, double periodMs) {
    constexpr int kLabelRows = 4, kLabelRowPx = 13, kDotPx = 1, kMissPx = 3;
    const cv::Scalar kWindow{170, 220, 255};
    Axes ax;
    ax.x1 = std::max({d.endS, d.durationS, 1.0});
    std::vector<double> lat;
    for (const auto& m : d.maps) lat.push_back(m.latMs);
    // Latency during a stall can be seconds: cap the axis, clip to the top.
    ax.y1 = std::max(periodMs * 2, sortedPercentile(lat, 0.999)) * kHeadroom;
    cv::Mat img =
        drawAxes(ax,
                 format("latency per map (blue), misses (red), faults (orange), starts (green); "
                        "deadline %.1f ms",
                        periodMs),
                 "soak time (s)", "latency (ms)");
    int row = 0;
    for (const auto& f : d.faults) {
        if (f.startS < 0) continue;
        const double end = f.recoveredS >= 0 ? f.recoveredS : std::max(f.endS, f.startS) + f.boundS;
        cv::Mat roi =
            img(cv::Rect(cv::Point(ax.px(f.startS), ax.area.y),
                         cv::Point(std::max(ax.px(end), ax.px(f.startS) + 2), ax.area.br().y)) &
                ax.area);
        roi = roi * 0.5 + kWindow * 0.5;
        text(img, f.kind, {ax.px(f.startS) + 2, ax.area.y + kLabelRowPx * (1 + row++ % kLabelRows)},
             kBlack);
    }
    for (double s : d.startsS) {
        cv::line(img, {ax.px(s), ax.area.y}, {ax.px(s), ax.area.br().y}, kGreen, 1);
    }
    cv::line(img, {ax.area.x, ax.py(periodMs)}, {ax.area.br().x, ax.py(periodMs)}, kRed, 1);
    for (const auto& m : d.maps) {
        cv::circle(img, {ax.px(m.tS), ax.py(std::min(m.latMs, ax.y1))}, kDotPx, kBlue, cv::FILLED);
    }
    for (const auto& m : d.misses) {
        cv::circle(img, {ax.px(m.tS), ax.py(std::min(periodMs + m.lateMs, ax.y1))}, kMissPx, kRed,
                   cv::FILLED);
    }
    return img;
}

// canopyd's RSS over the soak (1 Hz /proc samples), fds in the title; each
// start a green line (a new process starts from zero).
cv::Mat plotSoakMemory(const SoakLogData& d) {
    constexpr double kKbPerMb = 1024.0;
    constexpr int kDotPx = 2;
    Axes ax;
    ax.x1 = std::max({d.endS, d.durationS, 1.0});
    double maxMb = 1;
    for (const auto& p : d.procs) maxMb = std::max(maxMb, p.rssKb / kKbPerMb);
    ax.y1 = maxMb * kHeadroom;
    const double fd0 = d.procs.empty() ? 0 : d.procs.front().fds;
    const double fd1 = d.procs.empty() ? 0 : d.procs.back().fds;
    cv::Mat img = drawAxes(ax,
                           format("canopyd RSS (MB), 1 Hz from /proc; open fds %.0f at start, %.0f "
                                  "at end; starts (green)",
                                  fd0, fd1),
                           "soak time (s)", "RSS (MB)");
    for (double s : d.startsS) {
        cv::line(img, {ax.px(s), ax.area.y}, {ax.px(s), ax.area.br().y}, kGreen, 1);
    }
    for (const auto& p : d.procs) {
        cv::circle(img, {ax.px(p.tS), ax.py(p.rssKb / kKbPerMb)}, kDotPx, kBlue, cv::FILLED);
    }
    return img;
}

// Returns an empty string on success, else what failed. `all` is null
// when only soak logs were given.
std::string writeOutputs(const fs::path& dir, const std::string& summary, const Report* all,
                         const std::vector<SoakLogData>& soaks) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return dir.string() + ": " + ec.message();
    std::ofstream(dir / "summary.txt") << summary;
    if (all != nullptr) {
        for (const auto& s : all->stages) {
            const fs::path png = dir / ("hist-" + s.name + ".png");
            if (!cv::imwrite(png.string(), plotHistogram(s, all->deadlineMs)))
                return png.string() + ": write failed";
        }
        const fs::path timeline = dir / "timeline-misses.png";
        if (!cv::imwrite(timeline.string(), plotTimeline(*all)))
            return timeline.string() + ": write failed";
    }
    for (size_t i = 0; i < soaks.size(); ++i) {
        const std::string name =
            soaks.size() == 1 ? "timeline-latency.png" : format("timeline-latency-%zu.png", i + 1);
        if (!cv::imwrite((dir / name).string(), plotSoakTimeline(soaks[i], soaks[i].deadlineMs)))
            return (dir / name).string() + ": write failed";
        const std::string rss = soaks.size() == 1 ? "rss.png" : format("rss-%zu.png", i + 1);
        if (!cv::imwrite((dir / rss).string(), plotSoakMemory(soaks[i])))
            return (dir / rss).string() + ": write failed";
    }
    return {};
}

void usage(FILE* out) {
    std::fputs(
        "usage: canopy-report [SOAK-LOG.jsonl] REPORT.json... [--output DIR]\n"
        "  summarizes canopyd deadline reports (docs/deadline-report.md) and canopy-soak\n"
        "  logs (canopy-soak-log/1) on stdout; --output DIR also writes DIR/summary.txt,\n"
        "  DIR/hist-<stage>.png, DIR/timeline-misses.png and, for a soak log,\n"
        "  DIR/timeline-latency.png and DIR/rss.png\n",
        out);
}

bool parseArgs(int argc, char** argv, Options& o) {
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--output" && i + 1 < argc) {
            o.output = argv[++i];
        } else if (arg.starts_with("-")) {
            return false;
        } else {
            o.reports.emplace_back(arg);
        }
    }
    return !o.reports.empty();
}

}  // namespace

// Exceptions (out of memory, an OpenCV error while drawing) end here as a
// message and exit 1; report problems are returned, not thrown.
int main(int argc, char** argv) try {
    Options options;
    if (argc == 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
        usage(stdout);
        return kExitOk;
    }
    if (!parseArgs(argc, argv, options)) {
        usage(stderr);
        return kExitUsage;
    }
    std::vector<SoakLogData> soaks;
    std::vector<fs::path> reportFiles;
    for (const auto& file : options.reports) {
        if (!isSoakLog(file)) {
            reportFiles.push_back(file);
            continue;
        }
        soaks.emplace_back();
        if (std::string why = loadSoakLog(file, soaks.back()); !why.empty()) {
            std::fprintf(stderr, "canopy-report: %s\n", why.c_str());
            return kExitData;
        }
    }
    std::vector<Report> reports(reportFiles.size());
    for (size_t i = 0; i < reports.size(); ++i) {
        if (std::string why = loadReport(reportFiles[i], reports[i]); !why.empty()) {
            std::fprintf(stderr, "canopy-report: %s\n", why.c_str());
            return kExitData;
        }
    }
    std::string summary;
    for (const auto& soak : soaks) summary += summarizeSoak(soak) + "\n";
    for (const auto& r : reports) summary += summarize(r) + "\n";
    Report all;
    if (!reports.empty()) {
        const std::vector<Report> runs = latestPerRun(reports, summary);
        all = runs.size() == 1 ? runs.front() : combine(runs);
        if (runs.size() > 1) summary += summarize(all);
    }
    std::fputs(summary.c_str(), stdout);
    if (options.output.empty()) return kExitOk;
    if (std::string why =
            writeOutputs(options.output, summary, reports.empty() ? nullptr : &all, soaks);
        !why.empty()) {
        std::fprintf(stderr, "canopy-report: %s\n", why.c_str());
        return kExitData;
    }
    return kExitOk;
} catch (const std::exception& e) {
    std::fprintf(stderr, "canopy-report: %s\n", e.what());
    return kExitData;
}
