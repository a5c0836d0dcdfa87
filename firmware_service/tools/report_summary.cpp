// canopy-report's summary (report_summary.h).
#include "report_summary.h"

#include <algorithm>
#include <cmath>

#include "report_format.h"

namespace canopy::report {
namespace {

constexpr int kWorstMissesShown = 5;
constexpr double kPercent = 100.0;

bool sameRun(const Report& a, const Report& b) {
    return a.startedUtc == b.startedUtc && a.sensorId == b.sensorId && a.configFile == b.configFile;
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

bool inFaultWindow(const SoakLogData& d, double tS, double graceS) {
    for (const auto& f : d.faults) {
        if (f.startS < 0) continue;
        if (tS >= f.startS && tS <= f.windowEndS() + graceS) return true;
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

}  // namespace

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
    const std::vector<double> lat = mapLatenciesMs(d);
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
    for (const auto& [run, counts] : d.lastCounters) {
        statusMisses += counts.misses;
        statusDrops += counts.drops;
    }
    out += format(
        "  daemon counters (last STATUS= of each of %zu processes): misses %.0f, drops "
        "%.0f\n",
        d.lastCounters.size(), statusMisses, statusDrops);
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

}  // namespace canopy::report
