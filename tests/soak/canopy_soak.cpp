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
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "canopy/dds/subscriber.h"
#include "canopy/service/config.h"
#include "daemon_status.h"
#include "platform_probe.h"
#include "soak_model.h"
#include "soak_process.h"

#ifndef CANOPY_SOAK_BIN_DIR
#define CANOPY_SOAK_BIN_DIR "."
#endif
#ifndef CANOPY_SOAK_CYCLONEDDS_URI
#define CANOPY_SOAK_CYCLONEDDS_URI ""
#endif

namespace canopy::soak {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr int kExitPass = 0;
constexpr int kExitFail = 1;
constexpr int kExitUsage = 2;
constexpr const char* kLogSchema = "canopy-soak-log/1";
constexpr double kNsPerS = 1e9;
constexpr double kMsPerS = 1e3;
constexpr int kPollSliceMs = 20;             // bounds every reaction of the loop
constexpr double kProcSampleS = 1.0;         // /proc sampling cadence
constexpr double kStopTimeoutS = 10.0;       // TimeoutStopSec: SIGTERM -> SIGKILL
constexpr double kAbortTimeoutS = 5.0;       // TimeoutAbortSec: SIGABRT -> SIGKILL
constexpr double kStartTimeoutS = 30.0;      // TimeoutStartSec: READY=1 must come
constexpr double kStallLeadS = 0.5;          // stall frame this far ahead of the newest map
constexpr double kStallWatchdogFactor = 3;   // stall length in watchdog periods
constexpr double kPromptTimeoutS = 60.0;     // --interactive: a prompt not answered is skipped
constexpr double kHealthyFpsFraction = 0.8;  // ride-through recovered: fps back to 80 % nominal
constexpr double kRideThroughMaxGapS = 1.0;  // ride-through disturbed: a map gap this long
constexpr int kCorruptFrames = 3;            // below max_consecutive_faults (5): no loss
constexpr double kViewRespawnS = 1.0;        // second subscriber back after it was killed
// The sim's fault clock starts when the camera first transmits, a little
// before READY=1: camera faults are taken as injected this much earlier
// than READY + offset, so the window and the fault-count baseline cover it.
constexpr double kCameraLeadS = 0.5;

volatile std::sig_atomic_t gStop = 0;
void onSignal(int /*signo*/) {
    gStop = 1;
}

// ---- options ----------------------------------------------------------------

struct Options {
    double durationS = 150;
    fs::path output;
    std::string source = "sim";  // "sim" or "dc1394"
    fs::path simPath;            // a canopy-sim --raw folder; empty: rendered into output
    int widthPx = 640;           // the Bumblebee2's resolution, as the vehicle runs it
    int heightPx = 480;
    double fps = 15;
    // The deadline (service.deadline_ms). Default (-1): the shipped one,
    // service::kDefaultDeadlineMs, which the camera path at 640x480 meets
    // with its full-speed Format7 transfer.
    double deadlineMs = -1;
    double watchdogS = 2.0;
    double restartS = 1.0;
    int startLimitBurst = 5;
    double startLimitIntervalS = 120;
    std::string faults;  // "" = default schedule
    double cycleS = 0;   // default schedule repeats every cycleS (0: spread once)
    int64_t memoryMb = 1024;
    int domainId = -1;  // -1: from the pid
    std::string binDir = CANOPY_SOAK_BIN_DIR;
    std::string guid;
    fs::path calibration;
    double mountHeightM = 0.9;
    double mountPitchDeg = -12;
    bool interactive = false;
    bool noReport = false;
    // false: the daemon's thread table as the unit runs it (capture FIFO 80
    // on CPU 0, perception FIFO 70 on CPU 1, mlockall). true: every thread
    // SCHED_OTHER, unpinned, pageable (a box without CAP_SYS_NICE).
    bool normalScheduling = false;
    double tolerancePct = 0;  // CheckLimits::tolerancePct
};

void usage(FILE* out) {
    std::fputs(
        "usage: canopy-soak [--duration-s N] [--output DIR] [--source sim|dc1394]\n"
        "                   [--sim-path DIR] [--width PX --height PX] [--fps HZ] [--deadline-ms "
        "MS]\n"
        "                   [--faults KIND[:S]@T,...] [--cycle-s S] [--memory-mb MB]\n"
        "                   [--watchdog-s S] [--restart-s S] [--start-limit-burst N]\n"
        "                   [--start-limit-interval-s S] [--domain N] [--bin-dir DIR]\n"
        "                   [--guid HEX --calibration FILE --mount-height-m M\n"
        "                    --mount-pitch-deg D] [--interactive] [--no-report]\n"
        "                   [--normal-scheduling] [--tolerance-pct P]\n"
        "--tolerance-pct P: stray misses and missing frames outside fault windows\n"
        "  allowed, in % of maps (default 0: none).\n"
        "Fault kinds: bus-reset unplug timeout corrupt sighup-bad sighup-good cpu-hog memory\n"
        "  subscriber-stall subscriber-vanish perception-stall sigterm corrupt-config.\n"
        "Default schedule: every kind once, spread over the run (--cycle-s S repeats it).\n"
        "--source dc1394: the real camera; unplug is prompted with --interactive, else\n"
        "  skipped; bus-reset, timeout and corrupt are sim-only and skipped.\n"
        "Exit 0 all checks passed, 1 a check failed, 2 usage or set-up error.\n",
        out);
}

bool parseNumber(const std::string& text, double& out) {
    char* end = nullptr;
    out = std::strtod(text.c_str(), &end);
    return !text.empty() && *end == '\0' && std::isfinite(out);
}

// Returns "" or what is wrong with the arguments.
std::string parseArgs(int argc, char** argv, Options& o) {
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--interactive") {
            o.interactive = true;
            continue;
        }
        if (a == "--no-report") {
            o.noReport = true;
            continue;
        }
        if (a == "--normal-scheduling") {
            o.normalScheduling = true;
            continue;
        }
        if (i + 1 >= argc) return a + ": unknown flag or missing value";
        const std::string v = argv[++i];
        double n = 0;
        const bool num = parseNumber(v, n);
        auto need = [&](bool ok) { return ok ? std::string() : a + ": bad value '" + v + "'"; };
        std::string err;
        if (a == "--duration-s")
            err = need(num && n > 0), o.durationS = n;
        else if (a == "--output")
            o.output = v;
        else if (a == "--source")
            err = need(v == "sim" || v == "dc1394"), o.source = v;
        else if (a == "--sim-path")
            o.simPath = v;
        else if (a == "--width")
            err = need(num && n >= 16), o.widthPx = static_cast<int>(n);
        else if (a == "--height")
            err = need(num && n >= 16), o.heightPx = static_cast<int>(n);
        else if (a == "--fps")
            err = need(num && n >= 1 && n <= 60), o.fps = n;
        else if (a == "--faults")
            o.faults = v;
        else if (a == "--deadline-ms")
            err = need(num && n > 0), o.deadlineMs = n;
        else if (a == "--tolerance-pct")
            err = need(num && n >= 0 && n <= 100), o.tolerancePct = n;
        else if (a == "--cycle-s")
            err = need(num && n >= 0), o.cycleS = n;
        else if (a == "--memory-mb")
            err = need(num && n >= 1), o.memoryMb = static_cast<int64_t>(n);
        else if (a == "--watchdog-s")
            err = need(num && n >= 0.2), o.watchdogS = n;
        else if (a == "--restart-s")
            err = need(num && n >= 0), o.restartS = n;
        else if (a == "--start-limit-burst")
            err = need(num && n >= 1), o.startLimitBurst = static_cast<int>(n);
        else if (a == "--start-limit-interval-s")
            err = need(num && n >= 0), o.startLimitIntervalS = n;
        else if (a == "--domain")
            err = need(num && n >= 0 && n <= 232), o.domainId = static_cast<int>(n);
        else if (a == "--bin-dir")
            o.binDir = v;
        else if (a == "--guid")
            o.guid = v;
        else if (a == "--calibration")
            o.calibration = v;
        else if (a == "--mount-height-m")
            err = need(num), o.mountHeightM = n;
        else if (a == "--mount-pitch-deg")
            err = need(num), o.mountPitchDeg = n;
        else
            return a + ": unknown flag";
        if (!err.empty()) return err;
    }
    if (o.deadlineMs < 0) o.deadlineMs = service::kDefaultDeadlineMs;
    if (o.source == "dc1394" && o.calibration.empty())
        return "--source dc1394 needs --calibration FILE (raw camera frames are unrectified)";
    return {};
}

