// canopy-soak's supervisor (soak_supervisor.h).
#include "soak_supervisor.h"

#include <signal.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace canopy::soak {
namespace {

constexpr double kAbortTimeoutS = 5.0;   // TimeoutAbortSec: SIGABRT -> SIGKILL
constexpr double kStartTimeoutS = 30.0;  // TimeoutStartSec: READY=1 must come
constexpr double kUsPerS = 1e6;

}  // namespace

const char* toString(UnitState s) {
    switch (s) {
        case UnitState::kInactive:
            return "inactive";
        case UnitState::kStarting:
            return "starting";
        case UnitState::kRunning:
            return "running";
        case UnitState::kReloading:
            return "reloading";
        case UnitState::kStopping:
            return "stopping";
        case UnitState::kAutoRestart:
            return "auto-restart";
        case UnitState::kFailed:
            return "failed";
    }
    return "?";
}

void Unit::logState(const std::string& state, const std::string& detail) {
    const double now = clock_.nowS();
    Json j{{"type", "state"}, {"t", round3(now)}, {"utc", utcNow()},
           {"run", run_},     {"pid", pid_},      {"state", state}};
    if (!detail.empty()) j["detail"] = detail;
    log_.write(j);
    std::printf("[%8.2f s] canopyd run %d: %s%s%s\n", now, run_, state.c_str(),
                detail.empty() ? "" : ": ", detail.c_str());
    std::fflush(stdout);
}

void Unit::start() {
    const double now = clock_.nowS();
    while (!starts_.empty() && now - starts_.front() > s_.startLimitIntervalS) starts_.pop_front();
    if (static_cast<int>(starts_.size()) >= s_.startLimitBurst) {
        state_ = UnitState::kFailed;
        logState("failed", "start-limit-hit: " + std::to_string(starts_.size()) +
                               " starts within " + std::to_string(s_.startLimitIntervalS) + " s");
        return;
    }
    starts_.push_back(now);
    ++run_;
    const std::string simFaults = observer_.beforeStart(run_, now + startupEstimateS_);
    const std::filesystem::path logFile = s_.output / ("canopyd-" + std::to_string(run_) + ".log");
    const auto watchdogUs = static_cast<int64_t>(s_.watchdogS * kUsPerS);
    // The soak injects perception stalls through [test] keys.
    pid_ = spawnLogged(
        {s_.binDir + "/canopyd", "--config", s_.configFile.string(), "--allow-test-keys"},
        {{"NOTIFY_SOCKET", notify_.path().string()}, {"WATCHDOG_USEC", std::to_string(watchdogUs)}},
        logFile);
    spawnS_ = now;
    stopRequested_ = restartAfterStop_ = killSent_ = false;
    if (pid_ < 0) {
        state_ = UnitState::kFailed;
        logState("failed", std::string("cannot spawn canopyd: ") + std::strerror(errno));
        return;
    }
    state_ = UnitState::kStarting;
    logState("starting", "sim_faults=\"" + simFaults + "\"");
}

void Unit::stop(bool restartAfter) {
    if (pid_ <= 0 || state_ == UnitState::kStopping) return;
    kill(pid_, SIGTERM);
    state_ = UnitState::kStopping;
    stopRequested_ = true;
    restartAfterStop_ = restartAfter;
    killDeadlineS_ = clock_.nowS() + kStopTimeoutS;
    logState("stopping", "SIGTERM sent");
}

void Unit::readNotify() {
    for (const auto& d : notify_.read()) onNotify(d);
}

void Unit::onReady(double now) {
    lastPingS_ = now;
    if (state_ == UnitState::kStarting) {
        readyS_ = now;
        rec_.readyS.push_back(now);
        startupEstimateS_ = now - spawnS_;
        state_ = UnitState::kRunning;
        logState("running", "READY=1 after " + std::to_string(now - spawnS_) + " s");
        observer_.onStarted(run_, readyS_);
    } else if (state_ == UnitState::kReloading) {
        state_ = UnitState::kRunning;
        logState("running", "READY=1 after reload");
        observer_.onReloaded();
    }
}

void Unit::onNotify(const std::string& datagram) {
    std::stringstream lines(datagram);
    for (std::string line; std::getline(lines, line);) {
        const double now = clock_.nowS();
        if (line == "WATCHDOG=1") {
            lastPingS_ = now;
            ++pings_;
            continue;
        }
        log_.write(Json{{"type", "notify"}, {"t", round3(now)}, {"run", run_}, {"text", line}});
        if (line == "READY=1") {
            onReady(now);
        } else if (line == "RELOADING=1") {
            state_ = UnitState::kReloading;
            logState("reloading");
        } else if (line == "STOPPING=1") {
            if (state_ != UnitState::kStopping) killDeadlineS_ = now + kStopTimeoutS;
            state_ = UnitState::kStopping;
            logState("stopping", "STOPPING=1");
        } else if (line.starts_with("STATUS=")) {
            const DaemonStatus status = parseDaemonStatus(line.substr(7));
            if (status.counters) {
                log_.write(Json{{"type", "status"},
                                {"t", round3(clock_.nowS())},
                                {"run", run_},
                                {"fps", status.fps},
                                {"e2e_p99_ms", status.e2eP99Ms},
                                {"misses", status.misses},
                                {"drops", status.drops},
                                {"faults", status.faults},
                                {"source", status.source}});
            }
            observer_.onStatus(status);
        }
    }
}

