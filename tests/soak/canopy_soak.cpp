// canopy-soak: the hardware-in-loop soak tool (docs/operations.md, "Soak runs").
//
// Runs canopyd in real time on the simulated Bumblebee2 (or the real camera
// with --source dc1394) under a supervisor that acts as systemd does for
// canopyd.service: NOTIFY_SOCKET, WATCHDOG_USEC, SIGABRT then SIGKILL when
// the pings stop, Restart=on-failure within a start limit. A planner-side
// subscriber (canopy_dds, in process) records maps, health and deadline
// misses; a second subscriber (canopy-view, a child) is stalled and killed
// on schedule. Faults are injected on a schedule, each is checked for
// detection and recovery, and the run ends with PASS/FAIL checks.
//
// Output folder: soak-log.jsonl (canopy-soak-log/1, one JSON object a line),
// canopyd-<run>.log, reports/ (the daemon's deadline reports) and report/
// (canopy-report on all of it). Exit 0 when every check passed, 1 when one
// failed, 2 on bad arguments or set-up errors.
//
// This file only wires the parts: soak_options (command line), soak_supervisor
// (the unit, canopy-view, /proc), soak_recorder (planner side, platform
// probe), soak_schedule (the faults, with soak_config), soak_verdict (checks).
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "canopy/dds/subscriber.h"
#include "platform_probe.h"
#include "soak_checks.h"
#include "soak_config.h"
#include "soak_faults.h"
#include "soak_log.h"
#include "soak_options.h"
#include "soak_process.h"
#include "soak_recorder.h"
#include "soak_schedule.h"
#include "soak_supervisor.h"
#include "soak_verdict.h"

#ifndef CANOPY_SOAK_BIN_DIR
#define CANOPY_SOAK_BIN_DIR "."
#endif
#ifndef CANOPY_SOAK_CYCLONEDDS_URI
#define CANOPY_SOAK_CYCLONEDDS_URI ""
#endif

namespace canopy::soak {
namespace {

namespace fs = std::filesystem;

constexpr int kExitPass = 0;
constexpr int kExitFail = 1;
constexpr int kExitUsage = 2;
constexpr int kPollSliceMs = 20;  // bounds every reaction of the loop

volatile std::sig_atomic_t gStop = 0;
void onSignal(int /*signo*/) {
    gStop = 1;
}

class Soak {
  public:
    explicit Soak(Options o) : o_(std::move(o)) {}
    int run();

  private:
    bool setUp();
    bool prepareSimSequence();
    void setLimits();
    bool openPlannerSide();
    void logStart(const std::vector<FaultPlan>& plan);
    void step();
    int finish();

