// canopy-soak's planner side: an in-process canopy_dds subscriber whose
// thread takes every map, health sample and deadline miss as a planner
// would; the main loop drains it into the log (map, health and miss
// records) and the soak's records.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "canopy/dds/subscriber.h"
#include "platform_probe.h"
#include "soak_checks.h"
#include "soak_log.h"

namespace canopy::soak {

// One health sample as the planner saw it.
struct HealthSeen {
    double tS = 0;
    double fps = 0;
    uint64_t published = 0, faults = 0, misses = 0;
    std::string source, stalled;
};

// Subscribes in-process; a thread takes every sample and queues it for the
// main loop.
class Recorder {
  public:
    Recorder(std::unique_ptr<dds::Subscriber> sub, const SoakClock& clock);
    ~Recorder();
    Recorder(const Recorder&) = delete;
    Recorder& operator=(const Recorder&) = delete;

    struct Batch {
        std::vector<MapRecord> maps;
        std::vector<HealthSeen> health;
        std::vector<MissRecord> misses;
        std::vector<std::string> missStages;
    };
    // Main loop: what arrived since the last call.
    Batch drain();

  private:
    void loop();

    std::unique_ptr<dds::Subscriber> sub_;
    const SoakClock& clock_;
    std::atomic<bool> stop_{false};
    std::mutex mutex_;
    Batch pending_;
    std::thread thread_;
};

// The main loop's side of the recorder: logs what arrived, keeps the maps
// and misses for the checks and the newest health sample and sequence.
class PlannerSide {
  public:
    PlannerSide(std::unique_ptr<Recorder> recorder, SoakLog& log, SoakRecords& records)
        : recorder_(std::move(recorder)), log_(log), rec_(records) {}

    // Drains the recorder; maps count for daemon run `run`. `onHealth` sees
    // each health sample right after it is logged.
    void drain(int run, const std::function<void(const HealthSeen&)>& onHealth);
    // Ends the subscriber thread (after the last drain).
    void stop() { recorder_.reset(); }

    const HealthSeen& lastHealth() const { return lastHealth_; }
    uint64_t lastSequence() const { return lastSeq_; }

  private:
    std::unique_ptr<Recorder> recorder_;
    SoakLog& log_;
    SoakRecords& rec_;
    HealthSeen lastHealth_;
    uint64_t lastSeq_ = 0;
};

// The platform probe's runs: every one kept for the checks, one `platform`
// record per CPU and second (runs, mean and worst slowdown) for the report.
class ProbeRecorder {
  public:
    ProbeRecorder(std::unique_ptr<PlatformProbe> probe, SoakLog& log, SoakRecords& records)
        : probe_(std::move(probe)), log_(log), rec_(records) {}

    void drain();
    // At the end: the last runs, whether the probe ran real-time, and the
    // `platform_summary` record (also on stdout). Stops the probe.
    void finish();

  private:
    struct Second {  // per CPU: the probe's runs of the current second
        int64_t second = -1;
        int runs = 0;
        double sum = 0, max = 0;
    };
    std::unique_ptr<PlatformProbe> probe_;
    SoakLog& log_;
    SoakRecords& rec_;
    std::vector<std::pair<int, Second>> seconds_;
};

}  // namespace canopy::soak