// ---- the log ----------------------------------------------------------------

class SoakLog {
  public:
    bool open(const fs::path& file) {
        out_.open(file, std::ios::trunc);
        return out_.good();
    }
    void write(const Json& record) {
        std::lock_guard<std::mutex> lock(mutex_);
        out_ << record.dump() << '\n';
        out_.flush();
    }

  private:
    std::mutex mutex_;
    std::ofstream out_;
};

std::string utcNow() {
    const auto now = std::chrono::system_clock::now();
    const std::time_t t = std::chrono::system_clock::to_time_t(now);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char text[32];
    std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &tm);
    return text;
}

double round3(double v) {
    return std::round(v * kMsPerS) / kMsPerS;
}

// ---- the recorder (planner side) ----------------------------------------------

struct HealthSeen {
    double tS = 0;
    double fps = 0;
    uint64_t published = 0, faults = 0, misses = 0;
    std::string source, stalled;
};

// Subscribes in-process; a thread takes every sample and queues it for the
// main loop, which logs and evaluates them.
class Recorder {
  public:
    Recorder(std::unique_ptr<dds::Subscriber> sub, int64_t rt0Ns, double mono0S)
        : sub_(std::move(sub)), rt0Ns_(rt0Ns), mono0S_(mono0S) {
        thread_ = std::thread([this] { loop(); });
    }
    ~Recorder() {
        stop_ = true;
        thread_.join();
    }
    Recorder(const Recorder&) = delete;
    Recorder& operator=(const Recorder&) = delete;

    struct Batch {
        std::vector<MapRecord> maps;
        std::vector<HealthSeen> health;
        std::vector<MissRecord> misses;
        std::vector<std::string> missStages;
    };
    Batch drain() {
        std::lock_guard<std::mutex> lock(mutex_);
        Batch out = std::move(pending_);
        pending_ = Batch{};
        return out;
    }
    double realtimeToSoakS(int64_t rtNs) const {
        return static_cast<double>(rtNs - rt0Ns_) / kNsPerS;
    }

  private:
    static constexpr int64_t kWaitNs = 50'000'000;
    struct Discarded {
        dds::ReceivedObstacles obstacles;
        dds::ReceivedWaterBodies water;
        dds::ReceivedLabelImage labels;
        dds::ReceivedRosGrid rosGrid;
        dds::ReceivedRosMarkers rosMarkers;
    };
    double nowS() const {
        const auto ns = std::chrono::steady_clock::now().time_since_epoch();
        return std::chrono::duration<double>(ns).count() - mono0S_;
    }
    void loop() {
        dds::ReceivedMap map;
        dds::ReceivedHealth health;
        dds::ReceivedDeadlineMiss miss;
        // The object topics are recorded by canopy-view, not evaluated here,
        // but must still be taken: an untaken sample keeps the waitset
        // triggered, and the loop would spin a whole core beside canopyd.
        auto objects = std::make_unique<Discarded>();
        while (!stop_) {
            sub_->waitForData(kWaitNs);
            while (sub_->takeObstacles(objects->obstacles)) {
            }
            while (sub_->takeWaterBodies(objects->water)) {
            }
            while (sub_->takeLabelImage(objects->labels)) {
            }
            while (sub_->takeRosGrid(objects->rosGrid)) {
            }
            while (sub_->takeRosMarkers(objects->rosMarkers)) {
            }
            Batch got;
            while (sub_->takeMap(map)) {
                got.maps.push_back({nowS(), 0, map.header.sequence,
                                    static_cast<double>(map.header.captureToPublishNs) / 1e6});
            }
            while (sub_->takeHealth(health)) {
                const auto& h = health.health;
                got.health.push_back({nowS(), static_cast<double>(h.fps), h.framesPublished,
                                      h.sourceFaults, h.deadlineMisses,
                                      canopy::toString(h.sourceState), h.stalledStage.data()});
            }
            while (sub_->takeDeadlineMiss(miss)) {
                got.misses.push_back({realtimeToSoakS(miss.header.stampRealtimeNs),
                                      static_cast<double>(miss.latenessNs) / 1e6});
                got.missStages.push_back(miss.stage);
            }
            std::lock_guard<std::mutex> lock(mutex_);
            for (auto& m : got.maps) pending_.maps.push_back(m);
            for (auto& h : got.health) pending_.health.push_back(std::move(h));
            for (auto& m : got.misses) pending_.misses.push_back(m);
            for (auto& s : got.missStages) pending_.missStages.push_back(std::move(s));
        }
    }

    std::unique_ptr<dds::Subscriber> sub_;
    int64_t rt0Ns_;
    double mono0S_;
    std::atomic<bool> stop_{false};
    std::mutex mutex_;
    Batch pending_;
    std::thread thread_;
};

