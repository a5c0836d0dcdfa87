// The frame path: see engine.h for pools, rings and the drop policy.
#include "canopy/service/engine.h"

#include <algorithm>
#include <cstring>
#include <limits>

#include "canopy/common/clock.h"
#include "canopy/service/alloc_probe.h"

namespace canopy::service {

namespace {
// Frames each thread handles before its allocation baseline is taken: the
// first frames size OpenCV's internal buffers and Cyclone's pools.
constexpr uint64_t kWarmupFrames = 10;
constexpr size_t kHealthSlots = 3;
// Stack each real-time thread touches at start so later use never faults.
constexpr size_t kPrefaultStackBytes = size_t{256} * 1024;

void prefaultStack() {
    constexpr size_t kPageBytes = 4096;
    volatile unsigned char stack[kPrefaultStackBytes];
    for (size_t i = 0; i < kPrefaultStackBytes; i += kPageBytes) stack[i] = 0;
    (void)stack[0];
}

// Tracks one thread's allocations after its warm-up.
class WarmupTracker {
  public:
    void onFrame(std::atomic<uint64_t>& out) {
        ++frames_;
        if (frames_ == kWarmupFrames) baseline_ = threadAllocations();
        if (frames_ >= kWarmupFrames) {
            out.store(threadAllocations() - baseline_, std::memory_order_relaxed);
        }
    }

