// Engine threading in-process: real replay source and real pipeline, with
// a recording MapSink standing in for DDS (the DDS path is covered by the
// integration tests). Runs under TSan in CI.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <condition_variable>
#include <mutex>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "canopy/common/clock.h"
#include "canopy/drivers/replay_source.h"
#include "canopy/service/engine.h"
#include "canopy/service/pipeline_factory.h"
#include "process_harness.h"

namespace canopy::service {
namespace {

constexpr int64_t kWaitNs = 60 * kNsPerS;

// Records published sequence numbers; can be told to block (a stalled
// DDS writer) until released.
class RecordingSink final : public MapSink {
  public:
    bool publishMap(const MapHeader& header, const algo::FrameResult& /*result*/) override {
        std::unique_lock lock(mutex_);
        blockedCalls_ += blocked_ ? 1 : 0;
        changed_.notify_all();
        changed_.wait(lock, [this] { return !blocked_; });
        sequences_.push_back(header.sequence);
        publishedAtNs_.push_back(monotonicNs());
        changed_.notify_all();
        return true;
    }
    bool publishHealth(const Health& /*health*/) override {
        std::lock_guard lock(mutex_);
        ++health_;
        changed_.notify_all();
        return true;
    }
    bool publishDeadlineMiss(const MissEvent& /*miss*/, const MapHeader& /*header*/) override {
        std::lock_guard lock(mutex_);
        ++misses_;
        return true;
    }
    void setBlocked(bool blocked) {
        std::lock_guard lock(mutex_);
        blocked_ = blocked;
        changed_.notify_all();
    }
    // Waits (bounded) until pred() holds under the lock.
    template <typename Pred>
    bool waitUntil(Pred pred) {
        std::unique_lock lock(mutex_);
        return changed_.wait_for(lock, std::chrono::nanoseconds(kWaitNs),
                                 [&] { return pred(*this); });
    }
    std::vector<uint64_t> sequences() {
        std::lock_guard lock(mutex_);
        return sequences_;
    }
    std::vector<int64_t> publishedAtNs() {
        std::lock_guard lock(mutex_);
        return publishedAtNs_;
    }
    size_t published() const { return sequences_.size(); }  // call under waitUntil
    int blockedCalls() const { return blockedCalls_; }
    int health() const { return health_; }

