// The supervisor loop: see supervisor.h.
#include "canopy/service/supervisor.h"

#include <malloc.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>

#include <opencv2/core/utility.hpp>

#include "canopy/common/clock.h"
#include "canopy/common/log.h"
#include "canopy/common/posix_call.h"
#include "canopy/service/alloc_probe.h"
#include "canopy/service/daemon_signals.h"
#include "canopy/service/dds_sink.h"
#include "canopy/service/deadline_report.h"
#include "canopy/service/engine.h"
#include "canopy/service/log_events.h"
#include "canopy/service/pipeline_factory.h"
#include "canopy/service/preflight.h"
#include "canopy/service/systemd_notifier.h"

namespace canopy::service {
namespace {

constexpr const char* kLog = "canopyd";

void logError(const std::string& m) {
    logMessage(LogLevel::kError, kLog, m);
}
void logWarning(const std::string& m) {
    logMessage(LogLevel::kWarning, kLog, m);
}
void logInfo(const std::string& m) {
    logMessage(LogLevel::kInfo, kLog, m);
}

// The supervisor's POSIX calls. poll: EINTR is an outcome, as the loop
// recomputes its timeout and polls again.
// With dds.refuse_duplicate_sensor, how long start-up waits for another
// writer with our sensor_id: DDS discovery on one host or LAN takes well
// under this, and a running canopyd's last health arrives with it
// (TRANSIENT_LOCAL). The wait ends as soon as one is seen.
constexpr double kDuplicateDiscoveryS = 2.0;

constexpr PosixCall kMlockall{.name = "mlockall"};
constexpr PosixCall kSigmask{.name = "pthread_sigmask", .failure = PosixFailure::kReturnsErrno};
constexpr PosixCall kSignalfd{.name = "signalfd"};
constexpr PosixCall kPoll{.name = "poll", .outcomeErrnos = {EINTR}};

// mlockall + keep glibc from returning memory (which would re-fault later).
void lockMemory(bool wanted) {
    if (!wanted) return;
    mallopt(M_TRIM_THRESHOLD, -1);
    mallopt(M_MMAP_MAX, 0);
    if (const auto locked = posixCall(kMlockall, ::mlockall, MCL_CURRENT | MCL_FUTURE);
        !locked.ok()) {
        logWarning(std::string("mlockall failed (") + locked.errnoText() +
                   "); running with pageable memory. Grant LimitMEMLOCK=infinity.");
    }
}

int64_t deadlineNsOf(const ServiceConfig& c) {
    return static_cast<int64_t>(c.deadlineMs * static_cast<double>(kNsPerMs));
}

// checkIntervalNs: how often the supervisor checks progress. Every frame-path
// wait is bounded well below it, so an idle but healthy thread still beats
// in every interval and only a stuck one withholds the watchdog.
EngineConfig engineConfigFrom(const ServiceConfig& c, int64_t checkIntervalNs) {
    constexpr int64_t kWaitsPerCheck = 4;
    constexpr int64_t kMaxIdleWaitNs = 100 * kNsPerMs;
    EngineConfig e;
    e.poolFrames = c.poolFrames;
    e.poolResults = c.poolResults;
    e.deadlineNs = deadlineNsOf(c);
    e.readTimeoutNs = std::min(static_cast<int64_t>(c.captureTimeoutMs) * kNsPerMs,
                               checkIntervalNs / kWaitsPerCheck);
    e.idleWaitNs = std::min(kMaxIdleWaitNs, checkIntervalNs / kWaitsPerCheck);
    e.waitForSlots = c.replay.pacing == drivers::ReplayPacing::kAsFastAsConsumed;
    e.exitAtEnd = c.exitAtEnd;
    e.maxMissEvents = c.maxMissEvents;
    e.threads = c.threads;
    e.testStallFrame = c.test.stallFrame;
    e.testStallNs = c.test.stallMs * kNsPerMs;
    return e;
}

class Supervisor {
  public:
    Supervisor(const DaemonOptions& options, ServiceConfig config)
        : options_(options),
          config_(std::move(config)),
          notifier_(SystemdNotifier::fromEnvironment()) {}

    int run();

