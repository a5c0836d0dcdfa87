#include "canopy/service/deadline_report.h"

#include <cerrno>
#include <cstring>
#include <ctime>
#include <fstream>

#include <nlohmann/json.hpp>

#include "canopy/common/clock.h"
#include "canopy/service/alloc_probe.h"

namespace canopy::service {
namespace {

using nlohmann::json;

double toMs(int64_t ns) {
    return static_cast<double>(ns) / static_cast<double>(kNsPerMs);
}

json stageJson(const LatencyHistogram& h, int64_t periodNs) {
    const LatencySummary s = h.summary();
    json bins = json::array();
    for (const auto& [edgeNs, count] : h.nonEmptyBins()) bins.push_back({toMs(edgeNs), count});
    return {{"count", s.count},
            {"mean_ms", s.meanNs / static_cast<double>(kNsPerMs)},
            {"p50_ms", toMs(s.p50Ns)},
            {"p90_ms", toMs(s.p90Ns)},
            {"p99_ms", toMs(s.p99Ns)},
            {"p999_ms", toMs(s.p999Ns)},
            {"max_ms", toMs(s.maxNs)},
            {"over_period", s.count ? h.percentileNs(1.0) > periodNs : false},
            {"histogram_bin_ms", toMs(LatencyHistogram::kBinWidthNs)},
            {"histogram", bins}};
}

enum class StampStyle { kIso, kCompact };

std::string utcStamp(int64_t realtimeNs, StampStyle style) {
    const time_t secs = static_cast<time_t>(realtimeNs / kNsPerS);
    tm utc{};
    gmtime_r(&secs, &utc);
    char buf[64];
    if (style == StampStyle::kIso) {
        std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &utc);
    } else {
        std::strftime(buf, sizeof(buf), "%Y%m%dT%H%M%SZ", &utc);
    }
    return buf;
}

}  // namespace

std::string buildDeadlineReport(const Engine& engine, const ReportContext& ctx) {
    const int64_t nowReal = realtimeNs();
    const int64_t nowMono = monotonicNs();
    HealthSnapshot snap;
    engine.fillSnapshot(snap);
    const double durationS =
        static_cast<double>(nowMono - ctx.startMonoNs) / static_cast<double>(kNsPerS);

    json stages = json::object();
    for (int s = 0; s < kMetricStageCount; ++s) {
        const auto stage = static_cast<MetricStage>(s);
        stages[metricStageName(stage)] = stageJson(engine.histogram(stage), ctx.framePeriodNs);
    }
    json misses = json::array();
    for (const MissEvent& m : engine.missEvents()) {
        misses.push_back({{"frame", m.frameSequence},
                          {"t_s", static_cast<double>(m.captureMonoNs - ctx.startMonoNs) /
                                      static_cast<double>(kNsPerS)},
                          {"end_to_end_ms", toMs(m.endToEndNs)},
                          {"lateness_ms", toMs(m.latenessNs)},
                          {"stage", metricStageName(m.worstStage)},
                          {"stage_ms", toMs(m.worstStageNs)}});
    }
    const auto allocs = engine.allocationsAfterWarmup();
    json allocations = {{"measured", ctx.allocationCounting}};
    for (int t = 0; t < kThreadCount; ++t) {
        if (static_cast<ThreadRole>(t) == ThreadRole::kSupervisor) continue;
        allocations[defaultThreadTable()[static_cast<size_t>(t)].name] =
            ctx.allocationCounting ? json(allocs[static_cast<size_t>(t)]) : json(nullptr);
    }
    const uint64_t published = snap.framesPublished;
    allocations["publish_per_map"] =
        ctx.allocationCounting && published > 0
            ? json(static_cast<double>(allocs[static_cast<size_t>(ThreadRole::kPublish)]) /
                   static_cast<double>(published))
            : json(nullptr);

    json report = {
        {"schema", kReportSchema},
        {"reason", ctx.reason},
        {"sensor_id", ctx.sensorId},
        {"config_file", ctx.configFile},
        {"source",
         {{"kind", ctx.sourceKind},
          {"state", snap.sourceState.data()},
          {"faults", snap.sourceFaults},
          {"timeouts", snap.sourceTimeouts},
          {"skipped", snap.sourceSkipped}}},
        {"started_utc", utcStamp(ctx.startRealtimeNs, StampStyle::kIso)},
        {"written_utc", utcStamp(nowReal, StampStyle::kIso)},
        {"duration_s", durationS},
        {"frame_period_ms", toMs(ctx.framePeriodNs)},
        {"frames",
         {{"captured", snap.framesCaptured},
          {"processed", snap.framesProcessed},
          {"published", snap.framesPublished},
          {"bad_input", engine.counters().badFrames.load()},
          {"publish_failures", snap.publishFailures}}},
        {"fps", durationS > 0 ? static_cast<double>(published) / durationS : 0.0},
        {"drops",
         {{"no_frame_slot", snap.dropsNoFrameSlot},
          {"no_map_slot", snap.dropsNoMapSlot},
          {"stale", snap.dropsStale}}},
        {"deadline_misses", snap.deadlineMisses},
        {"miss_events_kept", misses.size()},
        {"miss_events", misses},
        {"stages", stages},
        {"watchdog", {{"pings", ctx.watchdogPings}, {"withheld", ctx.watchdogWithheld}}},
        {"reloads", {{"applied", ctx.reloadsApplied}, {"rejected", ctx.reloadsRejected}}},
        {"allocations_after_warmup", allocations},
    };
    return report.dump(2) + "\n";
}

Result<std::filesystem::path> writeDeadlineReport(const std::filesystem::path& stateDir,
                                                  const Engine& engine, const ReportContext& ctx) {
    std::error_code ec;
    std::filesystem::create_directories(stateDir, ec);
    if (ec) return Error{stateDir.string() + ": cannot create state directory: " + ec.message()};
    const std::string text = buildDeadlineReport(engine, ctx);
    const std::string name = "deadline-report-" + std::to_string(ctx.sensorId) + "-" +
                             utcStamp(realtimeNs(), StampStyle::kCompact) + ".json";
    const auto path = stateDir / name;
    const auto tmp = stateDir / (name + ".tmp");
    {
        std::ofstream out(tmp, std::ios::trunc);
        if (!out) return Error{tmp.string() + ": cannot write: " + std::strerror(errno)};
        out << text;
        if (!out.flush()) return Error{tmp.string() + ": write failed"};
    }
    std::filesystem::rename(tmp, path, ec);
    if (ec) return Error{path.string() + ": rename failed: " + ec.message()};
    const auto latest = stateDir / "deadline-report-latest.json";
    const auto latestTmp = stateDir / "deadline-report-latest.json.tmp";
    std::filesystem::copy_file(path, latestTmp, std::filesystem::copy_options::overwrite_existing,
                               ec);
    if (!ec) std::filesystem::rename(latestTmp, latest, ec);
    return path;
}

}  // namespace canopy::service