void Unit::onExit(int status) {
    const double now = clock_.nowS();
    const std::string how = describeWaitStatus(status);
    const bool clean = (WIFEXITED(status) && WEXITSTATUS(status) == 0) ||
                       (WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM);
    const pid_t old = pid_;
    pid_ = -1;
    logState("exited", how + " (pid " + std::to_string(old) + ")");
    const bool explained = observer_.onExit(run_, how, clean);
    if (!explained && !stopRequested_) {
        ++rec_.unexpectedExits;
        rec_.unexpectedExitDetail += how + " at " + std::to_string(now) + " s; ";
    }
    if (stopRequested_) {
        if (restartAfterStop_) {
            start();
        } else {
            state_ = UnitState::kInactive;
            logState("inactive");
        }
        return;
    }
    if (clean) {
        state_ = UnitState::kInactive;
        logState("inactive", "exited cleanly on its own: Restart=on-failure does not restart");
        return;
    }
    state_ = UnitState::kAutoRestart;
    restartAtS_ = now + s_.restartS;
    logState("auto-restart", "Restart=on-failure in " + std::to_string(s_.restartS) + " s");
}

void Unit::supervise() {
    const double now = clock_.nowS();
    if (pid_ > 0) {
        int status = 0;
        if (reaped(pid_, status)) return onExit(status);
    }
    if (state_ == UnitState::kAutoRestart && now >= restartAtS_) return start();
    if (state_ == UnitState::kStarting && now - spawnS_ > kStartTimeoutS && !killSent_) {
        logState("start-timeout", "no READY=1 within TimeoutStartSec; SIGKILL");
        kill(pid_, SIGKILL);
        killSent_ = true;
    }
    if (up() && now - lastPingS_ > s_.watchdogS && !killSent_) {
        logState("watchdog-timeout", "no WATCHDOG=1 for " + std::to_string(now - lastPingS_) +
                                         " s (limit " + std::to_string(s_.watchdogS) +
                                         " s); SIGABRT");
        kill(pid_, SIGABRT);
        rec_.kills.push_back({now, true});
        logRealtimeNeighbours(clock_, log_, pid_, "at the watchdog kill");
        killSent_ = true;
        killDeadlineS_ = now + kAbortTimeoutS;
        state_ = UnitState::kStopping;
    }
    if (state_ == UnitState::kStopping && pid_ > 0 && now > killDeadlineS_) {
        logState("stop-timeout", "still running; SIGKILL");
        kill(pid_, SIGKILL);
        rec_.kills.push_back({now, false});
        killDeadlineS_ = now + kStopTimeoutS;
    }
}

// ---- the second subscriber ------------------------------------------------------

void ViewProcess::spawn() {
    ++runs_;
    char fps[32];
    std::snprintf(fps, sizeof(fps), "%g", fps_);
    pid_ = spawnLogged({binDir_ + "/canopy-view", "--domain", std::to_string(domainId_), "--fps",
                        fps, "--quiet", "--ros-grid", "none"},
                       {}, output_ / ("canopy-view-" + std::to_string(runs_) + ".log"));
    log_.write(Json{
        {"type", "subscriber"}, {"t", round3(clock_.nowS())}, {"pid", pid_}, {"event", "spawned"}});
}

void ViewProcess::respawnIfDue() {
    if (respawnAtS_ < 0 || clock_.nowS() < respawnAtS_) return;
    respawnAtS_ = -1;
    spawn();
}

void ViewProcess::reapIfExited() {
    int status = 0;
    if (pid_ <= 0 || !reaped(pid_, status)) return;
    log_.write(Json{{"type", "subscriber"},
                    {"t", round3(clock_.nowS())},
                    {"pid", pid_},
                    {"event", describeWaitStatus(status)}});
    pid_ = -1;
}

void ViewProcess::stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGCONT);
    kill(pid_, SIGTERM);
    waitpid(pid_, nullptr, 0);
}

void ProcessSampler::sample(const Unit& unit) {
    constexpr double kSampleS = 1.0;
    const double now = clock_.nowS();
    if (now < nextS_) return;
    nextS_ = now + kSampleS;
    if (unit.pid() <= 0 || !unit.up()) return;
    const ProcSample s = sampleProc(unit.pid());
    if (s.rssKb < 0) return;
    rec_.procs.push_back({now, unit.run(), now - unit.readyS(), s.rssKb, s.fds});
    log_.write(Json{{"type", "proc"},
                    {"t", round3(now)},
                    {"run", unit.run()},
                    {"pid", unit.pid()},
                    {"rss_kb", s.rssKb},
                    {"fds", s.fds},
                    {"pings", unit.pings()}});
}

void logRealtimeNeighbours(const SoakClock& clock, SoakLog& log, pid_t pid,
                           const std::string& when) {
    const auto threads = otherRealtimeThreads(pid);
    if (threads.empty()) return;
    Json list = Json::array();
    for (const auto& t : threads) list.push_back(t);
    log.write(Json{{"type", "environment"},
                   {"t", round3(clock.nowS())},
                   {"when", when},
                   {"other_realtime_threads", list}});
    std::printf(
        "[%8.2f s] warning: %zu other real-time threads on this machine %s (first: %s); "
        "they compete with canopyd's FIFO threads\n",
        clock.nowS(), threads.size(), when.c_str(), threads.front().c_str());
}

}  // namespace canopy::soak