// ---- the soak -----------------------------------------------------------------

enum class UnitState {
    kInactive,
    kStarting,
    kRunning,
    kReloading,
    kStopping,
    kAutoRestart,
    kFailed
};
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

class Soak {
  public:
    explicit Soak(Options o) : o_(std::move(o)) {}
    int run();

  private:
    // set-up
    bool setUp();
    bool prepareSimSequence();
    std::string configText(bool forStart);
    void writeConfig(const std::string& text);
    // clock and log
    double nowS() const {
        const auto ns = std::chrono::steady_clock::now().time_since_epoch();
        return std::chrono::duration<double>(ns).count() - mono0S_;
    }
    void logState(const std::string& state, const std::string& detail = "");
    void logFault(const FaultState& f, const std::string& phase, const std::string& detail = "");
    // the unit
    void startDaemon();
    void stopDaemon(bool restartAfter);
    void onNotify(const std::string& datagram);
    void onExit(int status);
    void superviseUnit();
    // the second subscriber
    void spawnView();
    void logRealtimeNeighbours(const std::string& when);
    // recording
    void drainRecorder();
    void drainProbe();
    void sampleProcess();
    // faults
    void runFaults();
    void inject(FaultState& f);
    void endInjection(FaultState& f);
    void evaluate(FaultState& f);
    void onStatusText(const std::string& text);
    void handlePrompt();
    bool daemonUp() const {
        return state_ == UnitState::kRunning || state_ == UnitState::kReloading;
    }
    // end
    int finish();

    Options o_;
    double mono0S_ = 0;
    int64_t rt0Ns_ = 0;
    fs::path tmpDir_;
    fs::path configFile_;
    fs::path reportsDir_;
    SoakLog log_;
    std::unique_ptr<NotifySocket> notify_;
    std::unique_ptr<Recorder> recorder_;
    std::unique_ptr<PlatformProbe> probe_;
    struct ProbeSecond {  // per CPU: the probe's runs of the current second, for the log
        int64_t second = -1;
        int runs = 0;
        double sum = 0, max = 0;
    };
    std::vector<std::pair<int, ProbeSecond>> probeSeconds_;
    std::vector<FaultState> faults_;
    SoakRecords rec_;

    // unit
    UnitState state_ = UnitState::kInactive;
    pid_t pid_ = -1;
    int run_ = 0;
    double spawnS_ = 0, readyS_ = 0, lastPingS_ = 0, killDeadlineS_ = 0, restartAtS_ = 0;
    double startupEstimateS_ = 1.0;
    bool stopRequested_ = false, restartAfterStop_ = false, killSent_ = false;
    std::deque<double> starts_;
    uint64_t pings_ = 0;
    std::string simFaultsThisRun_;
    bool corruptNextStart_ = false;
    bool stallInConfig_ = false;
    int64_t stallFrame_ = -1;
    bool goodReloadApplied_ = false;
    bool lockMemory_ = true;
    DaemonStatus lastStatus_;
    size_t logOffset_ = 0;

    // planner side
    pid_t viewPid_ = -1;
    int viewRuns_ = 0;
    double viewRespawnAtS_ = -1;
    HealthSeen lastHealth_;
    uint64_t lastSeq_ = 0;
    double nextProcS_ = 0;
    std::string statusSource_ = "starting";
    uint64_t statusFaults_ = 0;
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
    std::string tmpl = (fs::temp_directory_path() / "canopy-soak-XXXXXX").string();
    if (mkdtemp(tmpl.data()) == nullptr) return false;
    tmpDir_ = tmpl;
    notify_ = std::make_unique<NotifySocket>(tmpDir_ / "notify.sock");
    if (!notify_->ok()) {
        std::fprintf(stderr, "canopy-soak: %s: cannot bind the notify socket\n",
                     notify_->path().c_str());
        return false;
    }
    configFile_ = o_.output / "canopyd.toml";
    if (o_.source == "sim" && !prepareSimSequence()) return false;
    // Soak time 0 is now, after the (slow) rendering of the sim sequence.
    mono0S_ = 0;
    mono0S_ = nowS();
    rt0Ns_ = std::chrono::duration_cast<std::chrono::nanoseconds>(
                 std::chrono::system_clock::now().time_since_epoch())
                 .count();
    dds::SubscriberConfig sc;
    sc.domainId = static_cast<uint32_t>(o_.domainId);
    sc.framePeriodS = 1.0 / o_.fps;  // the daemon's map DEADLINE is 2 of these
    auto sub = dds::Subscriber::create(sc);
    if (!sub) {
        std::fprintf(stderr, "canopy-soak: DDS subscriber: %s\n", sub.error().message.c_str());
        return false;
    }
    recorder_ = std::make_unique<Recorder>(std::move(sub.value()), rt0Ns_, mono0S_);
    return true;
}

std::string Soak::configText(bool forStart) {
    std::ostringstream t;
    t << "# written by canopy-soak\n[service]\nlock_memory = " << (lockMemory_ ? "true" : "false")
      << "\nstatus_interval_ms = 250\n"
      << "capture_timeout_ms = 200\ndeadline_ms = " << o_.deadlineMs << "\nstate_dir = \""
      << reportsDir_.string() << "\"\n[camera]\nimage_width = " << o_.widthPx
      << "\nimage_height = " << o_.heightPx << "\n[source]\nkind = \"" << o_.source
      << "\"\n[source.camera]\nfps = " << o_.fps << "\n";
    if (o_.source == "sim") {
        t << "sim_path = \"" << o_.simPath.string() << "\"\nsim_faults = \"" << simFaultsThisRun_
          << "\"\n";
    } else {
        t << "guid = \"" << o_.guid << "\"\nmount_height_m = " << o_.mountHeightM
          << "\nmount_pitch_deg = " << o_.mountPitchDeg << "\n";
    }
    if (o_.source == "dc1394") {
        t << "[perception]\ncalibration_file = \"" << fs::absolute(o_.calibration).string()
          << "\"\n";
    }
    // sighup-good changes a reloadable key; it stays changed for the run.
    t << "[perception.disparity]\nnum_disparities = 32\nblock_size_px = 9\n"
      << "uniqueness_ratio_pct = " << (goodReloadApplied_ ? 15 : 10)
      << "\n[dds]\ndomain_id = " << o_.domainId << "\n";
    for (const char* thread : {"capture", "perception", "publish"}) {
        if (o_.normalScheduling) t << "[threads." << thread << "]\npolicy = \"other\"\ncpu = -1\n";
    }
    if (!forStart && stallInConfig_) {
        t << "[test]\nstall_frame = " << stallFrame_
          << "\nstall_ms = " << static_cast<int64_t>(o_.watchdogS * kStallWatchdogFactor * kMsPerS)
          << "\n";
    }
    return t.str();
}

