// The frame path of canopyd: pools, rings and the capture, perception and
// publish threads (see thread_table.h). The supervisor (canopyd's main
// thread) owns an Engine and observes it through heartbeats() and
// snapshot(); it never touches frames.
//
// Pools (allocated once in create(), sized from the config):
//   frame slots  [pool_frames]   capture -> perception   (StereoFrame)
//   map slots    [pool_results]  perception -> publish   (FrameResult + header)
//   health slots [3]             supervisor -> publish   (Health)
// Slot indices travel through SPSC rings; each pool has a "free" ring going
// back. Every ring can hold its whole pool, so a push can never fail.
//
// Drop policy (documented in docs/daemon.md):
//   real-time pacing: capture never waits for the pipeline. With no free
//   frame slot, the frame is still read (the camera's buffer is consumed)
//   into a scratch slot and dropped: `drops.no_frame_slot`. With no free
//   map slot, perception drops the frame before processing it:
//   `drops.no_map_slot`. The newest frame is the one dropped, so the ring
//   stays strictly single-producer/single-consumer. Perception itself takes
//   the NEWEST queued frame and returns older ones unprocessed:
//   `drops.stale` (latency stays one frame deep when perception is slow).
//   as-fast-as-consumed pacing (offline, benchmarks): the stages wait for
//   slots instead, so every frame is processed and none is dropped.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "canopy/algo/pipeline.h"
#include "canopy/common/spsc_ring.h"
#include "canopy/common/wake_signal.h"
#include "canopy/drivers/frame_source.h"
#include "canopy/service/health.h"
#include "canopy/service/latency_histogram.h"
#include "canopy/service/thread_table.h"

namespace canopy::service {

// Where finished frames go. The DDS adapter implements it for canopyd; the
// publish thread is its only caller.
class MapSink {
  public:
    virtual ~MapSink() = default;
    virtual bool publishMap(const MapHeader& header, const algo::FrameResult& result) = 0;
    virtual bool publishHealth(const Health& health) = 0;
    // A frame that missed its deadline (after its map was written).
    virtual bool publishDeadlineMiss(const MissEvent& miss, const MapHeader& header) = 0;
};

struct EngineConfig {
    int poolFrames = 4;
    int poolResults = 3;
    int64_t deadlineNs = 66'666'667;      // service.deadline_ms: exposure to dds_write returned
    int64_t readTimeoutNs = 200'000'000;  // source read timeout
    int64_t idleWaitNs = 100'000'000;     // consumer wait before a heartbeat
    bool waitForSlots = false;            // true: as-fast-as-consumed, never drop
    bool exitAtEnd = false;               // end of stream -> drain and finish
    int maxMissEvents = 1024;
    ThreadTable threads = defaultThreadTable();
    int64_t testStallFrame = -1;
    int64_t testStallNs = 0;
};

class Engine {
  public:
    static Result<std::unique_ptr<Engine>> create(const EngineConfig& config,
                                                  std::unique_ptr<drivers::FrameSource> source,
                                                  std::unique_ptr<algo::Pipeline> pipeline,
                                                  std::unique_ptr<MapSink> sink);
    ~Engine();
    Engine(const Engine&) = delete;
    Engine& operator=(const Engine&) = delete;

    // Starts the source and the three threads. Scheduling warnings (no RT
    // permission) are collected in startWarnings().
    Status start();
    // Stops capture; perception and publish drain what is queued; joins.
    void stopAndDrain();
    // True once the stream ended with exitAtEnd and everything was published.
    bool finished() const { return finished_.load(std::memory_order_acquire); }

    // Supervisor thread: hand a new pipeline to perception (taken at the next
    // frame boundary). The old one is released by collectRetired().
    void replacePipeline(std::unique_ptr<algo::Pipeline> next);
    void collectRetired();
    void setTestStall(int64_t frame, int64_t stallNs);
    // Supervisor thread: new camera gain/shutter/AE settings for a running
    // source (validated here; the capture thread applies them between frames
    // through the source's lock-free mailbox). Error if the source has none.
    Status requestSourceExposure(const drivers::CameraExposure& settings) {
        return source_->requestExposure(settings);
    }

    // Supervisor thread: queue a health sample for the publish thread.
    bool submitHealth(const Health& health);

