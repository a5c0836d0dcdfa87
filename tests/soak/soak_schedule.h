// canopy-soak's fault schedule as it runs: each planned fault (soak_faults.h)
// injected at its time, its injection ended after its duration, watched for
// detection (STATUS=, health, the exit) and recovery (a map after the
// injection ended, camera running, a new process for the restart kinds),
// and judged. It is the supervisor's UnitObserver: it writes the config of
// each start (the camera faults go into the sim's schedule) and reads the
// daemon's lifecycle for the faults in flight.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <string>
#include <vector>

#include "daemon_status.h"
#include "soak_checks.h"
#include "soak_config.h"
#include "soak_faults.h"
#include "soak_log.h"
#include "soak_options.h"
#include "soak_recorder.h"
#include "soak_supervisor.h"

namespace canopy::soak {

// Per fault, the harness's bookkeeping beside the outcome.
struct FaultState {
    FaultOutcome out;
    int phase = 0;       // 0 pending, 1 injected, 2 injection ended, 3 done
    int run = -1;        // camera faults: the run whose sim schedule carries it
    double offsetS = 0;  // ... at this offset after that run's READY
    uint64_t faultsAtStart = 0;
    int runAtStart = 0;
    std::vector<pid_t> children;
    bool awaitingEnter = false;  // --interactive prompt open
    double promptS = 0;
    bool sawReloadReady = false;
};

// Camera faults not yet fired go into this start's sim_faults, timed from
// the expected READY (the sim's schedule clock starts when it transmits,
// just before READY); marks them as carried by `run`.
std::string simFaultsFor(std::vector<FaultState>& faults, int run, double expectedReadyS,
                         double fps);

// The parts of the soak a fault acts on.
struct FaultTargets {
    Unit* unit = nullptr;
    ViewProcess* view = nullptr;
    const PlannerSide* planner = nullptr;
};

class FaultSchedule : public UnitObserver {
  public:
    FaultSchedule(const std::vector<FaultPlan>& plan, const Options& o, const SoakClock& clock,
                  SoakLog& log, DaemonConfig& config, SoakRecords& records);

    void setTargets(const FaultTargets& targets) { t_ = targets; }

    // Main loop: injects what is due, ends injections, evaluates.
    void run();
    // --interactive: the operator's Enter for a prompted fault.
    void handlePrompt();
    // A health sample (planner side) may show a camera fault.
    void onHealth(const HealthSeen& h);
    // At the end: kills the load children, notes the faults never reached;
    // returns the outcomes.
    std::vector<FaultOutcome> finish();

    // UnitObserver
    std::string beforeStart(int run, double expectedReadyS) override;
    void onStarted(int run, double readyS) override;
    void onReloaded() override;
    void onStatus(const DaemonStatus& status) override;
    bool onExit(int run, const std::string& how, bool clean) override;

  private:
    void logFault(const FaultState& f, const std::string& phase, const std::string& detail = "");
    bool skipUninjectable(FaultState& f, double now);
    void inject(FaultState& f);
    std::string injectAction(FaultState& f);
    void endInjection(FaultState& f);
    void evaluate(FaultState& f);
    void detectGoodReload(FaultState& f, double now);
    void detectRecovery(FaultState& f);
    void detectRideThroughDisturbance(FaultState& f);
    void detectConfigRejected(FaultState& f, int run, const std::string& how);
    std::string daemonLog(int run) const;

    const Options& o_;
    const SoakClock& clock_;
    SoakLog& log_;
    DaemonConfig& config_;
    SoakRecords& rec_;
    FaultTargets t_;
    std::vector<FaultState> faults_;
    bool corruptNextStart_ = false;
    DaemonStatus lastStatus_;
    std::string statusSource_ = "starting";
    uint64_t statusFaults_ = 0;
};

}  // namespace canopy::soak