void Soak::writeConfig(const std::string& text) {
    const fs::path tmp = configFile_.string() + ".tmp";
    std::ofstream(tmp, std::ios::trunc) << text;
    fs::rename(tmp, configFile_);
}

// ---- log ----------------------------------------------------------------------

void Soak::logState(const std::string& state, const std::string& detail) {
    Json j{{"type", "state"}, {"t", round3(nowS())}, {"utc", utcNow()},
           {"run", run_},     {"pid", pid_},         {"state", state}};
    if (!detail.empty()) j["detail"] = detail;
    log_.write(j);
    std::printf("[%8.2f s] canopyd run %d: %s%s%s\n", nowS(), run_, state.c_str(),
                detail.empty() ? "" : ": ", detail.c_str());
    std::fflush(stdout);
}

void Soak::logFault(const FaultState& f, const std::string& phase, const std::string& detail) {
    Json j{{"type", "fault"},
           {"t", round3(nowS())},
           {"kind", toString(f.out.plan.kind)},
           {"at_s", f.out.plan.atS},
           {"phase", phase}};
    if (!detail.empty()) j["detail"] = detail;
    log_.write(j);
    std::printf("[%8.2f s] fault %s: %s%s%s\n", nowS(), toString(f.out.plan.kind), phase.c_str(),
                detail.empty() ? "" : ": ", detail.c_str());
    std::fflush(stdout);
}

// ---- the unit (what systemd does) ---------------------------------------------