    Options o_;
    SoakClock clock_;
    SoakLog log_;
    SoakRecords rec_;
    fs::path tmpDir_;
    fs::path reportsDir_;
    bool lockMemory_ = true;
    std::unique_ptr<NotifySocket> notify_;
    std::unique_ptr<PlannerSide> planner_;
    std::unique_ptr<DaemonConfig> config_;
    std::unique_ptr<FaultSchedule> schedule_;
    std::unique_ptr<Unit> unit_;
    std::unique_ptr<ViewProcess> view_;
    std::unique_ptr<ProcessSampler> procs_;
    std::unique_ptr<ProbeRecorder> probe_;
};

// ---- set-up -------------------------------------------------------------------

bool Soak::prepareSimSequence() {
    if (!o_.simPath.empty()) return true;
    o_.simPath = o_.output / "sim-sequence";
    if (fs::exists(o_.simPath / "raw" / "raw.yaml")) return true;
    const std::vector<std::string> argv = {o_.binDir + "/canopy-sim",
                                           "--preset",
                                           "moderate",
                                           "--seed",
                                           "7",
                                           "--frames",
                                           "30",
                                           "--width",
                                           std::to_string(o_.widthPx),
                                           "--height",
                                           std::to_string(o_.heightPx),
                                           "--fps",
                                           std::to_string(o_.fps),
                                           "--raw",
                                           "--frame-info",
                                           "--output",
                                           o_.simPath.string()};
    const pid_t pid = spawnLogged(argv, {}, o_.output / "canopy-sim.log");
    if (pid < 0) {
        std::fprintf(stderr, "canopy-soak: cannot run %s: %s\n", argv[0].c_str(),
                     std::strerror(errno));
        return false;
    }
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        std::fprintf(stderr, "canopy-soak: canopy-sim failed (%s), see %s\n",
                     describeWaitStatus(status).c_str(), (o_.output / "canopy-sim.log").c_str());
        return false;
    }
    return true;
}

// The unit's resource limits.
void Soak::setLimits() {
    // No core files from the watchdog's SIGABRT (a soak would fill the disk).
    const rlimit noCore{0, 0};
    setrlimit(RLIMIT_CORE, &noCore);
    // LimitMEMLOCK=infinity, as the unit grants: with a small limit,
    // mlockall(MCL_FUTURE) can succeed and later allocations then fail.
    const rlimit unlimited{RLIM_INFINITY, RLIM_INFINITY};
    if (!o_.normalScheduling && setrlimit(RLIMIT_MEMLOCK, &unlimited) != 0) {
        std::fprintf(stderr, "canopy-soak: cannot raise RLIMIT_MEMLOCK (%s): lock_memory off\n",
                     std::strerror(errno));
        lockMemory_ = false;
    }
}

bool Soak::openPlannerSide() {
    dds::SubscriberConfig sc;
    sc.domainId = static_cast<uint32_t>(o_.domainId);
    sc.framePeriodS = 1.0 / o_.fps;  // the daemon's map DEADLINE is 2 of these
    auto sub = dds::Subscriber::create(sc);
    if (!sub) {
        std::fprintf(stderr, "canopy-soak: DDS subscriber: %s\n", sub.error().message.c_str());
        return false;
    }
    planner_ = std::make_unique<PlannerSide>(
        std::make_unique<Recorder>(std::move(sub.value()), clock_), log_, rec_);
    return true;
}

bool Soak::setUp() {
    if (o_.output.empty()) o_.output = "soak-" + utcNow();
    std::error_code ec;
    o_.output = fs::absolute(o_.output);
    reportsDir_ = o_.output / "reports";
    fs::create_directories(reportsDir_, ec);
    if (ec || !log_.open(o_.output / "soak-log.jsonl")) {
        std::fprintf(stderr, "canopy-soak: %s: cannot create the output folder\n",
                     o_.output.c_str());
        return false;
    }
    lockMemory_ = !o_.normalScheduling;
    if (o_.domainId < 0) o_.domainId = 100 + static_cast<int>(getpid() % 100);
    if (std::getenv("CYCLONEDDS_URI") == nullptr && std::string(CANOPY_SOAK_CYCLONEDDS_URI) != "")
        setenv("CYCLONEDDS_URI", CANOPY_SOAK_CYCLONEDDS_URI, 1);
    setLimits();
    std::string tmpl = (fs::temp_directory_path() / "canopy-soak-XXXXXX").string();
    if (mkdtemp(tmpl.data()) == nullptr) return false;
    tmpDir_ = tmpl;
    notify_ = std::make_unique<NotifySocket>(tmpDir_ / "notify.sock");
    if (!notify_->ok()) {
        std::fprintf(stderr, "canopy-soak: %s: cannot bind the notify socket\n",
                     notify_->path().c_str());
        return false;
    }
    config_ =
        std::make_unique<DaemonConfig>(o_, o_.output / "canopyd.toml", reportsDir_, lockMemory_);
    if (o_.source == "sim" && !prepareSimSequence()) return false;
    // Soak time 0 is now, after the (slow) rendering of the sim sequence.
    clock_.start();
    return openPlannerSide();
}

void Soak::logStart(const std::vector<FaultPlan>& plan) {
    log_.write(Json{{"type", "start"},
                    {"schema", kLogSchema},
                    {"t", 0},
                    {"utc", utcNow()},
                    {"duration_s", o_.durationS},
                    {"source", o_.source},
                    {"fps", o_.fps},
                    {"deadline_ms", o_.deadlineMs},
                    {"width", o_.widthPx},
                    {"height", o_.heightPx},
                    {"watchdog_s", o_.watchdogS},
                    {"restart_s", o_.restartS},
                    {"start_limit_burst", o_.startLimitBurst},
                    {"start_limit_interval_s", o_.startLimitIntervalS},
                    {"domain", o_.domainId},
                    {"schedule", toString(plan)},
                    {"reports_dir", reportsDir_.string()}});
    std::printf("canopy-soak: %.0f s on %s, output %s\nschedule: %s\n", o_.durationS,
                o_.source.c_str(), o_.output.c_str(), toString(plan).c_str());
}

// ---- main loop and end ----------------------------------------------------------

// One slice: notify lines, the unit, the planner side, the probe, /proc,
// the faults, the second subscriber.
void Soak::step() {
    std::vector<pollfd> fds{{notify_->fd(), POLLIN, 0}};
    poll(fds.data(), fds.size(), kPollSliceMs);
    unit_->readNotify();
    unit_->supervise();
    planner_->drain(unit_->run(), [this](const HealthSeen& h) { schedule_->onHealth(h); });
    probe_->drain();
    procs_->sample(*unit_);
    if (o_.interactive) schedule_->handlePrompt();
    schedule_->run();
    view_->respawnIfDue();
    view_->reapIfExited();
}

int Soak::run() {
    std::vector<FaultPlan> plan;
    if (o_.faults.empty()) {
        plan = defaultSchedule(o_.durationS, o_.cycleS);
    } else {
        auto parsed = parseSchedule(o_.faults);
        if (!parsed) {
            std::fprintf(stderr, "canopy-soak: --faults: %s\n", parsed.error().message.c_str());
            return kExitUsage;
        }
        plan = parsed.value();
    }
    if (!setUp()) return kExitUsage;
    schedule_ = std::make_unique<FaultSchedule>(plan, o_, clock_, log_, *config_, rec_);
    UnitSettings unit{o_.binDir,   o_.output,          config_->file(),       o_.watchdogS,
                      o_.restartS, o_.startLimitBurst, o_.startLimitIntervalS};
    unit_ = std::make_unique<Unit>(std::move(unit), clock_, log_, *notify_, rec_, *schedule_);
    view_ = std::make_unique<ViewProcess>(o_.binDir, o_.output, o_.domainId, o_.fps, clock_, log_);
    procs_ = std::make_unique<ProcessSampler>(clock_, log_, rec_);
    schedule_->setTargets({unit_.get(), view_.get(), planner_.get()});
    logStart(plan);
    logRealtimeNeighbours(clock_, log_, -1, "at start");
    probe_ = std::make_unique<ProbeRecorder>(std::make_unique<PlatformProbe>(clock_.mono0S()), log_,
                                             rec_);
    view_->spawn();
    unit_->start();
    while (!gStop && clock_.nowS() < o_.durationS && unit_->state() != UnitState::kFailed) step();
    return finish();
}

int Soak::finish() {
    const bool interrupted = gStop != 0;
    if (unit_->state() != UnitState::kFailed && unit_->pid() > 0) {
        unit_->stop(false);
        while (unit_->pid() > 0) {
            poll(nullptr, 0, kPollSliceMs);
            unit_->readNotify();
            unit_->supervise();
            planner_->drain(unit_->run(), [this](const HealthSeen& h) { schedule_->onHealth(h); });
        }
    }
    rec_.faults = schedule_->finish();
    view_->stop();
    rec_.endS = clock_.nowS();
    logFaultResults(rec_, log_);
    probe_->finish();
    const RunEnd end{interrupted, unit_->state() == UnitState::kFailed, toString(unit_->state()),
                     unit_->run()};
    bool all = judge(rec_, o_, end, log_);
    planner_->stop();
    std::error_code ec;
    notify_.reset();
    fs::remove_all(tmpDir_, ec);
    if (!o_.noReport) all = runReport(o_, reportsDir_) && all;
    return all ? kExitPass : kExitFail;
}

}  // namespace
}  // namespace canopy::soak

// Exceptions (out of memory, a filesystem error in set-up) end here as a
// message and exit 2.
int main(int argc, char** argv) try {
    using namespace canopy::soak;
    Options options;
    if (auto exit = parseOptions(argc, argv, CANOPY_SOAK_BIN_DIR, options)) return *exit;
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    std::signal(SIGPIPE, SIG_IGN);
    Soak soak(options);
    return soak.run();
} catch (const std::exception& e) {
    std::fprintf(stderr, "canopy-soak: %s\n", e.what());
    return canopy::soak::kExitUsage;
}
