#include "canopy/service/deadline_report.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include <nlohmann/json.hpp>

#include "canopy/common/clock.h"
#include "canopy/service/alloc_probe.h"

namespace canopy::service {
namespace {

using nlohmann::json;

double toMs(int64_t ns) {
    return static_cast<double>(ns) / static_cast<double>(kNsPerMs);
}

json stageJson(const LatencyHistogram& h, int64_t deadlineNs, double share) {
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
            {"budget_ms", toMs(static_cast<int64_t>(share * static_cast<double>(deadlineNs)))},
            {"over_period", s.count ? h.percentileNs(1.0) > deadlineNs : false},
            {"histogram_bin_ms", toMs(LatencyHistogram::kBinWidthNs)},
            {"histogram", bins}};
}

// One miss's time per part, by stage name (end_to_end included).
json partsJson(const StageTimes& partNs) {
    json parts = json::object();
    for (const StageInfo& part : kStages) parts[part.name] = toMs(partNs[stageIndex(part.stage)]);
    return parts;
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
    Health snap;
    engine.fillSnapshot(snap);
    const double durationS =
        static_cast<double>(nowMono - ctx.startMonoNs) / static_cast<double>(kNsPerS);

    json stages = json::object();
    for (const StageInfo& stage : kStages) {
        stages[stage.name] = stageJson(engine.histogram(stage.stage), ctx.deadlineNs,
                                       kDeadlineShare[stageIndex(stage.stage)]);
    }
    json misses = json::array();
    for (const MissEvent& m : engine.missEvents()) {
        misses.push_back({{"frame", m.frameSequence},
                          {"t_s", static_cast<double>(m.captureMonoNs - ctx.startMonoNs) /
                                      static_cast<double>(kNsPerS)},
                          {"end_to_end_ms", toMs(m.endToEndNs)},
                          {"lateness_ms", toMs(m.latenessNs)},
                          {"stage", stageName(m.worstStage)},
                          {"stage_ms", toMs(m.worstStageNs)},
                          {"parts_ms", partsJson(m.partNs)}});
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
          {"state", toString(snap.sourceState)},
          {"faults", snap.sourceFaults},
          {"timeouts", snap.sourceTimeouts},
          {"skipped", snap.sourceSkipped}}},
        {"started_utc", utcStamp(ctx.startRealtimeNs, StampStyle::kIso)},
        {"written_utc", utcStamp(nowReal, StampStyle::kIso)},
        {"duration_s", durationS},
        {"frame_period_ms", toMs(ctx.framePeriodNs)},
        {"deadline_ms", toMs(ctx.deadlineNs)},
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

namespace {

constexpr const char* kReportPrefix = "deadline-report-";
constexpr const char* kTempSuffix = ".tmp";

std::string errnoText(const std::string& what, const std::filesystem::path& file) {
    return file.string() + ": " + what + ": " + std::strerror(errno);
}

// Every byte of `text` to `fd`, retrying short writes and EINTR.
bool writeAll(int fd, const std::string& text) {
    size_t done = 0;
    while (done < text.size()) {
        const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return false;
        done += static_cast<size_t>(n);
    }
    return true;
}

// <path>.tmp written, fsync'ed and renamed over <path>; the temp file is
// removed on any failure, and errno is kept for the message.
Status writeFileAtomically(const std::filesystem::path& path, const std::string& text) {
    const std::filesystem::path tmp = path.string() + kTempSuffix;
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0640);
    if (fd < 0) return Error{errnoText("cannot create", tmp)};
    std::string failure;
    if (!writeAll(fd, text)) failure = errnoText("write failed", tmp);
    if (failure.empty() && ::fsync(fd) != 0) failure = errnoText("fsync failed", tmp);
    if (::close(fd) != 0 && failure.empty()) failure = errnoText("close failed", tmp);
    if (failure.empty() && ::rename(tmp.c_str(), path.c_str()) != 0) {
        failure = errnoText("rename to " + path.filename().string() + " failed", tmp);
    }
    if (!failure.empty()) {
        ::unlink(tmp.c_str());
        return Error{failure};
    }
    return {};
}

}  // namespace

Result<std::filesystem::path> writeDeadlineReport(const std::filesystem::path& stateDir,
                                                  const Engine& engine, const ReportContext& ctx) {
    std::error_code ec;
    std::filesystem::create_directories(stateDir, ec);
    if (ec) return Error{stateDir.string() + ": cannot create state directory: " + ec.message()};
    const std::string text = buildDeadlineReport(engine, ctx);
    const std::string name = std::string(kReportPrefix) + std::to_string(ctx.sensorId) + "-" +
                             utcStamp(realtimeNs(), StampStyle::kCompact) + ".json";
    const auto path = stateDir / name;
    if (Status s = writeFileAtomically(path, text); !s) return s.error();
    const auto latest = stateDir / (std::string(kReportPrefix) + "latest.json");
    if (Status s = writeFileAtomically(latest, text); !s) {
        return Error{s.error().message + " (" + path.filename().string() + " was written)"};
    }
    return path;
}

Result<int> prepareStateDir(const std::filesystem::path& stateDir, bool removeStaleTemps) {
    std::error_code ec;
    std::filesystem::create_directories(stateDir, ec);
    if (ec) return Error{stateDir.string() + ": cannot create state directory: " + ec.message()};
    const auto probe = stateDir / (".canopyd-write-probe-" + std::to_string(::getpid()));
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0640);
    if (fd < 0)
        return Error{errnoText("state directory not writable (cannot create a file)", stateDir)};
    const bool wrote = writeAll(fd, "probe\n");
    const std::string writeError = wrote ? "" : errnoText("state directory not writable", stateDir);
    ::close(fd);
    ::unlink(probe.c_str());
    if (!wrote) return Error{writeError};
    int removed = 0;
    if (!removeStaleTemps) return removed;
    for (const auto& entry : std::filesystem::directory_iterator(stateDir, ec)) {
        const std::string file = entry.path().filename().string();
        const bool stale = file.rfind(kReportPrefix, 0) == 0 && file.size() > 4 &&
                           file.compare(file.size() - 4, 4, kTempSuffix) == 0;
        if (stale && std::filesystem::remove(entry.path(), ec)) ++removed;
    }
    return removed;
}

}  // namespace canopy::service