    std::array<uint64_t, kThreadCount> heartbeats() const;
    // Fills counters and the latency summaries since start (the deadline
    // report's); leaves identity fields alone.
    void fillSnapshot(Health& out) const;
    // Supervisor thread only: each stage's latency over the health period
    // since the previous call (the Health topic's stages), starting a new one.
    void closeHealthPeriod(std::array<LatencySummary, kStageCount>& out);
    const std::vector<std::string>& startWarnings() const { return startWarnings_; }
    const drivers::FrameSource& source() const { return *source_; }
    // Since start, for the deadline report.
    const LatencyHistogram& histogram(Stage stage) const {
        return histograms_[stageIndex(stage)].total();
    }
    std::vector<MissEvent> missEvents() const;
    const EngineCounters& counters() const { return counters_; }

    // Allocation probes: how many heap allocations each thread made after its
    // warm-up (filled only when an allocation counter is installed; see
    // alloc_probe.h). Index by ThreadRole.
    std::array<uint64_t, kThreadCount> allocationsAfterWarmup() const;

  private:
    struct MapSlot {
        algo::FrameResult result;
        MapHeader header;
        int64_t perceptionDoneMonoNs = 0;
        int64_t captureNs = 0;    // exposure end -> queued for perception
        int64_t queueWaitNs = 0;  // queued -> taken by the perception thread
    };

    Engine(const EngineConfig& config, std::unique_ptr<drivers::FrameSource> source,
           std::unique_ptr<algo::Pipeline> pipeline, std::unique_ptr<MapSink> sink);

    void captureLoop();
    void perceptionLoop();
    void publishLoop();
    void enterThread(ThreadRole role);
    void processFrame(uint32_t frameSlot, int64_t takenMonoNs);
    void publishSlot(uint32_t mapSlot);
    MissEvent recordMiss(const MapSlot& slot, const StageTimes& partNs);
    static StageTimes partsOf(const MapSlot& slot, int64_t doneNs);
    void adoptPendingPipeline();
    void beat(ThreadRole role) {
        heartbeats_[static_cast<size_t>(role)].fetch_add(1, std::memory_order_relaxed);
    }

    EngineConfig config_;
    std::unique_ptr<drivers::FrameSource> source_;
    std::unique_ptr<algo::Pipeline> pipeline_;
    std::unique_ptr<MapSink> sink_;

    std::vector<drivers::StereoFrame> frames_;
    // When each frame slot was queued for perception (capture thread writes
    // before the ring push, perception reads after the pop).
    std::vector<int64_t> frameQueuedMonoNs_;
    drivers::StereoFrame dropFrame_;  // scratch target for frames we must drop
    std::vector<MapSlot> maps_;
    std::array<Health, 3> healthSlots_{};

    SpscRing<uint32_t> freeFrames_;   // perception -> capture
    SpscRing<uint32_t> readyFrames_;  // capture -> perception
    SpscRing<uint32_t> freeMaps_;     // publish -> perception
    SpscRing<uint32_t> readyMaps_;    // perception -> publish
    SpscRing<uint32_t> freeHealth_;   // publish -> supervisor
    SpscRing<uint32_t> readyHealth_;  // supervisor -> publish
    WakeSignal frameReady_;
    WakeSignal frameFreed_;
    WakeSignal mapReady_;
    WakeSignal mapFreed_;

    std::array<StageLatency, kStageCount> histograms_;
    std::vector<MissEventSlot> missEvents_;
    std::atomic<uint64_t> missEventCount_{0};
    EngineCounters counters_;

    std::array<std::atomic<uint64_t>, kThreadCount> heartbeats_{};
    std::array<std::atomic<uint64_t>, kThreadCount> allocsAfterWarmup_{};
    std::atomic<algo::Pipeline*> pendingPipeline_{nullptr};
    std::atomic<algo::Pipeline*> retiredPipeline_{nullptr};
    std::atomic<int64_t> testStallFrame_{-1};
    std::atomic<int64_t> testStallNs_{0};

    std::thread capture_;
    std::thread perception_;
    std::thread publish_;
    std::atomic<bool> stopCapture_{false};
    std::atomic<bool> captureDone_{false};
    std::atomic<bool> perceptionDone_{false};
    std::atomic<bool> finished_{false};
    std::vector<std::string> startWarnings_;
    std::array<std::string, kThreadCount> threadWarnings_;  // written before threadsEntered_
    std::atomic<int> threadsEntered_{0};
    WakeSignal threadsEnteredSignal_;
    static constexpr uint32_t kNoMapSlot = UINT32_MAX;
    uint32_t heldMapSlot_ = kNoMapSlot;  // perception thread only
};

}  // namespace canopy::service
