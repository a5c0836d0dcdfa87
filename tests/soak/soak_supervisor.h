// canopy-soak's supervisor: what systemd does for canopyd.service, and the
// second subscriber (canopy-view) as a child process.
//
// Unit runs canopyd with NOTIFY_SOCKET and WATCHDOG_USEC, reads its
// sd_notify lines (READY, RELOADING, STOPPING, STATUS, WATCHDOG), sends
// SIGABRT then SIGKILL when the pings stop, restarts a failed process after
// RestartSec within the start limit, and logs every state change. What the
// daemon's lifecycle means for the faults it leaves to a UnitObserver.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <deque>
#include <filesystem>
#include <string>

#include "daemon_status.h"
#include "soak_checks.h"
#include "soak_log.h"
#include "soak_process.h"

namespace canopy::soak {

inline constexpr double kStopTimeoutS = 10.0;  // TimeoutStopSec: SIGTERM -> SIGKILL

enum class UnitState {
    kInactive,
    kStarting,
    kRunning,
    kReloading,
    kStopping,
    kAutoRestart,
    kFailed
};
const char* toString(UnitState s);

// The unit file's settings.
struct UnitSettings {
    std::string binDir;            // canopyd is binDir/canopyd
    std::filesystem::path output;  // canopyd-<run>.log go here
    std::filesystem::path configFile;
    double watchdogS = 2.0;            // WatchdogSec
    double restartS = 1.0;             // RestartSec
    int startLimitBurst = 5;           // StartLimitBurst
    double startLimitIntervalS = 120;  // StartLimitIntervalSec
};

// What the rest of the soak does at each step of the daemon's life (the
// fault schedule); main loop thread.
class UnitObserver {
  public:
    virtual ~UnitObserver() = default;
    // Before start number `run`, whose READY=1 is expected at
    // `expectedReadyS`: write the config. Returns its sim_faults (logged).
    virtual std::string beforeStart(int run, double expectedReadyS) = 0;
    // READY=1 of start `run` at `readyS`.
    virtual void onStarted(int run, double readyS) = 0;
    // READY=1 after a reload.
    virtual void onReloaded() = 0;
    virtual void onStatus(const DaemonStatus& status) = 0;
    // The process of `run` exited with wait status `status` (`how` in
    // words; `clean`: exit 0 or SIGTERM). True when a fault explains it.
    virtual bool onExit(int run, const std::string& how, bool clean) = 0;
};

class Unit {
  public:
    Unit(UnitSettings settings, const SoakClock& clock, SoakLog& log, NotifySocket& notify,
         SoakRecords& records, UnitObserver& observer)
        : s_(std::move(settings)),
          clock_(clock),
          log_(log),
          notify_(notify),
          rec_(records),
          observer_(observer) {}

    // systemctl start (within the start limit; else the unit fails).
    void start();
    // systemctl stop (restartAfter: systemctl restart).
    void stop(bool restartAfter);
    // Reads the notify socket and acts on its lines.
    void readNotify();
    // Reaps the process, restarts it, enforces the start and watchdog timeouts.
    void supervise();

    UnitState state() const { return state_; }
    bool up() const { return state_ == UnitState::kRunning || state_ == UnitState::kReloading; }
    pid_t pid() const { return pid_; }
    int run() const { return run_; }  // starts so far (the current process's number)
    double readyS() const { return readyS_; }
    uint64_t pings() const { return pings_; }

  private:
    void logState(const std::string& state, const std::string& detail = "");
    void onNotify(const std::string& datagram);
    void onReady(double now);
    void onExit(int status);

    UnitSettings s_;
    const SoakClock& clock_;
    SoakLog& log_;
    NotifySocket& notify_;
    SoakRecords& rec_;
    UnitObserver& observer_;

    UnitState state_ = UnitState::kInactive;
    pid_t pid_ = -1;
    int run_ = 0;
    double spawnS_ = 0, readyS_ = 0, lastPingS_ = 0, killDeadlineS_ = 0, restartAtS_ = 0;
    double startupEstimateS_ = 1.0;
    bool stopRequested_ = false, restartAfterStop_ = false, killSent_ = false;
    std::deque<double> starts_;
    uint64_t pings_ = 0;
};

// The second subscriber: canopy-view as a child, to be stalled and killed.
class ViewProcess {
  public:
    ViewProcess(std::string binDir, std::filesystem::path output, int domainId, double fps,
                const SoakClock& clock, SoakLog& log)
        : binDir_(std::move(binDir)),
          output_(std::move(output)),
          domainId_(domainId),
          fps_(fps),
          clock_(clock),
          log_(log) {}

    void spawn();
    pid_t pid() const { return pid_; }
    // A new one `delayS` from now (after a kill).
    void respawnAfter(double delayS) { respawnAtS_ = clock_.nowS() + delayS; }
    void respawnIfDue();
    // Logs and forgets an exited child.
    void reapIfExited();
    // At the end: SIGCONT (it may be stopped), SIGTERM, wait.
    void stop();

  private:
    std::string binDir_;
    std::filesystem::path output_;
    int domainId_;
    double fps_;
    const SoakClock& clock_;
    SoakLog& log_;
    pid_t pid_ = -1;
    int runs_ = 0;
    double respawnAtS_ = -1;
};

// canopyd's RSS and open fds from /proc, once a second while it is up (a
// `proc` record each, with the watchdog pings so far).
class ProcessSampler {
  public:
    ProcessSampler(const SoakClock& clock, SoakLog& log, SoakRecords& records)
        : clock_(clock), log_(log), rec_(records) {}
    void sample(const Unit& unit);

  private:
    const SoakClock& clock_;
    SoakLog& log_;
    SoakRecords& rec_;
    double nextS_ = 0;
};

// Other real-time threads compete with canopyd's FIFO capture and
// perception threads (another soak's stall fault starves ours): logs them
// (an `environment` record) and warns on stdout. `pid`: canopyd, left out.
void logRealtimeNeighbours(const SoakClock& clock, SoakLog& log, pid_t pid,
                           const std::string& when);

}  // namespace canopy::soak