// Camera faults not yet fired go into this start's sim_faults, timed from
// the expected READY (the sim's schedule clock starts when it transmits,
// just before READY).
std::string simFaultsFor(std::vector<FaultState>& faults, int run, double expectedReadyS,
                         double fps) {
    std::string out;
    auto add = [&out](const std::string& item) { out += (out.empty() ? "" : ",") + item; };
    for (auto& f : faults) {
        if (f.phase != 0 || f.out.skipped || !isCameraFault(f.out.plan.kind)) continue;
        const double offset = f.out.plan.atS - expectedReadyS;
        if (offset < 0.5) continue;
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

void Soak::startDaemon() {
    const double now = nowS();
    while (!starts_.empty() && now - starts_.front() > o_.startLimitIntervalS) starts_.pop_front();
    if (static_cast<int>(starts_.size()) >= o_.startLimitBurst) {
        state_ = UnitState::kFailed;
        logState("failed", "start-limit-hit: " + std::to_string(starts_.size()) +
                               " starts within " + std::to_string(o_.startLimitIntervalS) + " s");
        return;
    }
    starts_.push_back(now);
    ++run_;
    if (o_.source == "sim")
        simFaultsThisRun_ = simFaultsFor(faults_, run_, now + startupEstimateS_, o_.fps);
    stallInConfig_ = false;
    if (corruptNextStart_) {
        writeConfig("[service\ndeadline_ms = \"fifteen\"\n# corrupted by canopy-soak\n");
        corruptNextStart_ = false;
    } else {
        writeConfig(configText(true));
    }
    const fs::path logFile = o_.output / ("canopyd-" + std::to_string(run_) + ".log");
    logOffset_ = 0;
    const auto watchdogUs = static_cast<int64_t>(o_.watchdogS * 1e6);
    // The soak injects perception stalls through [test] keys.
    pid_ =
        spawnLogged({o_.binDir + "/canopyd", "--config", configFile_.string(), "--allow-test-keys"},
                    {{"NOTIFY_SOCKET", notify_->path().string()},
                     {"WATCHDOG_USEC", std::to_string(watchdogUs)}},
                    logFile);
    spawnS_ = now;
    stopRequested_ = restartAfterStop_ = killSent_ = false;
    if (pid_ < 0) {
        state_ = UnitState::kFailed;
        logState("failed", std::string("cannot spawn canopyd: ") + std::strerror(errno));
        return;
    }
    state_ = UnitState::kStarting;
    logState("starting", "sim_faults=\"" + simFaultsThisRun_ + "\"");
}

void Soak::stopDaemon(bool restartAfter) {
    if (pid_ <= 0 || state_ == UnitState::kStopping) return;
    kill(pid_, SIGTERM);
    state_ = UnitState::kStopping;
    stopRequested_ = true;
    restartAfterStop_ = restartAfter;
    killDeadlineS_ = nowS() + kStopTimeoutS;
    logState("stopping", "SIGTERM sent");
}

void Soak::onNotify(const std::string& datagram) {
    std::stringstream lines(datagram);
    for (std::string line; std::getline(lines, line);) {
        const double now = nowS();
        if (line == "WATCHDOG=1") {
            lastPingS_ = now;
            ++pings_;
            continue;
        }
        log_.write(Json{{"type", "notify"}, {"t", round3(now)}, {"run", run_}, {"text", line}});
        if (line == "READY=1") {
            lastPingS_ = now;
            if (state_ == UnitState::kStarting) {
                readyS_ = now;
                rec_.readyS.push_back(now);
                startupEstimateS_ = now - spawnS_;
                state_ = UnitState::kRunning;
                logState("running", "READY=1 after " + std::to_string(now - spawnS_) + " s");
                for (auto& f : faults_) {
                    if (f.run == run_ && f.phase == 0)
                        f.out.plan.atS = readyS_ + f.offsetS - kCameraLeadS;
                }
            } else if (state_ == UnitState::kReloading) {
                state_ = UnitState::kRunning;
                logState("running", "READY=1 after reload");
                for (auto& f : faults_) {
                    if (f.phase >= 1 && f.phase < 3) f.sawReloadReady = true;
                }
            }
        } else if (line == "RELOADING=1") {
            state_ = UnitState::kReloading;
            logState("reloading");
        } else if (line == "STOPPING=1") {
            if (state_ != UnitState::kStopping) killDeadlineS_ = now + kStopTimeoutS;
            state_ = UnitState::kStopping;
            logState("stopping", "STOPPING=1");
        } else if (line.rfind("STATUS=", 0) == 0) {
            onStatusText(line.substr(7));
        }
    }
}

void Soak::onStatusText(const std::string& text) {
    lastStatus_ = parseDaemonStatus(text);
    if (lastStatus_.counters) {
        statusSource_ = lastStatus_.source;
        statusFaults_ = lastStatus_.faults;
        log_.write(Json{{"type", "status"},
                        {"t", round3(nowS())},
                        {"run", run_},
                        {"fps", lastStatus_.fps},
                        {"e2e_p99_ms", lastStatus_.e2eP99Ms},
                        {"misses", lastStatus_.misses},
                        {"drops", lastStatus_.drops},
                        {"faults", lastStatus_.faults},
                        {"source", lastStatus_.source}});
    }
    for (auto& f : faults_) {
        if (f.phase == 0 || f.phase == 3 || f.out.detectedS >= 0) continue;
        const FaultKind k = f.out.plan.kind;
        const bool cameraDown = statusSource_ == "lost" || statusSource_ == "recovering";
        const bool cameraSeen =
            (k == FaultKind::kUnplug && cameraDown) ||
            ((k == FaultKind::kBusReset || k == FaultKind::kTimeout || k == FaultKind::kCorrupt) &&
             (cameraDown || statusFaults_ > f.faultsAtStart));
        const bool rejected = k == FaultKind::kSighupBad && lastStatus_.reloadRejected;
        const bool stalled =
            k == FaultKind::kPerceptionStall && lastStatus_.stalledIn("perception");
        if (!cameraSeen && !rejected && !stalled) continue;
        f.out.detectedS = nowS();
        f.out.detectedBy = "STATUS=" + text;
        logFault(f, "detected", f.out.detectedBy);
    }
}

void Soak::onExit(int status) {
    const double now = nowS();
    const std::string how = describeWaitStatus(status);
    const bool clean = (WIFEXITED(status) && WEXITSTATUS(status) == 0) ||
                       (WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM);
    const pid_t old = pid_;
    pid_ = -1;
    logState("exited", how + " (pid " + std::to_string(old) + ")");
    bool explained = false;
    for (auto& f : faults_) {
        if (f.phase == 0 || f.phase == 3 || !expectsRestart(f.out.plan.kind)) continue;
        explained = true;
        const FaultKind k = f.out.plan.kind;
        if (k == FaultKind::kSigterm && clean && f.out.detectedS < 0) {
            f.out.detectedS = now;
            f.out.detectedBy = "STOPPING=1 then " + how;
            logFault(f, "detected", f.out.detectedBy);
        }
        if (k == FaultKind::kCorruptConfig && f.runAtStart != run_ && !clean) {
            const fs::path logFile = o_.output / ("canopyd-" + std::to_string(run_) + ".log");
            std::ifstream in(logFile);
            std::string text((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
            const size_t at = text.find("config rejected");
            if (at != std::string::npos && f.out.detectedS < 0) {
                f.out.detectedS = now;
                std::string said = text.substr(at, text.find('\n', text.find('\n', at) + 1) - at);
                std::replace(said.begin(), said.end(), '\n', ' ');
                f.out.detectedBy = how + ", log: " + said;
                logFault(f, "detected", f.out.detectedBy);
            }
            writeConfig(configText(true));  // the operator fixes the file
            corruptNextStart_ = false;
            logFault(f, "restored", "good config written back before the automatic restart");
        }
    }
    if (!explained && !stopRequested_) {
        ++rec_.unexpectedExits;
        rec_.unexpectedExitDetail += how + " at " + std::to_string(now) + " s; ";
    }
    if (stopRequested_) {
        if (restartAfterStop_) {
            startDaemon();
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
    restartAtS_ = now + o_.restartS;
    logState("auto-restart", "Restart=on-failure in " + std::to_string(o_.restartS) + " s");
}

void Soak::superviseUnit() {
    const double now = nowS();
    if (pid_ > 0) {
        int status = 0;
        if (reaped(pid_, status)) return onExit(status);
    }
    if (state_ == UnitState::kAutoRestart && now >= restartAtS_) return startDaemon();
    if (state_ == UnitState::kStarting && now - spawnS_ > kStartTimeoutS && !killSent_) {
        logState("start-timeout", "no READY=1 within TimeoutStartSec; SIGKILL");
        kill(pid_, SIGKILL);
        killSent_ = true;
    }
    if (daemonUp() && now - lastPingS_ > o_.watchdogS && !killSent_) {
        logState("watchdog-timeout", "no WATCHDOG=1 for " + std::to_string(now - lastPingS_) +
                                         " s (limit " + std::to_string(o_.watchdogS) +
                                         " s); SIGABRT");
        kill(pid_, SIGABRT);
        rec_.kills.push_back({now, true});
        logRealtimeNeighbours("at the watchdog kill");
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

// Other real-time threads compete with canopyd's FIFO capture and
// perception threads (another soak's stall fault starves ours): say so.
void Soak::logRealtimeNeighbours(const std::string& when) {
    const auto threads = otherRealtimeThreads(pid_);
    if (threads.empty()) return;
    Json list = Json::array();
    for (const auto& t : threads) list.push_back(t);
    log_.write(Json{{"type", "environment"},
                    {"t", round3(nowS())},
                    {"when", when},
                    {"other_realtime_threads", list}});
    std::printf(
        "[%8.2f s] warning: %zu other real-time threads on this machine %s (first: %s); "
        "they compete with canopyd's FIFO threads\n",
        nowS(), threads.size(), when.c_str(), threads.front().c_str());
}

void Soak::spawnView() {
    ++viewRuns_;
    char fps[32];
    std::snprintf(fps, sizeof(fps), "%g", o_.fps);
    viewPid_ = spawnLogged({o_.binDir + "/canopy-view", "--domain", std::to_string(o_.domainId),
                            "--fps", fps, "--quiet", "--ros-grid", "none"},
                           {}, o_.output / ("canopy-view-" + std::to_string(viewRuns_) + ".log"));
    log_.write(Json{
        {"type", "subscriber"}, {"t", round3(nowS())}, {"pid", viewPid_}, {"event", "spawned"}});
}

// ---- recording --------------------------------------------------------------------

void Soak::drainRecorder() {
    Recorder::Batch b = recorder_->drain();
    for (auto& m : b.maps) {
        m.run = run_;
        rec_.maps.push_back(m);
        lastSeq_ = m.sequence;
        log_.write(Json{{"type", "map"},
                        {"t", round3(m.tS)},
                        {"run", m.run},
                        {"seq", m.sequence},
                        {"lat_ms", round3(m.latencyMs)}});
    }
    for (auto& h : b.health) {
        lastHealth_ = h;
        log_.write(Json{{"type", "health"},
                        {"t", round3(h.tS)},
                        {"run", run_},
                        {"fps", round3(h.fps)},
                        {"published", h.published},
                        {"faults", h.faults},
                        {"misses", h.misses},
                        {"source", h.source},
                        {"stalled", h.stalled}});
        for (auto& f : faults_) {
            const FaultKind k = f.out.plan.kind;
            if (f.phase == 0 || f.phase == 3 || f.out.detectedS >= 0 || !isCameraFault(k)) continue;
            const bool down = h.source == "lost" || h.source == "recovering";
            if ((k == FaultKind::kUnplug && down) ||
                (k != FaultKind::kUnplug && (down || h.faults > f.faultsAtStart))) {
                f.out.detectedS = h.tS;
                f.out.detectedBy =
                    "health: source=" + h.source + " faults=" + std::to_string(h.faults);
                logFault(f, "detected", f.out.detectedBy);
            }
        }
    }
    for (size_t i = 0; i < b.misses.size(); ++i) {
        rec_.misses.push_back(b.misses[i]);
        log_.write(Json{{"type", "miss"},
                        {"t", round3(b.misses[i].tS)},
                        {"late_ms", round3(b.misses[i].lateMs)},
                        {"stage", b.missStages[i]}});
    }
}

// Keeps every probe run for the checks and logs one line per CPU and second
// (runs, mean and worst slowdown) for the report.
void Soak::drainProbe() {
    if (!probe_) return;
    for (const auto& p : probe_->drain()) {
        rec_.platform.push_back(p);
        auto it = std::find_if(probeSeconds_.begin(), probeSeconds_.end(),
                               [&p](const auto& e) { return e.first == p.cpu; });
        if (it == probeSeconds_.end())
            it = probeSeconds_.insert(probeSeconds_.end(), {p.cpu, ProbeSecond{}});
        ProbeSecond& b = it->second;
        const auto second = static_cast<int64_t>(std::floor(p.tS));
        if (b.second != second) {
            if (b.runs > 0)
                log_.write(Json{{"type", "platform"},
                                {"t", b.second},
                                {"cpu", p.cpu},
                                {"runs", b.runs},
                                {"mean_x", round3(b.sum / b.runs)},
                                {"max_x", round3(b.max)}});
            b = ProbeSecond{second, 0, 0.0, 0.0};
        }
        ++b.runs;
        b.sum += p.slowdown;
        b.max = std::max(b.max, p.slowdown);
    }
}

void Soak::sampleProcess() {
    const double now = nowS();
    if (now < nextProcS_) return;
    nextProcS_ = now + kProcSampleS;
    if (pid_ <= 0 || !daemonUp()) return;
    const ProcSample s = sampleProc(pid_);
    if (s.rssKb < 0) return;
    rec_.procs.push_back({now, run_, now - readyS_, s.rssKb, s.fds});
    log_.write(Json{{"type", "proc"},
                    {"t", round3(now)},
                    {"run", run_},
                    {"pid", pid_},
                    {"rss_kb", s.rssKb},
                    {"fds", s.fds},
                    {"pings", pings_}});
}

// ---- faults -------------------------------------------------------------------------

void Soak::inject(FaultState& f) {
    const double now = nowS();
    f.out.startS = now;
    f.faultsAtStart = std::max(lastHealth_.faults, statusFaults_);
    f.runAtStart = run_;
    f.phase = 1;
    const FaultKind k = f.out.plan.kind;
    std::string detail;
    switch (k) {
        case FaultKind::kBusReset:
        case FaultKind::kUnplug:
        case FaultKind::kTimeout:
        case FaultKind::kCorrupt:
            detail = "sim schedule of run " + std::to_string(f.run);
            break;
        case FaultKind::kSighupBad:
            writeConfig(configText(false) + "\nthis is = = not toml\n");
            kill(pid_, SIGHUP);
            detail = "config with a syntax error, SIGHUP";
            break;
        case FaultKind::kSighupGood:
            goodReloadApplied_ = true;
            writeConfig(configText(false));
            kill(pid_, SIGHUP);
            detail = "perception.disparity.uniqueness_ratio_pct 10 -> 15, SIGHUP";
            break;
        case FaultKind::kCpuHog: {
            const long cores = std::max(1L, sysconf(_SC_NPROCESSORS_ONLN));
            for (long c = 0; c < cores; ++c) f.children.push_back(forkCpuHog(f.out.plan.durationS));
            detail = std::to_string(cores) + " busy processes";
            break;
        }
        case FaultKind::kMemory:
            f.children.push_back(forkMemoryHog(o_.memoryMb, f.out.plan.durationS));
            detail = std::to_string(o_.memoryMb) + " MiB touched";
            break;
        case FaultKind::kSubscriberStall:
            kill(viewPid_, SIGSTOP);
            detail = "SIGSTOP canopy-view pid " + std::to_string(viewPid_);
            break;
        case FaultKind::kSubscriberVanish:
            kill(viewPid_, SIGKILL);
            detail = "SIGKILL canopy-view pid " + std::to_string(viewPid_);
            viewRespawnAtS_ = now + kViewRespawnS;
            break;
        case FaultKind::kPerceptionStall:
            kill(pid_, SIGUSR1);  // a report snapshot: the killed run writes none
            stallInConfig_ = true;
            stallFrame_ = static_cast<int64_t>(lastSeq_) + std::lround(kStallLeadS * o_.fps);
            writeConfig(configText(false));
            kill(pid_, SIGHUP);
            detail = "SIGUSR1, then [test] stall_frame = " + std::to_string(stallFrame_) + " for " +
                     std::to_string(o_.watchdogS * kStallWatchdogFactor) + " s, SIGHUP";
            break;
        case FaultKind::kSigterm:
            stopDaemon(true);
            detail = "SIGTERM, then start (systemctl restart)";
            break;
        case FaultKind::kCorruptConfig:
            corruptNextStart_ = true;
            stopDaemon(true);
            detail = "SIGTERM, corrupt config, start";
            break;
    }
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

void Soak::endInjection(FaultState& f) {
    const FaultKind k = f.out.plan.kind;
    if (k == FaultKind::kSubscriberStall) kill(viewPid_, SIGCONT);
    for (pid_t child : f.children) {
        kill(child, SIGKILL);
        waitpid(child, nullptr, 0);
    }
    f.children.clear();
    f.out.endS = nowS();
    f.phase = 2;
    logFault(f, "end", k == FaultKind::kSubscriberStall ? "SIGCONT" : "");
}

// Recovered: the daemon publishes again after the injection ended, with
// the camera running (and, after a restart, from a new run).
void Soak::evaluate(FaultState& f) {
    const double now = nowS();
    const FaultKind k = f.out.plan.kind;
    if (f.phase == 1 && f.out.endS < 0 && !f.awaitingEnter) {
        const double leadS = isCameraFault(k) && o_.source == "sim" ? kCameraLeadS : 0.0;
        if (now >= f.out.startS + f.out.plan.durationS + leadS) endInjection(f);
        if (isRideThrough(k) && f.runAtStart != run_) f.out.disturbed = "daemon restarted";
        return;
    }
    if (f.phase != 2) return;
    if (k == FaultKind::kSighupGood && f.out.detectedS < 0 && f.sawReloadReady) {
        const fs::path logFile = o_.output / ("canopyd-" + std::to_string(run_) + ".log");
        std::ifstream in(logFile);
        const std::string text((std::istreambuf_iterator<char>(in)),
                               std::istreambuf_iterator<char>());
        if (text.find("reload: applied") != std::string::npos && !lastStatus_.reloadRejected) {
            f.out.detectedS = now;
            f.out.detectedBy = "RELOADING=1, READY=1, log 'reload: applied'";
            logFault(f, "detected", f.out.detectedBy);
        }
    }
    if (k == FaultKind::kSighupBad && f.out.detectedS >= 0 && f.sawReloadReady &&
        f.runAtStart == run_) {
        writeConfig(configText(false));  // the operator fixes the file
    }
    if (f.out.detectedS >= 0 && f.out.recoveredS < 0 && !rec_.maps.empty()) {
        const MapRecord& m = rec_.maps.back();
        const bool newRun = !expectsRestart(k) || m.run > f.runAtStart;
        const bool sameRun = expectsRestart(k) || m.run == f.runAtStart;
        const bool camera = statusSource_ == "running" || lastHealth_.source == "running";
        const bool reloadDone =
            (k != FaultKind::kSighupBad && k != FaultKind::kSighupGood) || f.sawReloadReady;
        const bool fpsOk = !isRideThrough(k) || (lastHealth_.tS > f.out.endS &&
                                                 lastHealth_.fps >= kHealthyFpsFraction * o_.fps);
        if (m.tS > f.out.endS && m.tS >= f.out.detectedS && newRun && sameRun && camera &&
            reloadDone && fpsOk) {
            f.out.recoveredS = m.tS;
            char text[96];
            std::snprintf(text, sizeof(text), "map seq %llu, %.2f s after the injection ended",
                          static_cast<unsigned long long>(m.sequence), f.out.recoveryS());
            logFault(f, "recovered", text);
        }
    }
    if (isRideThrough(k) && f.out.disturbed.empty()) {
        if (f.runAtStart != run_) f.out.disturbed = "daemon restarted";
        for (size_t i = rec_.maps.size(); i-- > 1;) {
            const auto& b = rec_.maps[i];
            if (b.tS < f.out.startS) break;
            if (b.tS - rec_.maps[i - 1].tS > kRideThroughMaxGapS && b.tS <= f.out.endS + 0.5) {
                f.out.disturbed = "map gap of " + std::to_string(b.tS - rec_.maps[i - 1].tS) + " s";
            }
        }
    }
    const bool timedOut = now > f.out.endS + f.out.boundS + kStopTimeoutS;
    if (f.out.recoveredS >= 0 || timedOut) {
        f.phase = 3;
        const std::string verdict = f.out.passed() ? "PASS" : "FAIL";
        logFault(f, "done", verdict);
    }
}

void Soak::handlePrompt() {
    pollfd pfd{STDIN_FILENO, POLLIN, 0};
    const bool line = poll(&pfd, 1, 0) > 0;
    std::string text;
    if (line) std::getline(std::cin, text);
    for (auto& f : faults_) {
        if (!f.awaitingEnter) continue;
        if (line) {
            f.awaitingEnter = false;
            if (f.phase == 0) {
                f.out.plan.atS = nowS();
                inject(f);
                f.awaitingEnter = true;
                f.promptS = nowS();
                std::printf("\n>>> Camera unplugged. REPLUG it now, then press Enter.\n");
            } else {
                f.out.plan.durationS = nowS() - f.out.startS;
                endInjection(f);
            }
        } else if (nowS() - f.promptS > kPromptTimeoutS) {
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

void Soak::runFaults() {
    const double now = nowS();
    for (auto& f : faults_) {
        if (f.phase == 0 && !f.out.skipped && !f.awaitingEnter && now >= f.out.plan.atS) {
            const FaultKind k = f.out.plan.kind;
            if (isCameraFault(k) && o_.source == "dc1394") {
                if (k == FaultKind::kUnplug && o_.interactive) {
                    f.awaitingEnter = true;
                    f.promptS = now;
                    std::printf(
                        "\n>>> FAULT unplug: UNPLUG the camera now, then press Enter "
                        "(60 s, else skipped).\n");
                    std::fflush(stdout);
                    continue;
                }
                f.out.skipped = true;
                f.out.note = k == FaultKind::kUnplug
                                 ? "needs hands: run with --interactive"
                                 : "sim only: cannot be injected into a real camera";
                f.phase = 3;
                logFault(f, "skipped", f.out.note);
                continue;
            }
            if (isCameraFault(k) && f.run != run_) {
                // Scheduled into a run that ended before it fired.
                if (daemonUp()) {
                    f.out.skipped = true;
                    f.out.note = "the daemon restarted before the sim fired it";
                    f.phase = 3;
                    logFault(f, "skipped", f.out.note);
                }
                continue;
            }
            const bool needsDaemon = !isCameraFault(k) && !isRideThrough(k);
            const bool needsView =
                k == FaultKind::kSubscriberStall || k == FaultKind::kSubscriberVanish;
            if ((needsDaemon && state_ != UnitState::kRunning) || (needsView && viewPid_ <= 0))
                continue;
            inject(f);
        }
        if (f.phase == 1 || f.phase == 2) evaluate(f);
    }
    if (viewRespawnAtS_ >= 0 && now >= viewRespawnAtS_) {
        viewRespawnAtS_ = -1;
        spawnView();
    }
}

// ---- main loop and end ----------------------------------------------------------------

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
    for (const auto& p : plan) {
        FaultState f;
        f.out.plan = p;
        f.out.boundS = recoveryBoundS(p.kind, o_.watchdogS);
        faults_.push_back(f);
    }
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
    logRealtimeNeighbours("at start");
    probe_ = std::make_unique<PlatformProbe>(mono0S_);
    spawnView();
    startDaemon();
    while (!gStop && nowS() < o_.durationS && state_ != UnitState::kFailed) {
        std::vector<pollfd> fds{{notify_->fd(), POLLIN, 0}};
        poll(fds.data(), fds.size(), kPollSliceMs);
        for (const auto& d : notify_->read()) onNotify(d);
        superviseUnit();
        drainRecorder();
        drainProbe();
        sampleProcess();
        if (o_.interactive) handlePrompt();
        runFaults();
        int status = 0;
        if (viewPid_ > 0 && reaped(viewPid_, status)) {
            log_.write(Json{{"type", "subscriber"},
                            {"t", round3(nowS())},
                            {"pid", viewPid_},
                            {"event", describeWaitStatus(status)}});
            viewPid_ = -1;
        }
    }
    return finish();
}

int Soak::finish() {
    const bool interrupted = gStop != 0;
    if (state_ != UnitState::kFailed && pid_ > 0) {
        stopDaemon(false);
        while (pid_ > 0) {
            poll(nullptr, 0, kPollSliceMs);
            for (const auto& d : notify_->read()) onNotify(d);
            superviseUnit();
            drainRecorder();
        }
    }
    for (auto& f : faults_) {
        for (pid_t child : f.children) {
            kill(child, SIGKILL);
            waitpid(child, nullptr, 0);
        }
        if (f.phase == 0 && !f.out.skipped) f.out.note = "not reached before the end of the run";
    }
    if (viewPid_ > 0) {
        kill(viewPid_, SIGCONT);
        kill(viewPid_, SIGTERM);
        waitpid(viewPid_, nullptr, 0);
    }
    rec_.endS = nowS();
    Json faultsJson = Json::array();
    for (auto& f : faults_) {
        rec_.faults.push_back(f.out);
        const FaultOutcome& x = f.out;
        Json j{{"type", "fault_result"},
               {"kind", toString(x.plan.kind)},
               {"at_s", round3(x.plan.atS)},
               {"duration_s", x.plan.durationS},
               {"start_s", round3(x.startS)},
               {"end_s", round3(x.endS)},
               {"detected_s", round3(x.detectedS)},
               {"recovered_s", round3(x.recoveredS)},
               {"recovery_s", round3(x.recoveryS())},
               {"bound_s", x.boundS},
               {"detected_by", x.detectedBy},
               {"skipped", x.skipped},
               {"result", x.skipped    ? "SKIPPED"
                          : x.passed() ? "PASS"
                                       : "FAIL"}};
        if (!x.note.empty()) j["note"] = x.note;
        if (!x.disturbed.empty()) j["disturbed"] = x.disturbed;
        log_.write(j);
    }
    drainProbe();
    if (probe_) {
        rec_.platformRealtime = probe_->realtime();
        std::string base;
        for (double ms : probe_->baseMs()) base += (base.empty() ? "" : ", ") + std::to_string(ms);
        probe_.reset();
        const std::string summary = platformSummary(rec_);
        log_.write(Json{{"type", "platform_summary"},
                        {"realtime", rec_.platformRealtime},
                        {"base_ms", base},
                        {"text", summary}});
        std::printf("  %s (fastest run per CPU: %s ms)\n", summary.c_str(), base.c_str());
    }
    CheckLimits limits;
    limits.tolerancePct = o_.tolerancePct;
    limits.deadlineMs = o_.deadlineMs;
    limits.framePeriodMs = 1e3 / o_.fps;
    const auto checks = runChecks(rec_, limits);
    bool all = !interrupted && state_ != UnitState::kFailed;
    std::printf("\ncanopy-soak: %.1f s, %d daemon starts, %zu maps, unit %s\n", rec_.endS, run_,
                rec_.maps.size(), toString(state_));
    for (const auto& f : rec_.faults) {
        std::printf("  fault %-18s @%7.1f s  %-7s recovery %6.2f s (bound %.1f s)  %s\n",
                    toString(f.plan.kind), f.plan.atS,
                    f.skipped    ? "SKIPPED"
                    : f.passed() ? "PASS"
                                 : "FAIL",
                    f.recoveryS(), f.boundS, f.skipped ? f.note.c_str() : f.disturbed.c_str());
    }
    for (const auto& c : checks) {
        all = all && c.passed;
        log_.write(Json{{"type", "check"},
                        {"name", c.name},
                        {"result", c.passed ? "PASS" : "FAIL"},
                        {"detail", c.detail}});
        std::printf("  %s %s: %s\n", c.passed ? "PASS" : "FAIL", c.name.c_str(), c.detail.c_str());
    }
    if (state_ == UnitState::kFailed) std::printf("  FAIL the unit ended in state failed\n");
    if (interrupted) std::printf("  FAIL interrupted\n");
    log_.write(Json{{"type", "end"},
                    {"t", round3(rec_.endS)},
                    {"utc", utcNow()},
                    {"starts", run_},
                    {"maps", rec_.maps.size()},
                    {"interrupted", interrupted},
                    {"result", all ? "PASS" : "FAIL"}});
    std::printf("canopy-soak: %s; log %s\n", all ? "PASS" : "FAIL",
                (o_.output / "soak-log.jsonl").c_str());
    std::fflush(stdout);
    recorder_.reset();
    std::error_code ec;
    notify_.reset();
    fs::remove_all(tmpDir_, ec);
    if (!o_.noReport) {
        // Our own canopy-report (it reads soak logs), else the one in --bin-dir.
        fs::path report = fs::read_symlink("/proc/self/exe", ec).parent_path() / "canopy-report";
        if (ec || !fs::exists(report)) report = o_.binDir + "/canopy-report";
        std::vector<std::string> argv{report.string(), (o_.output / "soak-log.jsonl").string()};
        for (const auto& e : fs::directory_iterator(reportsDir_, ec)) {
            const std::string name = e.path().filename().string();
            if (name.rfind("deadline-report-", 0) == 0 && name != "deadline-report-latest.json")
                argv.push_back(e.path().string());
        }
        std::sort(argv.begin() + 2, argv.end());
        argv.push_back("--output");
        argv.push_back((o_.output / "report").string());
        const pid_t pid = spawnLogged(argv, {}, o_.output / "canopy-report.log");
        int status = 0;
        if (pid > 0) waitpid(pid, &status, 0);
        std::printf("canopy-report: %s -> %s\n", describeWaitStatus(status).c_str(),
                    (o_.output / "report" / "summary.txt").c_str());
        if (pid <= 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) all = false;
    }
    return all ? kExitPass : kExitFail;
}

}  // namespace
}  // namespace canopy::soak

// Exceptions (out of memory, a filesystem error in set-up) end here as a
// message and exit 2.
int main(int argc, char** argv) try {
    using namespace canopy::soak;
    if (argc == 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
        usage(stdout);
        return kExitPass;
    }
    Options options;
    if (const std::string why = parseArgs(argc, argv, options); !why.empty()) {
        std::fprintf(stderr, "canopy-soak: %s\n", why.c_str());
        usage(stderr);
        return kExitUsage;
    }
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    std::signal(SIGPIPE, SIG_IGN);
    Soak soak(options);
    return soak.run();
} catch (const std::exception& e) {
    std::fprintf(stderr, "canopy-soak: %s\n", e.what());
    return canopy::soak::kExitUsage;
}