  private:
    uint64_t frames_ = 0;
    uint64_t baseline_ = 0;
};
}  // namespace

Stage blamedPart(const StageTimes& partNs, int64_t deadlineNs) {
    Stage worst = Stage::kCapture;
    double worstOverNs = -std::numeric_limits<double>::infinity();
    for (const StageInfo& part : kStages) {
        if (part.kind == StageKind::kWhole) continue;
        const size_t p = stageIndex(part.stage);
        const double shareNs = kDeadlineShare[p] * static_cast<double>(deadlineNs);
        const double overNs = static_cast<double>(partNs[p]) - shareNs;
        if (overNs > worstOverNs) {
            worstOverNs = overNs;
            worst = part.stage;
        }
    }
    return worst;
}

Result<std::unique_ptr<Engine>> Engine::create(const EngineConfig& config,
                                               std::unique_ptr<drivers::FrameSource> source,
                                               std::unique_ptr<algo::Pipeline> pipeline,
                                               std::unique_ptr<MapSink> sink) {
    if (!source || !pipeline || !sink) return Error{"engine: source, pipeline and sink required"};
    if (config.poolFrames < 2 || config.poolResults < 2) {
        return Error{"engine: pool_frames and pool_results must be >= 2"};
    }
    const auto& g = source->geometry();
    const auto& cam = pipeline->config().camera;
    if (g.widthPx != cam.widthPx || g.heightPx != cam.heightPx) {
        return Error{"engine: source delivers " + std::to_string(g.widthPx) + "x" +
                     std::to_string(g.heightPx) + " but the pipeline is configured for " +
                     std::to_string(cam.widthPx) + "x" + std::to_string(cam.heightPx)};
    }
    return std::unique_ptr<Engine>(
        new Engine(config, std::move(source), std::move(pipeline), std::move(sink)));
}

Engine::Engine(const EngineConfig& config, std::unique_ptr<drivers::FrameSource> source,
               std::unique_ptr<algo::Pipeline> pipeline, std::unique_ptr<MapSink> sink)
    : config_(config),
      source_(std::move(source)),
      pipeline_(std::move(pipeline)),
      sink_(std::move(sink)),
      frames_(static_cast<size_t>(config.poolFrames)),
      frameQueuedMonoNs_(static_cast<size_t>(config.poolFrames), 0),
      maps_(static_cast<size_t>(config.poolResults)),
      freeFrames_(static_cast<size_t>(config.poolFrames)),
      readyFrames_(static_cast<size_t>(config.poolFrames)),
      freeMaps_(static_cast<size_t>(config.poolResults)),
      readyMaps_(static_cast<size_t>(config.poolResults)),
      freeHealth_(kHealthSlots),
      readyHealth_(kHealthSlots),
      missEvents_(static_cast<size_t>(std::max(1, config.maxMissEvents))) {
    const auto& g = source_->geometry();
    for (uint32_t i = 0; i < frames_.size(); ++i) {
        frames_[i].allocate(g.widthPx, g.heightPx);
        (void)freeFrames_.tryPush(i);
    }
    dropFrame_.allocate(g.widthPx, g.heightPx);
    for (uint32_t i = 0; i < maps_.size(); ++i) {
        pipeline_->prepareResult(maps_[i].result);
        (void)freeMaps_.tryPush(i);
    }
    for (uint32_t i = 0; i < kHealthSlots; ++i) (void)freeHealth_.tryPush(i);
    testStallFrame_.store(config.testStallFrame);
    testStallNs_.store(config.testStallNs);
}

Engine::~Engine() {
    stopAndDrain();
    delete pendingPipeline_.exchange(nullptr);
    delete retiredPipeline_.exchange(nullptr);
}

Status Engine::start() {
    if (capture_.joinable()) return Error{"engine: already started"};
    if (Status s = source_->start(); !s) return s;
    capture_ = std::thread([this] { captureLoop(); });
    perception_ = std::thread([this] { perceptionLoop(); });
    publish_ = std::thread([this] { publishLoop(); });
    constexpr int kFramePathThreads = 3;
    constexpr int64_t kEnterTimeoutNs = 5 * kNsPerS;
    const int64_t giveUp = monotonicNs() + kEnterTimeoutNs;
    for (;;) {
        const uint32_t seen = threadsEnteredSignal_.generation();
        if (threadsEntered_.load(std::memory_order_acquire) >= kFramePathThreads) break;
        const int64_t left = giveUp - monotonicNs();
        if (left <= 0) return Error{"engine: frame-path threads did not start within 5 s"};
        threadsEnteredSignal_.waitFor(seen, left);
    }
    for (const auto& w : threadWarnings_) {
        if (!w.empty()) startWarnings_.push_back(w);
    }
    return {};
}

void Engine::stopAndDrain() {
    stopCapture_.store(true, std::memory_order_release);
    if (capture_.joinable()) capture_.join();
    frameReady_.notify();
    if (perception_.joinable()) perception_.join();
    mapReady_.notify();
    if (publish_.joinable()) publish_.join();
    source_->stop();
}

// Each frame-path thread applies its table entry, pre-faults its stack and
// reports in; start() waits for all three before returning.
void Engine::enterThread(ThreadRole role) {
    const auto i = static_cast<size_t>(role);
    threadWarnings_[i] = applyToCurrentThread(config_.threads[i]);
    prefaultStack();
    threadsEntered_.fetch_add(1, std::memory_order_acq_rel);
    threadsEnteredSignal_.notify();
}

// ---- capture thread --------------------------------------------------------

void Engine::captureLoop() {
    enterThread(ThreadRole::kCapture);
    WarmupTracker warmup;
    auto& allocs = allocsAfterWarmup_[static_cast<size_t>(ThreadRole::kCapture)];
    // A slot taken from the free ring but not filled (timeout, fault) is kept
    // for the next read: only perception pushes into freeFrames_ (SPSC).
    constexpr uint32_t kNoSlot = UINT32_MAX;
    uint32_t slot = kNoSlot;
    while (!stopCapture_.load(std::memory_order_acquire)) {
        beat(ThreadRole::kCapture);
        if (slot == kNoSlot) slot = freeFrames_.tryPop().value_or(kNoSlot);
        while (slot == kNoSlot && config_.waitForSlots &&
               !stopCapture_.load(std::memory_order_acquire)) {
            const uint32_t seen = frameFreed_.generation();
            slot = freeFrames_.tryPop().value_or(kNoSlot);
            if (slot == kNoSlot) frameFreed_.waitFor(seen, config_.idleWaitNs);
            beat(ThreadRole::kCapture);
        }
        if (slot == kNoSlot && config_.waitForSlots) break;  // stopping
        drivers::StereoFrame& target = slot != kNoSlot ? frames_[slot] : dropFrame_;
        const FrameStatus status = source_->read(target, config_.readTimeoutNs);
        if (status == FrameStatus::kEndOfStream) {
            counters_.endOfStream.fetch_add(1, std::memory_order_relaxed);
            if (config_.exitAtEnd) break;
            // Replay without loop: idle until stopped, still beating.
            const uint32_t seen = frameFreed_.generation();
            frameFreed_.waitFor(seen, config_.idleWaitNs);
            continue;
        }
        if (status != FrameStatus::kOk) continue;  // timeout/fault: counted by the source
        counters_.captured.fetch_add(1, std::memory_order_relaxed);
        if (slot == kNoSlot) {
            counters_.dropsNoFrameSlot.fetch_add(1, std::memory_order_relaxed);
            continue;
        }
        const int64_t queuedNs = monotonicNs();
        frameQueuedMonoNs_[slot] = queuedNs;
        histograms_[stageIndex(Stage::kCapture)].record(queuedNs - target.captureMonoNs);
        (void)readyFrames_.tryPush(slot);
        slot = kNoSlot;
        frameReady_.notify();
        warmup.onFrame(allocs);
    }
    captureDone_.store(true, std::memory_order_release);
    frameReady_.notify();
}

// ---- perception thread -----------------------------------------------------

void Engine::adoptPendingPipeline() {
    algo::Pipeline* next = pendingPipeline_.exchange(nullptr, std::memory_order_acq_rel);
    if (!next) return;
    algo::Pipeline* old = pipeline_.release();
    pipeline_.reset(next);
    // The supervisor frees it (freeing may take a lock inside malloc).
    delete retiredPipeline_.exchange(old, std::memory_order_acq_rel);
}

void Engine::processFrame(uint32_t frameSlot, int64_t takenMonoNs) {
    drivers::StereoFrame& frame = frames_[frameSlot];
    // A map slot not filled (bad input) stays held for the next frame: only
    // the publish thread pushes into freeMaps_ (SPSC).
    uint32_t& mapSlot = heldMapSlot_;
    if (mapSlot == kNoMapSlot) mapSlot = freeMaps_.tryPop().value_or(kNoMapSlot);
    while (mapSlot == kNoMapSlot && config_.waitForSlots) {
        const uint32_t seen = mapFreed_.generation();
        mapSlot = freeMaps_.tryPop().value_or(kNoMapSlot);
        if (mapSlot == kNoMapSlot) mapFreed_.waitFor(seen, config_.idleWaitNs);
        beat(ThreadRole::kPerception);
    }
    if (mapSlot == kNoMapSlot) {
        counters_.dropsNoMapSlot.fetch_add(1, std::memory_order_relaxed);
        return;
    }
    MapSlot& out = maps_[mapSlot];
    int64_t stallFrame = testStallFrame_.load(std::memory_order_relaxed);
    // Test-only: a stage that stops making progress (watchdog tests). It fires
    // once, on the first frame processed at or after `stall_frame`: on a
    // loaded machine that exact frame may have been dropped before perception.
    int64_t stalledNs = 0;
    if (stallFrame >= 0 && frame.sequence >= static_cast<uint64_t>(stallFrame) &&
        testStallFrame_.compare_exchange_strong(stallFrame, -1, std::memory_order_relaxed)) {
        const int64_t from = monotonicNs();
        const int64_t until = from + testStallNs_.load(std::memory_order_relaxed);
        while (monotonicNs() < until) {
        }
        stalledNs = monotonicNs() - from;
    }
    const FrameStatus status = pipeline_->process(frame.left, frame.right, out.result);
    if (status != FrameStatus::kOk) {
        counters_.badFrames.fetch_add(1, std::memory_order_relaxed);
        return;
    }
    // The test stall stands for a first perception stage that stopped
    // making progress: its time is that stage's.
    out.result.stageNs[stageIndex(Stage::kRectify)] += stalledNs;
    out.captureNs = frameQueuedMonoNs_[frameSlot] - frame.captureMonoNs;
    out.queueWaitNs = takenMonoNs - frameQueuedMonoNs_[frameSlot];
    histograms_[stageIndex(Stage::kQueueWait)].record(out.queueWaitNs);
    for (const Stage stage : algo::kPipelineStages) {
        histograms_[stageIndex(stage)].record(out.result.stageNs[stageIndex(stage)]);
    }
    out.header.sequence = frame.sequence;
    out.header.captureMonoNs = frame.captureMonoNs;
    out.header.captureRealtimeNs = frame.captureRealtimeNs;
    out.perceptionDoneMonoNs = monotonicNs();
    counters_.processed.fetch_add(1, std::memory_order_relaxed);
    (void)readyMaps_.tryPush(mapSlot);
    mapSlot = kNoMapSlot;
    mapReady_.notify();
}

void Engine::perceptionLoop() {
    enterThread(ThreadRole::kPerception);
    WarmupTracker warmup;
    auto& allocs = allocsAfterWarmup_[static_cast<size_t>(ThreadRole::kPerception)];
    for (;;) {
        beat(ThreadRole::kPerception);
        const uint32_t seen = frameReady_.generation();
        auto slot = readyFrames_.tryPop();
        if (!slot) {
            if (captureDone_.load(std::memory_order_acquire) && readyFrames_.empty()) break;
            frameReady_.waitFor(seen, config_.idleWaitNs);
            continue;
        }
        if (!config_.waitForSlots) {
            // Real time: a queued older frame is stale once a newer one is
            // waiting; process the newest so latency stays one frame deep.
            while (const auto newer = readyFrames_.tryPop()) {
                (void)freeFrames_.tryPush(*slot);
                counters_.dropsStale.fetch_add(1, std::memory_order_relaxed);
                slot = newer;
            }
            frameFreed_.notify();
        }
        adoptPendingPipeline();
        processFrame(*slot, monotonicNs());
        (void)freeFrames_.tryPush(*slot);
        frameFreed_.notify();
        warmup.onFrame(allocs);
    }
    perceptionDone_.store(true, std::memory_order_release);
    mapReady_.notify();
}

// ---- publish thread --------------------------------------------------------

MissEvent Engine::recordMiss(const MapSlot& slot, const StageTimes& partNs) {
    counters_.deadlineMisses.fetch_add(1, std::memory_order_relaxed);
    MissEvent m;
    m.frameSequence = slot.header.sequence;
    m.captureMonoNs = slot.header.captureMonoNs;
    m.endToEndNs = partNs[stageIndex(Stage::kEndToEnd)];
    m.deadlineNs = config_.deadlineNs;
    m.latenessNs = m.endToEndNs - config_.deadlineNs;
    m.worstStage = blamedPart(partNs, config_.deadlineNs);
    m.worstStageNs = partNs[stageIndex(m.worstStage)];
    m.partNs = partNs;
    const uint64_t n = missEventCount_.fetch_add(1, std::memory_order_relaxed);
    MissEventSlot& e = missEvents_[n % missEvents_.size()];
    e.frameSequence.store(m.frameSequence, std::memory_order_relaxed);
    e.captureMonoNs.store(m.captureMonoNs, std::memory_order_relaxed);
    e.endToEndNs.store(m.endToEndNs, std::memory_order_relaxed);
    e.latenessNs.store(m.latenessNs, std::memory_order_relaxed);
    e.worstStage.store(static_cast<uint8_t>(m.worstStage), std::memory_order_relaxed);
    e.worstStageNs.store(m.worstStageNs, std::memory_order_relaxed);
    for (size_t p = 0; p < partNs.size(); ++p)
        e.partNs[p].store(partNs[p], std::memory_order_relaxed);
    return m;
}

// This frame's time in each part of the frame path, end to end last.
StageTimes Engine::partsOf(const MapSlot& slot, int64_t doneNs) {
    StageTimes parts{};
    parts[stageIndex(Stage::kCapture)] = slot.captureNs;
    parts[stageIndex(Stage::kQueueWait)] = slot.queueWaitNs;
    for (const Stage stage : algo::kPipelineStages) {
        parts[stageIndex(stage)] = slot.result.stageNs[stageIndex(stage)];
    }
    parts[stageIndex(Stage::kPublishWait)] =
        slot.header.publishStartMonoNs - slot.perceptionDoneMonoNs;
    parts[stageIndex(Stage::kPublish)] = doneNs - slot.header.publishStartMonoNs;
    parts[stageIndex(Stage::kEndToEnd)] = doneNs - slot.header.captureMonoNs;
    return parts;
}

void Engine::publishSlot(uint32_t mapSlot) {
    MapSlot& slot = maps_[mapSlot];
    slot.header.publishStartMonoNs = monotonicNs();
    const bool ok = sink_->publishMap(slot.header, slot.result);
    const int64_t doneNs = monotonicNs();
    const StageTimes parts = partsOf(slot, doneNs);
    for (const Stage part : {Stage::kPublishWait, Stage::kPublish, Stage::kEndToEnd}) {
        histograms_[stageIndex(part)].record(parts[stageIndex(part)]);
    }
    const int64_t endToEndNs = parts[stageIndex(Stage::kEndToEnd)];
    if (ok) {
        counters_.published.fetch_add(1, std::memory_order_relaxed);
    } else {
        counters_.publishFailures.fetch_add(1, std::memory_order_relaxed);
    }
    if (endToEndNs > config_.deadlineNs) {
        (void)sink_->publishDeadlineMiss(recordMiss(slot, parts), slot.header);
    }
}

void Engine::publishLoop() {
    enterThread(ThreadRole::kPublish);
    WarmupTracker warmup;
    auto& allocs = allocsAfterWarmup_[static_cast<size_t>(ThreadRole::kPublish)];
    for (;;) {
        beat(ThreadRole::kPublish);
        if (const auto h = readyHealth_.tryPop()) {
            if (sink_->publishHealth(healthSlots_[*h])) {
                counters_.healthPublished.fetch_add(1, std::memory_order_relaxed);
            }
            (void)freeHealth_.tryPush(*h);
        }
        const uint32_t seen = mapReady_.generation();
        const auto slot = readyMaps_.tryPop();
        if (!slot) {
            if (perceptionDone_.load(std::memory_order_acquire) && readyMaps_.empty()) break;
            mapReady_.waitFor(seen, config_.idleWaitNs);
            continue;
        }
        publishSlot(*slot);
        (void)freeMaps_.tryPush(*slot);
        mapFreed_.notify();
        warmup.onFrame(allocs);
    }
    if (config_.exitAtEnd && counters_.endOfStream.load() > 0) {
        finished_.store(true, std::memory_order_release);
    }
}

// ---- supervisor-side -------------------------------------------------------

void Engine::replacePipeline(std::unique_ptr<algo::Pipeline> next) {
    delete pendingPipeline_.exchange(next.release(), std::memory_order_acq_rel);
}

void Engine::collectRetired() {
    delete retiredPipeline_.exchange(nullptr);
}

void Engine::setTestStall(int64_t frame, int64_t stallNs) {
    testStallNs_.store(stallNs, std::memory_order_relaxed);
    testStallFrame_.store(frame, std::memory_order_relaxed);
}

bool Engine::submitHealth(const Health& health) {
    const auto slot = freeHealth_.tryPop();
    if (!slot) return false;
    healthSlots_[*slot] = health;
    (void)readyHealth_.tryPush(*slot);
    mapReady_.notify();  // wakes the publish thread
    return true;
}

std::array<uint64_t, kThreadCount> Engine::heartbeats() const {
    std::array<uint64_t, kThreadCount> out{};
    for (size_t i = 0; i < out.size(); ++i) out[i] = heartbeats_[i].load(std::memory_order_relaxed);
    return out;
}

std::array<uint64_t, kThreadCount> Engine::allocationsAfterWarmup() const {
    std::array<uint64_t, kThreadCount> out{};
    for (size_t i = 0; i < out.size(); ++i) {
        out[i] = allocsAfterWarmup_[i].load(std::memory_order_relaxed);
    }
    return out;
}

void Engine::fillSnapshot(Health& out) const {
    out.framesCaptured = counters_.captured.load();
    out.framesProcessed = counters_.processed.load();
    out.framesPublished = counters_.published.load();
    out.dropsNoFrameSlot = counters_.dropsNoFrameSlot.load();
    out.dropsNoMapSlot = counters_.dropsNoMapSlot.load();
    out.dropsStale = counters_.dropsStale.load();
    out.deadlineMisses = counters_.deadlineMisses.load();
    out.publishFailures = counters_.publishFailures.load();
    const auto& sc = source_->counters();
    out.sourceFaults = sc.faults.load();
    out.sourceTimeouts = sc.timeouts.load();
    out.sourceSkipped = sc.skipped.load();
    out.cameraGainDb = source_->gainDbNow();
    out.cameraShutterMs = source_->shutterMsNow();
    for (size_t s = 0; s < histograms_.size(); ++s)
        out.stages[s] = histograms_[s].total().summary();
    out.sourceState = source_->state();
}

void Engine::closeHealthPeriod(std::array<LatencySummary, kStageCount>& out) {
    for (size_t s = 0; s < histograms_.size(); ++s) out[s] = histograms_[s].closePeriod();
}

std::vector<MissEvent> Engine::missEvents() const {
    const uint64_t total = missEventCount_.load();
    const uint64_t kept = std::min<uint64_t>(total, missEvents_.size());
    std::vector<MissEvent> out;
    out.reserve(kept);
    for (uint64_t i = total - kept; i < total; ++i) {
        const MissEventSlot& e = missEvents_[i % missEvents_.size()];
        MissEvent m;
        m.frameSequence = e.frameSequence.load();
        m.captureMonoNs = e.captureMonoNs.load();
        m.endToEndNs = e.endToEndNs.load();
        m.latenessNs = e.latenessNs.load();
        m.worstStage = static_cast<Stage>(e.worstStage.load());
        m.worstStageNs = e.worstStageNs.load();
        m.deadlineNs = config_.deadlineNs;
        for (size_t p = 0; p < m.partNs.size(); ++p) m.partNs[p] = e.partNs[p].load();
        out.push_back(m);
    }
    return out;
}

}  // namespace canopy::service