  private:
    std::mutex mutex_;
    std::condition_variable changed_;
    bool blocked_ = false;
    int blockedCalls_ = 0;
    int health_ = 0;
    int misses_ = 0;
    std::vector<uint64_t> sequences_;
    std::vector<int64_t> publishedAtNs_;
};

std::string sequenceDir() {
    return test::testSequence();
}

struct Rig {
    std::unique_ptr<Engine> engine;
    RecordingSink* sink = nullptr;
};

Rig makeRig(drivers::ReplayPacing pacing, int64_t maxFrames, bool exitAtEnd) {
    drivers::ReplayConfig rc;
    rc.sequenceDir = sequenceDir();
    rc.pacing = pacing;
    rc.maxFrames = maxFrames;
    auto source = drivers::ReplaySource::create(rc);
    EXPECT_TRUE(source.ok()) << (source.ok() ? "" : source.error().message);
    ServiceConfig sc;
    auto pc = makePipelineConfig(sc, (*source)->geometry());
    EXPECT_TRUE(pc.ok());
    auto pipeline = algo::Pipeline::create(pc.value());
    EXPECT_TRUE(pipeline.ok()) << (pipeline.ok() ? "" : pipeline.error().message);
    auto sink = std::make_unique<RecordingSink>();
    Rig rig;
    rig.sink = sink.get();
    EngineConfig ec;
    ec.waitForSlots = pacing == drivers::ReplayPacing::kAsFastAsConsumed;
    ec.exitAtEnd = exitAtEnd;
    for (auto& t : ec.threads) t.policy = SchedPolicy::kOther, t.cpu = -1;
    auto engine =
        Engine::create(ec, std::move(source.value()), std::move(pipeline.value()), std::move(sink));
    EXPECT_TRUE(engine.ok());
    rig.engine = std::move(engine.value());
    return rig;
}

void waitUntilFinished(Engine& engine) {
    const int64_t until = monotonicNs() + kWaitNs;
    while (!engine.finished() && monotonicNs() < until) {
        WakeSignal idle;
        idle.waitFor(idle.generation(), kNsPerMs);
    }
}

TEST(Engine, FastPacingPublishesEveryFrameInOrderAndFinishes) {
    constexpr int kFrames = 30;
    Rig sut = makeRig(drivers::ReplayPacing::kAsFastAsConsumed, kFrames, true);
    ASSERT_TRUE(sut.engine->start().ok());
    ASSERT_TRUE(sut.sink->waitUntil([](RecordingSink& s) { return s.published() >= kFrames; }));
    waitUntilFinished(*sut.engine);
    EXPECT_TRUE(sut.engine->finished());
    sut.engine->stopAndDrain();
    std::vector<uint64_t> expected(kFrames);
    for (int i = 0; i < kFrames; ++i) expected[static_cast<size_t>(i)] = static_cast<uint64_t>(i);
    EXPECT_EQ(sut.sink->sequences(), expected);
    const auto& c = sut.engine->counters();
    EXPECT_EQ(c.dropsNoFrameSlot.load() + c.dropsNoMapSlot.load() + c.dropsStale.load(), 0u);
    EXPECT_EQ(sut.engine->histogram(Stage::kEndToEnd).count(), static_cast<uint64_t>(kFrames));
}

TEST(Engine, TestStallArmedForAPassedFrameFiresOnceOnTheNextOne) {
    // The soak and the watchdog test arm a stall for a frame number; on a
    // loaded machine that very frame can be dropped before perception, so the
    // stall must hit the first frame processed at or after it, and only once.
    constexpr int kFrames = 30;
    // Under TSan on a slow machine a frame alone can take about 2 s: the
    // stall is told from the frames by adding kStallNs to their usual gap.
    constexpr int64_t kStallNs = 4 * kNsPerS;
    Rig sut = makeRig(drivers::ReplayPacing::kAsFastAsConsumed, kFrames, true);
    ASSERT_TRUE(sut.engine->start().ok());
    ASSERT_TRUE(sut.sink->waitUntil([](RecordingSink& s) { return s.published() >= 5; }));
    sut.engine->setTestStall(0, kStallNs);  // frame 0 is long gone
    waitUntilFinished(*sut.engine);
    ASSERT_TRUE(sut.engine->finished());
    sut.engine->stopAndDrain();
    const auto times = sut.sink->publishedAtNs();
    ASSERT_EQ(times.size(), static_cast<size_t>(kFrames));
    std::vector<int64_t> gaps;
    for (size_t i = 1; i < times.size(); ++i) gaps.push_back(times[i] - times[i - 1]);
    std::vector<int64_t> sorted = gaps;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const int64_t stalledGap = sorted[sorted.size() / 2] + kStallNs / 2;
    const auto stalls =
        std::count_if(gaps.begin(), gaps.end(), [&](int64_t gap) { return gap >= stalledGap; });
    EXPECT_EQ(stalls, 1);
}

TEST(Engine, HealthPeriodStatisticsShowAStallInItsOwnPeriodAndNotLater) {
    // The Health topic's stages cover one period (Engine::closeHealthPeriod,
    // as the supervisor calls it); the deadline report's histograms keep
    // everything. The test stall lands in the rectify stage.
    constexpr int kFrames = 40;
    // Far above a frame's rectify time, even under TSan (see above).
    constexpr int64_t kStallNs = 3 * kNsPerS;
    constexpr int kCleanPeriodsAfter = 2;
    const size_t rectify = stageIndex(Stage::kRectify);
    Rig sut = makeRig(drivers::ReplayPacing::kAsFastAsConsumed, kFrames, true);
    ASSERT_TRUE(sut.engine->start().ok());
    ASSERT_TRUE(sut.sink->waitUntil([](RecordingSink& s) { return s.published() >= 5; }));
    std::array<LatencySummary, kStageCount> period{};
    sut.engine->closeHealthPeriod(period);  // before the stall
    sut.engine->setTestStall(0, kStallNs);
    int stalledPeriods = 0;
    int cleanPeriodsAfter = 0;
    const int64_t until = monotonicNs() + kWaitNs;
    while (cleanPeriodsAfter < kCleanPeriodsAfter && !sut.engine->finished() &&
           monotonicNs() < until) {
        WakeSignal idle;
        idle.waitFor(idle.generation(), 20 * kNsPerMs);
        sut.engine->closeHealthPeriod(period);
        if (period[rectify].maxNs >= kStallNs) {
            ++stalledPeriods;
        } else if (stalledPeriods > 0 && period[rectify].count > 0) {
            ++cleanPeriodsAfter;
        }
    }
    sut.engine->stopAndDrain();
    EXPECT_EQ(stalledPeriods, 1);
    EXPECT_EQ(cleanPeriodsAfter, kCleanPeriodsAfter);
    EXPECT_GE(sut.engine->histogram(Stage::kRectify).maxNs(), kStallNs);  // the report's
}

TEST(Engine, StalledPublisherMakesPerceptionDropNotWaitAndCaptureGoesOn) {
    Rig sut = makeRig(drivers::ReplayPacing::kRealTime, 0, false);
    sut.sink->setBlocked(true);
    ASSERT_TRUE(sut.engine->start().ok());
    // The publish thread is stuck in its first write; perception fills the
    // remaining map slots, then must drop frames instead of waiting.
    ASSERT_TRUE(sut.sink->waitUntil([](RecordingSink& s) { return s.blockedCalls() > 0; }));
    const auto& c = sut.engine->counters();
    const int64_t until = monotonicNs() + kWaitNs;
    while (c.dropsNoMapSlot.load() < 3 && monotonicNs() < until) {
        WakeSignal idle;
        idle.waitFor(idle.generation(), 10 * kNsPerMs);
    }
    EXPECT_GE(c.dropsNoMapSlot.load(), 3u);
    const uint64_t capturedWhileStalled = c.captured.load();
    EXPECT_GT(capturedWhileStalled, 3u);
    const auto beats = sut.engine->heartbeats();
    EXPECT_GT(beats[static_cast<size_t>(ThreadRole::kPerception)], 0u);
    sut.sink->setBlocked(false);
    ASSERT_TRUE(sut.sink->waitUntil([](RecordingSink& s) { return s.published() >= 5; }));
    sut.engine->stopAndDrain();
    const auto seqs = sut.sink->sequences();
    EXPECT_TRUE(std::is_sorted(seqs.begin(), seqs.end()));
}

TEST(Engine, HealthSubmittedByTheSupervisorIsPublished) {
    Rig sut = makeRig(drivers::ReplayPacing::kRealTime, 0, false);
    ASSERT_TRUE(sut.engine->start().ok());
    Health snap;
    sut.engine->fillSnapshot(snap);
    ASSERT_TRUE(sut.engine->submitHealth(snap));
    EXPECT_TRUE(sut.sink->waitUntil([](RecordingSink& s) { return s.health() >= 1; }));
    sut.engine->stopAndDrain();
}

TEST(Engine, CreateRejectsMismatchedPipelineSize) {
    drivers::ReplayConfig rc;
    rc.sequenceDir = sequenceDir();
    auto source = drivers::ReplaySource::create(rc);
    ASSERT_TRUE(source.ok());
    algo::PipelineConfig pc;
    pc.camera.widthPx = 640;
    pc.camera.heightPx = 480;
    auto pipeline = algo::Pipeline::create(pc);
    ASSERT_TRUE(pipeline.ok());
    auto sut = Engine::create({}, std::move(source.value()), std::move(pipeline.value()),
                              std::make_unique<RecordingSink>());
    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find("configured for 640x480"), std::string::npos);
}

}  // namespace
}  // namespace canopy::service
