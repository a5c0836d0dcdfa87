// canopy-soak's fault schedule as it runs (soak_schedule.h).
#include "soak_schedule.h"

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>

namespace canopy::soak {
namespace {

constexpr double kStallLeadS = 0.5;            // stall frame this far ahead of the newest map
constexpr double kPromptTimeoutS = 60.0;       // --interactive: a prompt not answered is skipped
constexpr double kHealthyFpsFraction = 0.8;    // ride-through recovered: fps back to 80 % nominal
constexpr double kRideThroughMaxGapS = 1.0;    // ride-through disturbed: a map gap this long
constexpr double kRideThroughGapSlackS = 0.5;  // ... up to this long after the injection ended
constexpr int kCorruptFrames = 3;              // below max_consecutive_faults (5): no loss
constexpr double kViewRespawnS = 1.0;          // second subscriber back after it was killed
constexpr double kMinSimOffsetS = 0.5;         // a camera fault this close to READY waits a start
// The sim's fault clock starts when the camera first transmits, a little
// before READY=1: camera faults are taken as injected this much earlier
// than READY + offset, so the window and the fault-count baseline cover it.
constexpr double kCameraLeadS = 0.5;

bool cameraDown(const std::string& source) {
    return source == "lost" || source == "recovering";
}

}  // namespace

std::string simFaultsFor(std::vector<FaultState>& faults, int run, double expectedReadyS,
                         double fps) {
    std::string out;
    auto add = [&out](const std::string& item) { out += (out.empty() ? "" : ",") + item; };
    for (auto& f : faults) {
        if (f.phase != 0 || f.out.skipped || !isCameraFault(f.out.plan.kind)) continue;
        const double offset = f.out.plan.atS - expectedReadyS;
        if (offset < kMinSimOffsetS) continue;
        f.run = run;
        f.offsetS = offset;
        char at[32];
        std::snprintf(at, sizeof(at), "@%.3f", offset);
        const double d = f.out.plan.durationS;
        switch (f.out.plan.kind) {
            case FaultKind::kBusReset:
                add(std::string("bus-reset") + at);
                break;
            case FaultKind::kUnplug: {
                char re[32];
                std::snprintf(re, sizeof(re), "@%.3f", offset + d);
                add(std::string("unplug") + at + ",replug" + re);
                break;
            }
            case FaultKind::kTimeout:
                add("stall:" + std::to_string(std::max(1L, std::lround(d * fps))) + at);
                break;
            case FaultKind::kCorrupt:
                add("corrupt:" + std::to_string(kCorruptFrames) + at);
                break;
            default:
                break;
        }
    }
    return out;
}

FaultSchedule::FaultSchedule(const std::vector<FaultPlan>& plan, const Options& o,
                             const SoakClock& clock, SoakLog& log, DaemonConfig& config,
                             SoakRecords& records)
    : o_(o), clock_(clock), log_(log), config_(config), rec_(records) {
    for (const auto& p : plan) {
        FaultState f;
        f.out.plan = p;
        f.out.boundS = recoveryBoundS(p.kind, o_.watchdogS);
        faults_.push_back(f);
    }
}

void FaultSchedule::logFault(const FaultState& f, const std::string& phase,
                             const std::string& detail) {
    const double now = clock_.nowS();
    Json j{{"type", "fault"},
           {"t", round3(now)},
           {"kind", toString(f.out.plan.kind)},
           {"at_s", f.out.plan.atS},
           {"phase", phase}};
    if (!detail.empty()) j["detail"] = detail;
    log_.write(j);
    std::printf("[%8.2f s] fault %s: %s%s%s\n", now, toString(f.out.plan.kind), phase.c_str(),
                detail.empty() ? "" : ": ", detail.c_str());
    std::fflush(stdout);
}

std::string FaultSchedule::daemonLog(int run) const {
    std::ifstream in(o_.output / ("canopyd-" + std::to_string(run) + ".log"));
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// ---- the daemon's lifecycle (UnitObserver) ----------------------------------------

std::string FaultSchedule::beforeStart(int run, double expectedReadyS) {
    if (o_.source == "sim")
        config_.setSimFaults(simFaultsFor(faults_, run, expectedReadyS, o_.fps));
    config_.clearStall();
    if (corruptNextStart_) {
        config_.writeCorrupt();
        corruptNextStart_ = false;
    } else {
        config_.writeForStart();
    }
    return config_.simFaults();
}

void FaultSchedule::onStarted(int run, double readyS) {
    for (auto& f : faults_) {
        if (f.run == run && f.phase == 0) f.out.plan.atS = readyS + f.offsetS - kCameraLeadS;
    }
}

void FaultSchedule::onReloaded() {
    for (auto& f : faults_) {
        if (f.phase >= 1 && f.phase < 3) f.sawReloadReady = true;
    }
}

void FaultSchedule::onStatus(const DaemonStatus& status) {
    lastStatus_ = status;
    if (status.counters) {
        statusSource_ = status.source;
        statusFaults_ = status.faults;
    }
    for (auto& f : faults_) {
        if (f.phase == 0 || f.phase == 3 || f.out.detectedS >= 0) continue;
        const FaultKind k = f.out.plan.kind;
        const bool down = cameraDown(statusSource_);
        const bool cameraSeen =
            (k == FaultKind::kUnplug && down) ||
            ((k == FaultKind::kBusReset || k == FaultKind::kTimeout || k == FaultKind::kCorrupt) &&
             (down || statusFaults_ > f.faultsAtStart));
        const bool rejected = k == FaultKind::kSighupBad && status.reloadRejected;
        const bool stalled = k == FaultKind::kPerceptionStall && status.stalledIn("perception");
        if (!cameraSeen && !rejected && !stalled) continue;
        f.out.detectedS = clock_.nowS();
        f.out.detectedBy = "STATUS=" + status.text;
        logFault(f, "detected", f.out.detectedBy);
    }
}

void FaultSchedule::detectConfigRejected(FaultState& f, int run, const std::string& how) {
    const std::string text = daemonLog(run);
    const size_t at = text.find("config rejected");
    if (at != std::string::npos && f.out.detectedS < 0) {
        f.out.detectedS = clock_.nowS();
        std::string said = text.substr(at, text.find('\n', text.find('\n', at) + 1) - at);
        std::replace(said.begin(), said.end(), '\n', ' ');
        f.out.detectedBy = how + ", log: " + said;
        logFault(f, "detected", f.out.detectedBy);
    }
    config_.writeForStart();  // the operator fixes the file
    corruptNextStart_ = false;
    logFault(f, "restored", "good config written back before the automatic restart");
}

bool FaultSchedule::onExit(int run, const std::string& how, bool clean) {
    bool explained = false;
    for (auto& f : faults_) {
        if (f.phase == 0 || f.phase == 3 || !expectsRestart(f.out.plan.kind)) continue;
        explained = true;
        const FaultKind k = f.out.plan.kind;
        if (k == FaultKind::kSigterm && clean && f.out.detectedS < 0) {
            f.out.detectedS = clock_.nowS();
            f.out.detectedBy = "STOPPING=1 then " + how;
            logFault(f, "detected", f.out.detectedBy);
        }
        if (k == FaultKind::kCorruptConfig && f.runAtStart != run && !clean)
            detectConfigRejected(f, run, how);
    }
    return explained;
}

void FaultSchedule::onHealth(const HealthSeen& h) {
    for (auto& f : faults_) {
        const FaultKind k = f.out.plan.kind;
        if (f.phase == 0 || f.phase == 3 || f.out.detectedS >= 0 || !isCameraFault(k)) continue;
        const bool down = cameraDown(h.source);
        if ((k == FaultKind::kUnplug && down) ||
            (k != FaultKind::kUnplug && (down || h.faults > f.faultsAtStart))) {
            f.out.detectedS = h.tS;
            f.out.detectedBy = "health: source=" + h.source + " faults=" + std::to_string(h.faults);
            logFault(f, "detected", f.out.detectedBy);
        }
    }
}

// ---- injection ------------------------------------------------------------------------

// The injection itself; returns what was done, for the log.
std::string FaultSchedule::injectAction(FaultState& f) {
    const pid_t daemon = t_.unit->pid();
    const pid_t view = t_.view->pid();
    switch (f.out.plan.kind) {
        case FaultKind::kBusReset:
        case FaultKind::kUnplug:
        case FaultKind::kTimeout:
        case FaultKind::kCorrupt:
            return "sim schedule of run " + std::to_string(f.run);
        case FaultKind::kSighupBad:
            config_.write(config_.text(false) + "\nthis is = = not toml\n");
            kill(daemon, SIGHUP);
            return "config with a syntax error, SIGHUP";
        case FaultKind::kSighupGood:
            config_.applyGoodReload();
            config_.write(config_.text(false));
            kill(daemon, SIGHUP);
            return "perception.disparity.uniqueness_ratio_pct 10 -> 15, SIGHUP";
        case FaultKind::kCpuHog: {
            const long cores = std::max(1L, sysconf(_SC_NPROCESSORS_ONLN));
            for (long c = 0; c < cores; ++c) f.children.push_back(forkCpuHog(f.out.plan.durationS));
            return std::to_string(cores) + " busy processes";
        }
        case FaultKind::kMemory:
            f.children.push_back(forkMemoryHog(o_.memoryMb, f.out.plan.durationS));
            return std::to_string(o_.memoryMb) + " MiB touched";
        case FaultKind::kSubscriberStall:
            kill(view, SIGSTOP);
            return "SIGSTOP canopy-view pid " + std::to_string(view);
        case FaultKind::kSubscriberVanish:
            kill(view, SIGKILL);
            t_.view->respawnAfter(kViewRespawnS);
            return "SIGKILL canopy-view pid " + std::to_string(view);
        case FaultKind::kPerceptionStall:
            kill(daemon, SIGUSR1);  // a report snapshot: the killed run writes none
            config_.setStall(static_cast<int64_t>(t_.planner->lastSequence()) +
                             std::lround(kStallLeadS * o_.fps));
            config_.write(config_.text(false));
            kill(daemon, SIGHUP);
            return "SIGUSR1, then [test] stall_frame = " + std::to_string(config_.stallFrame()) +
                   " for " + std::to_string(o_.watchdogS * kStallWatchdogFactor) + " s, SIGHUP";
        case FaultKind::kSigterm:
            t_.unit->stop(true);
            return "SIGTERM, then start (systemctl restart)";
        case FaultKind::kCorruptConfig:
            corruptNextStart_ = true;
            t_.unit->stop(true);
            return "SIGTERM, corrupt config, start";
    }
    return {};
}

void FaultSchedule::inject(FaultState& f) {
    const double now = clock_.nowS();
    f.out.startS = now;
    f.faultsAtStart = std::max(t_.planner->lastHealth().faults, statusFaults_);
    f.runAtStart = t_.unit->run();
    f.phase = 1;
    const FaultKind k = f.out.plan.kind;
    const std::string detail = injectAction(f);
    if (isCameraFault(k) || k == FaultKind::kCpuHog || k == FaultKind::kMemory ||
        k == FaultKind::kSubscriberStall) {
        f.out.endS = -1;
    } else {
        f.out.endS = now;
        f.phase = 2;
    }
    if (isRideThrough(k)) {
        f.out.detectedS = now;
        f.out.detectedBy = "harness: " + detail + " (ride-through: the daemon must not notice)";
    }
    logFault(f, "inject", detail);
}

void FaultSchedule::endInjection(FaultState& f) {
    const FaultKind k = f.out.plan.kind;
    if (k == FaultKind::kSubscriberStall) kill(t_.view->pid(), SIGCONT);
    for (pid_t child : f.children) {
        kill(child, SIGKILL);
        waitpid(child, nullptr, 0);
    }
    f.children.clear();
    f.out.endS = clock_.nowS();
    f.phase = 2;
    logFault(f, "end", k == FaultKind::kSubscriberStall ? "SIGCONT" : "");
}

// ---- evaluation -----------------------------------------------------------------------

void FaultSchedule::detectGoodReload(FaultState& f, double now) {
    if (f.out.plan.kind != FaultKind::kSighupGood || f.out.detectedS >= 0 || !f.sawReloadReady)
        return;
    if (daemonLog(t_.unit->run()).find("reload: applied") != std::string::npos &&
        !lastStatus_.reloadRejected) {
        f.out.detectedS = now;
        f.out.detectedBy = "RELOADING=1, READY=1, log 'reload: applied'";
        logFault(f, "detected", f.out.detectedBy);
    }
}

// Recovered: the daemon publishes again after the injection ended, with
// the camera running (and, after a restart, from a new run).
void FaultSchedule::detectRecovery(FaultState& f) {
    if (f.out.detectedS < 0 || f.out.recoveredS >= 0 || rec_.maps.empty()) return;
    const FaultKind k = f.out.plan.kind;
    const HealthSeen& health = t_.planner->lastHealth();
    const MapRecord& m = rec_.maps.back();
    const bool newRun = !expectsRestart(k) || m.run > f.runAtStart;
    const bool sameRun = expectsRestart(k) || m.run == f.runAtStart;
    const bool camera = statusSource_ == "running" || health.source == "running";
    const bool reloadDone =
        (k != FaultKind::kSighupBad && k != FaultKind::kSighupGood) || f.sawReloadReady;
    const bool fpsOk =
        !isRideThrough(k) || (health.tS > f.out.endS && health.fps >= kHealthyFpsFraction * o_.fps);
    if (m.tS > f.out.endS && m.tS >= f.out.detectedS && newRun && sameRun && camera && reloadDone &&
        fpsOk) {
        f.out.recoveredS = m.tS;
        char text[96];
        std::snprintf(text, sizeof(text), "map seq %llu, %.2f s after the injection ended",
                      static_cast<unsigned long long>(m.sequence), f.out.recoveryS());
        logFault(f, "recovered", text);
    }
}

void FaultSchedule::detectRideThroughDisturbance(FaultState& f) {
    if (!isRideThrough(f.out.plan.kind) || !f.out.disturbed.empty()) return;
    if (f.runAtStart != t_.unit->run()) f.out.disturbed = "daemon restarted";
    for (size_t i = rec_.maps.size(); i-- > 1;) {
        const auto& b = rec_.maps[i];
        if (b.tS < f.out.startS) break;
        if (b.tS - rec_.maps[i - 1].tS > kRideThroughMaxGapS &&
            b.tS <= f.out.endS + kRideThroughGapSlackS) {
            f.out.disturbed = "map gap of " + std::to_string(b.tS - rec_.maps[i - 1].tS) + " s";
        }
    }
}

void FaultSchedule::evaluate(FaultState& f) {
    const double now = clock_.nowS();
    const FaultKind k = f.out.plan.kind;
    if (f.phase == 1 && f.out.endS < 0 && !f.awaitingEnter) {
        const double leadS = isCameraFault(k) && o_.source == "sim" ? kCameraLeadS : 0.0;
        if (now >= f.out.startS + f.out.plan.durationS + leadS) endInjection(f);
        if (isRideThrough(k) && f.runAtStart != t_.unit->run())
            f.out.disturbed = "daemon restarted";
        return;
    }
    if (f.phase != 2) return;
    detectGoodReload(f, now);
    if (k == FaultKind::kSighupBad && f.out.detectedS >= 0 && f.sawReloadReady &&
        f.runAtStart == t_.unit->run()) {
        config_.write(config_.text(false));  // the operator fixes the file
    }
    detectRecovery(f);
    detectRideThroughDisturbance(f);
    const bool timedOut = now > f.out.endS + f.out.boundS + kStopTimeoutS;
    if (f.out.recoveredS >= 0 || timedOut) {
        f.phase = 3;
        logFault(f, "done", f.out.passed() ? "PASS" : "FAIL");
    }
}

// ---- the main loop's steps ------------------------------------------------------------

void FaultSchedule::handlePrompt() {
    pollfd pfd{STDIN_FILENO, POLLIN, 0};
    const bool line = poll(&pfd, 1, 0) > 0;
    std::string text;
    if (line) std::getline(std::cin, text);
    for (auto& f : faults_) {
        if (!f.awaitingEnter) continue;
        if (line) {
            f.awaitingEnter = false;
            if (f.phase == 0) {
                f.out.plan.atS = clock_.nowS();
                inject(f);
                f.awaitingEnter = true;
                f.promptS = clock_.nowS();
                std::printf("\n>>> Camera unplugged. REPLUG it now, then press Enter.\n");
            } else {
                f.out.plan.durationS = clock_.nowS() - f.out.startS;
                endInjection(f);
            }
        } else if (clock_.nowS() - f.promptS > kPromptTimeoutS) {
            f.awaitingEnter = false;
            if (f.phase == 0) {
                f.out.skipped = true;
                f.out.note = "prompt not answered within 60 s";
                f.phase = 3;
                logFault(f, "skipped", f.out.note);
            }
        }
        return;
    }
}

// Camera faults the soak cannot inject now: on the real camera (prompted
// with --interactive, else skipped), or scheduled into a run that ended.
// True when `f` is not to be injected now.
bool FaultSchedule::skipUninjectable(FaultState& f, double now) {
    const FaultKind k = f.out.plan.kind;
    if (!isCameraFault(k)) return false;
    if (o_.source == "dc1394") {
        if (k == FaultKind::kUnplug && o_.interactive) {
            f.awaitingEnter = true;
            f.promptS = now;
            std::printf(
                "\n>>> FAULT unplug: UNPLUG the camera now, then press Enter "
                "(60 s, else skipped).\n");
            std::fflush(stdout);
            return true;
        }
        f.out.skipped = true;
        f.out.note = k == FaultKind::kUnplug ? "needs hands: run with --interactive"
                                             : "sim only: cannot be injected into a real camera";
        f.phase = 3;
        logFault(f, "skipped", f.out.note);
        return true;
    }
    if (f.run != t_.unit->run()) {
        // Scheduled into a run that ended before it fired.
        if (t_.unit->up()) {
            f.out.skipped = true;
            f.out.note = "the daemon restarted before the sim fired it";
            f.phase = 3;
            logFault(f, "skipped", f.out.note);
        }
        return true;
    }
    return false;
}

void FaultSchedule::run() {
    const double now = clock_.nowS();
    for (auto& f : faults_) {
        if (f.phase == 0 && !f.out.skipped && !f.awaitingEnter && now >= f.out.plan.atS) {
            const FaultKind k = f.out.plan.kind;
            if (skipUninjectable(f, now)) continue;
            const bool needsDaemon = !isCameraFault(k) && !isRideThrough(k);
            const bool needsView =
                k == FaultKind::kSubscriberStall || k == FaultKind::kSubscriberVanish;
            if ((needsDaemon && t_.unit->state() != UnitState::kRunning) ||
                (needsView && t_.view->pid() <= 0))
                continue;
            inject(f);
        }
        if (f.phase == 1 || f.phase == 2) evaluate(f);
    }
}

std::vector<FaultOutcome> FaultSchedule::finish() {
    std::vector<FaultOutcome> out;
    for (auto& f : faults_) {
        for (pid_t child : f.children) {
            kill(child, SIGKILL);
            waitpid(child, nullptr, 0);
        }
        if (f.phase == 0 && !f.out.skipped) f.out.note = "not reached before the end of the run";
        out.push_back(f.out);
    }
    return out;
}

}  // namespace canopy::soak