  private:
    Status startUp();
    Status openSignals();
    void handleSignal(int signo);
    void reload();
    Status applyCameraExposure(const ServiceConfig& next);
    void checkProgress(int64_t nowNs);
    void publishStatus(int64_t nowNs);
    void noteSourceState();
    void noteDuplicateSensor(const dds::DuplicateSensor& duplicate);
    std::string duplicateText(const dds::DuplicateSensor& duplicate) const;
    bool writeReport(const char* reason);
    void applySupervisorKeys();
    std::string statusLine(const Health& snap) const;

    DaemonOptions options_;
    ServiceConfig config_;
    SystemdNotifier notifier_;
    std::unique_ptr<Engine> engine_;
    SensorIdWatch* sensorWatch_ = nullptr;  // the engine's sink's; set with engine_
    uint32_t duplicateWriters_ = 0;         // as the last check found them
    ReportContext report_;
    int signalFd_ = -1;
    bool stopRequested_ = false;

    int64_t checkIntervalNs_ = 0;
    int64_t nextCheckNs_ = 0;
    int64_t nextStatusNs_ = 0;
    int64_t deadlineNs_ = 0;  // run_duration_s end, 0 = none
    std::array<uint64_t, kThreadCount> lastBeats_{};
    std::string stalled_;  // thread names without progress in the last interval
    uint64_t healthSequence_ = 0;
    uint64_t lastPublished_ = 0;
    int64_t lastStatusNs_ = 0;
    drivers::SourceState sourceState_ = drivers::SourceState::kRunning;
    uint64_t recoveriesSeen_ = 0;
    std::filesystem::path stateDir_;  // resolved once: --state-dir, config, environment
    int64_t startNs_ = 0;
    int64_t statusIntervalNs_ = 0;
    std::string lastReload_;   // "", "applied" or "rejected: <why>", until the next reload
    std::string reportError_;  // the last report write's error, until one succeeds
    uint64_t reportWriteFailures_ = 0;
};

LoadOptions loadOptions(const DaemonOptions& options) {
    LoadOptions o;
    o.allowTestKeys = options.allowTestKeys;
    return o;
}

std::filesystem::path stateDirFor(const DaemonOptions& options, const ServiceConfig& config) {
    ServiceConfig forDir = config;
    if (!options.stateDirOverride.empty()) forDir.stateDir = options.stateDirOverride;
    return resolveStateDir(forDir);
}

// The [service] keys the supervisor itself reads, live on a reload.
void Supervisor::applySupervisorKeys() {
    statusIntervalNs_ = static_cast<int64_t>(config_.statusIntervalMs) * kNsPerMs;
    deadlineNs_ = config_.runDurationS > 0
                      ? startNs_ + static_cast<int64_t>(config_.runDurationS * kNsPerS)
                      : 0;
}

Status Supervisor::openSignals() {
    // Blocked again (main() did so first, blockDaemonSignals) for callers
    // that run the supervisor without canopyd's main, such as tests.
    const sigset_t set = daemonSignalSet();
    const auto blocked = posixCall(kSigmask, ::pthread_sigmask, SIG_BLOCK, &set, nullptr);
    if (!blocked.ok()) return blocked.toStatus();
    const auto opened = posixCall(kSignalfd, ::signalfd, -1, &set, SFD_CLOEXEC | SFD_NONBLOCK);
    if (!opened.ok()) return opened.toStatus();
    signalFd_ = opened.value();
    return Status::success();
}

Status Supervisor::startUp() {
    // An unwritable state dir would lose the report at stop: refuse to start.
    auto stateDir = prepareStateDir(stateDir_, true);
    if (!stateDir) return stateDir.error();
    if (stateDir.value() > 0) {
        logInfo("state dir: removed " + std::to_string(stateDir.value()) +
                " temp file(s) left by an interrupted report write");
    }
    lockMemory(config_.lockMemory);
    // OpenCV runs sequentially inside the perception thread: its own thread
    // pool would allocate and compete with our pinned threads.
    cv::setNumThreads(0);
    if (options_.countAllocations) {
        report_.allocationCounting = startAllocationCounting();
        if (!report_.allocationCounting) {
            logWarning(
                "--count-allocations: osrf memory_tools interposer not preloaded "
                "(LD_PRELOAD=libosrf_memory_tools_interpose.so); not counting");
        }
    }
    auto source = makeSource(config_);
    if (!source) return source.error();
    auto pipelineConfig = makePipelineConfig(config_, source.value()->geometry());
    if (!pipelineConfig) return pipelineConfig.error();
    auto pipeline = algo::Pipeline::create(pipelineConfig.value());
    if (!pipeline) return Error{"perception: " + pipeline.error().message};
    const double fps = source.value()->geometry().fps;
    report_.framePeriodNs = static_cast<int64_t>(static_cast<double>(kNsPerS) / fps);
    SensorIdWatch* watch = nullptr;
    auto sink = makeDdsSink(config_, fps, &watch);
    if (!sink) return Error{"dds: " + sink.error().message};
    if (config_.dds.refuseDuplicateSensor) {
        if (const dds::DuplicateSensor d = watch->check(kDuplicateDiscoveryS); d.writers > 0) {
            return Error{duplicateText(d) + ": refusing to start (dds.refuse_duplicate_sensor)"};
        }
    }
    report_.sourceKind = source.value()->kind();
    auto engine =
        Engine::create(engineConfigFrom(config_, checkIntervalNs_), std::move(source.value()),
                       std::move(pipeline.value()), std::move(sink.value()));
    if (!engine) return engine.error();
    engine_ = std::move(engine.value());
    sensorWatch_ = watch;
    noteDuplicateSensor(sensorWatch_->check(0.0));
    if (Status s = engine_->start(); !s) return s;
    for (const auto& w : engine_->startWarnings()) logWarning(w);
    if (std::string w =
            applyToCurrentThread(config_.threads[static_cast<size_t>(ThreadRole::kSupervisor)]);
        !w.empty()) {
        logWarning(w);
    }
    return {};
}

bool Supervisor::writeReport(const char* reason) {
    if (!engine_) return false;
    report_.reason = reason;
    auto path = writeDeadlineReport(stateDir_, *engine_, report_);
    if (path) {
        logEvent(LogEvent::kReportWritten, LogLevel::kInfo, kLog,
                 "deadline report written: " + path->string());
        reportError_.clear();
        return true;
    }
    ++reportWriteFailures_;
    reportError_ = path.error().message;
    logEvent(LogEvent::kReportFailed, LogLevel::kError, kLog,
             "deadline report: " + path.error().message, nullptr, true);
    return false;
}

// Gain/shutter/AE keys reach the running camera without a restart: the
// source validates them and its capture thread applies them between frames.
// A replay source has no camera: the keys are kept for the next start.
Status Supervisor::applyCameraExposure(const ServiceConfig& next) {
    if (!cameraExposureChanged(config_, next) || config_.sourceKind == SourceKind::kReplay) {
        return {};
    }
    if (Status s = engine_->requestSourceExposure(cameraExposure(next)); !s) {
        return Error{"source.camera exposure: " + s.error().message};
    }
    const auto& e = next.camera.bumblebee;
    logInfo("reload: camera exposure handed to the capture thread (gain " +
            std::string(drivers::toString(e.exposure.gain.mode)) + " " +
            std::to_string(e.exposure.gain.value) + " dB, shutter " +
            drivers::toString(e.exposure.shutter.mode) + " " +
            std::to_string(e.exposure.shutter.value) + " ms, auto_exposure " +
            (e.autoExposure.enabled ? "on" : "off") + ")");
    return {};
}

void Supervisor::reload() {
    notifier_.reloading();
    auto next = loadConfig(options_.configFile, loadOptions(options_));
    std::string why;
    if (!next) {
        why = next.error().message;
    } else if (std::string keys = keysNeedingRestart(config_, next.value()); !keys.empty()) {
        why = "these keys changed and need a restart: " + keys;
    } else if (auto pc = makePipelineConfig(next.value(), engine_->source().geometry()); !pc) {
        why = pc.error().message;
    } else if (auto p = algo::Pipeline::create(pc.value()); !p) {
        why = "perception: " + p.error().message;
    } else if (Status e = applyCameraExposure(next.value()); !e) {
        why = e.error().message;
    } else {
        engine_->replacePipeline(std::move(p.value()));
        engine_->setTestStall(next->test.stallFrame, next->test.stallMs * kNsPerMs);
        config_ = std::move(next.value());
        applySupervisorKeys();
        ++report_.reloadsApplied;
        lastReload_ = "applied";
        logEvent(LogEvent::kReloadApplied, LogLevel::kInfo, kLog,
                 "reload: applied " + options_.configFile.string());
        notifier_.ready();
        return;
    }
    ++report_.reloadsRejected;
    // Kept in STATUS= until the next reload (statusLine).
    lastReload_ = "rejected: " + why.substr(0, why.find('\n'));
    logEvent(LogEvent::kReloadRejected, LogLevel::kError, kLog,
             "reload rejected, keeping the running config: " + why, nullptr, true);
    notifier_.status("reload " + lastReload_);
    notifier_.ready();
}

void Supervisor::handleSignal(int signo) {
    switch (signo) {
        case SIGTERM:
        case SIGINT:
            stopRequested_ = true;
            break;
        case SIGHUP:
            reload();
            break;
        case SIGUSR1:
            writeReport("sigusr1");
            break;
        default:
            logEvent(LogEvent::kSignalIgnored, LogLevel::kWarning, kLog,
                     std::string("signal ") + std::to_string(signo) + " (" + strsignal(signo) +
                         ") has no use in canopyd: ignored");
            break;
    }
}

// The watchdog ping means "every frame-path stage made progress since the
// last ping": a heartbeat that did not move withholds the ping.
void Supervisor::checkProgress(int64_t nowNs) {
    const auto beats = engine_->heartbeats();
    std::string stalled;
    for (int t = 0; t < kThreadCount; ++t) {
        if (static_cast<ThreadRole>(t) == ThreadRole::kSupervisor) continue;
        if (beats[static_cast<size_t>(t)] == lastBeats_[static_cast<size_t>(t)]) {
            stalled += (stalled.empty() ? "" : ",") +
                       std::string(config_.threads[static_cast<size_t>(t)].name);
        }
    }
    lastBeats_ = beats;
    if (stalled.empty()) {
        if (notifier_.watchdogPingIntervalNs() > 0) {
            notifier_.watchdogPing();
            ++report_.watchdogPings;
        }
        if (!stalled_.empty()) {
            logEvent(LogEvent::kProgressResumed, LogLevel::kInfo, kLog,
                     "progress resumed: " + stalled_, stalled_.c_str());
        }
    } else {
        ++report_.watchdogWithheld;
        if (stalled != stalled_) {
            logEvent(LogEvent::kStageStalled, LogLevel::kError, kLog,
                     "no progress in stage(s) " + stalled + ": watchdog ping withheld",
                     stalled.c_str(), true);
        }
        notifier_.status("STALLED stage=" + stalled + " (no progress for " +
                         std::to_string(checkIntervalNs_ / kNsPerMs) + " ms)");
    }
    stalled_ = stalled;
    nextCheckNs_ = nowNs + checkIntervalNs_;
}

std::string Supervisor::statusLine(const Health& s) const {
    char line[256];
    const uint64_t drops = s.dropsTotal();
    const auto& e2e = s.stages[stageIndex(Stage::kEndToEnd)];
    // Camera sources add the gain and shutter in effect (not for replay).
    char exposure[64] = "";
    if (std::isfinite(s.cameraGainDb) && std::isfinite(s.cameraShutterMs)) {
        std::snprintf(exposure, sizeof(exposure), " gain=%.2fdB shutter=%.3fms",
                      static_cast<double>(s.cameraGainDb), static_cast<double>(s.cameraShutterMs));
    }
    std::snprintf(line, sizeof(line),
                  "fps=%.1f e2e_p99=%.1fms misses=%llu drops=%llu faults=%llu source=%s%s%s%s",
                  s.fps, static_cast<double>(e2e.p99Ns) / static_cast<double>(kNsPerMs),
                  static_cast<unsigned long long>(s.deadlineMisses),
                  static_cast<unsigned long long>(drops),
                  static_cast<unsigned long long>(s.sourceFaults), toString(s.sourceState),
                  exposure, stalled_.empty() ? "" : " STALLED stage=", stalled_.c_str());
    std::string out = line;
    if (reportWriteFailures_ > 0 && !reportError_.empty()) {
        out += " REPORT_WRITE_FAILED=" + std::to_string(reportWriteFailures_) + " (" +
               reportError_ + ")";
    }
    if (const std::string detail = engine_->source().stateDetail();
        !detail.empty() && s.sourceState != SourceState::kRunning) {
        out += " (" + detail + ")";
    }
    if (!lastReload_.empty()) out += " last_reload=" + lastReload_;
    if (duplicateWriters_ > 0) {
        out += " DUPLICATE_SENSOR_ID=" + std::to_string(config_.sensorId) +
               " writers=" + std::to_string(duplicateWriters_);
    }
    return out;
}

std::string Supervisor::duplicateText(const dds::DuplicateSensor& duplicate) const {
    return "dds: sensor_id " + std::to_string(config_.sensorId) + " is also published on domain " +
           std::to_string(config_.dds.domainId) + " by " + std::to_string(duplicate.writers) +
           " other writer(s) (first: GUID " + duplicate.writerGuid +
           "), so the two streams interleave; give each canopyd its own service.sensor_id";
}

// Supervisor thread: logs when another writer with our sensor_id appears or
// the last one goes; STATUS= and health carry the count meanwhile.
void Supervisor::noteDuplicateSensor(const dds::DuplicateSensor& duplicate) {
    if (duplicate.writers > duplicateWriters_) {
        logError(duplicateText(duplicate));
    } else if (duplicate.writers == 0 && duplicateWriters_ > 0) {
        logInfo("dds: no other writer with sensor_id " + std::to_string(config_.sensorId) +
                " any more");
    }
    duplicateWriters_ = duplicate.writers;
}

void Supervisor::publishStatus(int64_t nowNs) {
    Health snap;
    engine_->fillSnapshot(snap);
    engine_->closeHealthPeriod(snap.stages);  // the wire's stages: this period only
    snap.sequence = healthSequence_++;
    snap.stampRealtimeNs = realtimeNs();
    const double dtS = static_cast<double>(nowNs - lastStatusNs_) / static_cast<double>(kNsPerS);
    snap.fps = dtS > 0 ? static_cast<double>(snap.framesPublished - lastPublished_) / dtS : 0.0;
    lastPublished_ = snap.framesPublished;
    lastStatusNs_ = nowNs;
    std::strncpy(snap.stalledStage.data(), stalled_.c_str(), snap.stalledStage.size() - 1);
    noteDuplicateSensor(sensorWatch_->check(0.0));
    snap.duplicateWriters = duplicateWriters_;
    if (!engine_->submitHealth(snap)) logWarning("health: publish thread behind, sample dropped");
    if (stalled_.empty()) notifier_.status(statusLine(snap));
    engine_->collectRetired();
    nextStatusNs_ = nowNs + statusIntervalNs_;
}

// Logs camera loss (as sampled here, once per loop) and every completed
// recovery with the driver's own lost -> running time, so recoveries faster
// than this loop are logged too. The driver never logs from its threads.
void Supervisor::noteSourceState() {
    const drivers::FrameSource& source = engine_->source();
    const drivers::SourceState state = source.state();
    if (state != sourceState_ && sourceState_ == drivers::SourceState::kRunning &&
        (state == drivers::SourceState::kLost || state == drivers::SourceState::kRecovering)) {
        const std::string detail = source.stateDetail();
        logEvent(LogEvent::kCameraLost, LogLevel::kWarning, kLog,
                 std::string("source ") + source.kind() + ": camera " + toString(state) +
                     (detail.empty() ? ", reopening" : ": " + detail),
                 "capture", true);
    }
    sourceState_ = state;
    const uint64_t recoveries = source.counters().recoveries.load(std::memory_order_acquire);
    if (recoveries == recoveriesSeen_) return;
    recoveriesSeen_ = recoveries;
    const int64_t tookNs = source.counters().lastRecoveryNs.load(std::memory_order_relaxed);
    logEvent(LogEvent::kCameraRecovered, LogLevel::kInfo, kLog,
             std::string("source ") + source.kind() + ": camera recovered (recovery " +
                 std::to_string(recoveries) + "), lost -> running in " +
                 std::to_string(tookNs / kNsPerMs) + " ms",
             "capture");
}

int Supervisor::run() {
    report_.sensorId = config_.sensorId;
    report_.configFile = options_.configFile.string();
    report_.startRealtimeNs = realtimeNs();
    report_.startMonoNs = monotonicNs();
    report_.deadlineNs = deadlineNsOf(config_);
    if (Status s = openSignals(); !s) {
        logError(s.error().message);
        return 1;
    }
    stateDir_ = stateDirFor(options_, config_);
    const int64_t statusNs = static_cast<int64_t>(config_.statusIntervalMs) * kNsPerMs;
    checkIntervalNs_ =
        notifier_.watchdogPingIntervalNs() > 0 ? notifier_.watchdogPingIntervalNs() : statusNs;
    if (Status s = startUp(); !s) {
        logEvent(LogEvent::kStartupFailed, LogLevel::kError, kLog,
                 "start-up failed: " + s.error().message, nullptr, true);
        notifier_.status("start-up failed: " + s.error().message.substr(0, 200));
        return 1;
    }
    startNs_ = monotonicNs();
    applySupervisorKeys();
    lastStatusNs_ = startNs_;
    nextCheckNs_ = startNs_ + checkIntervalNs_;
    nextStatusNs_ = startNs_ + statusIntervalNs_;
    lastBeats_ = engine_->heartbeats();
    notifier_.ready();
    logEvent(
        LogEvent::kReady, LogLevel::kInfo, kLog,
        "ready: source=" + report_.sourceKind + " sensor_id=" + std::to_string(config_.sensorId) +
            " watchdog_ping_ms=" + std::to_string(notifier_.watchdogPingIntervalNs() / kNsPerMs));
    int exitCode = 0;
    while (!stopRequested_) {
        const int64_t now = monotonicNs();
        if (now >= nextCheckNs_) checkProgress(now);
        if (now >= nextStatusNs_) publishStatus(now);
        noteSourceState();
        if (engine_->finished()) break;
        if (engine_->source().fatal()) {
            // The source gave up recovering (camera gone too long): exit
            // non-zero so systemd's Restart=on-failure starts us afresh.
            logEvent(LogEvent::kSourceFatal, LogLevel::kError, kLog,
                     std::string("source ") + engine_->source().kind() +
                         ": recovery failed for too long; exiting so systemd restarts the service",
                     "capture", true);
            notifier_.status("FATAL: camera lost, recovery timed out");
            exitCode = 1;
            break;
        }
        if (deadlineNs_ > 0 && now >= deadlineNs_) break;
        int64_t wakeNs = std::min(nextCheckNs_, nextStatusNs_);
        if (deadlineNs_ > 0) wakeNs = std::min(wakeNs, deadlineNs_);
        constexpr int64_t kMaxPollNs = 100 * kNsPerMs;  // also notices engine_->finished()
        const int timeoutMs = static_cast<int>(
            std::clamp<int64_t>((wakeNs - now) / kNsPerMs, 0, kMaxPollNs / kNsPerMs));
        pollfd pfd{signalFd_, POLLIN, 0};
        if (const auto polled = posixCall(kPoll, ::poll, &pfd, nfds_t{1}, timeoutMs);
            polled.ok() && polled.value() > 0) {
            signalfd_siginfo info{};
            while (::read(signalFd_, &info, sizeof(info)) == sizeof(info)) {
                handleSignal(static_cast<int>(info.ssi_signo));
            }
        }
    }
    notifier_.stopping();
    notifier_.status("stopping: draining the pipeline");
    logEvent(LogEvent::kStopping, LogLevel::kInfo, kLog, "stopping: draining");
    engine_->stopAndDrain();
    publishStatus(monotonicNs());  // last counters into STATUS
    // The report is the run's record: losing it is a failure, not a clean stop.
    if (!writeReport("exit") && exitCode == 0) exitCode = 1;
    stopAllocationCounting();
    close(signalFd_);
    return exitCode;
}

}  // namespace

int checkConfig(const DaemonOptions& options) {
    auto config = loadConfig(options.configFile, loadOptions(options));
    if (!config) {
        std::fprintf(stderr, "%s\n", config.error().message.c_str());
        return 1;
    }
    if (Status s = preflight(config.value(), stateDirFor(options, config.value())); !s) {
        std::fprintf(stderr, "%s\n", s.error().message.c_str());
        return 1;
    }
    std::printf("%s: valid\n", options.configFile.c_str());
    return 0;
}

int runDaemon(const DaemonOptions& options) {
    auto config = loadConfig(options.configFile, loadOptions(options));
    if (!config) {
        logEvent(LogEvent::kStartupFailed, LogLevel::kError, kLog,
                 "config rejected:\n" + config.error().message, nullptr, true);
        return 1;
    }
    useJournalWhenConnected(config->sensorId);
    Supervisor supervisor(options, std::move(config.value()));
    return supervisor.run();
}

}  // namespace canopy::service
