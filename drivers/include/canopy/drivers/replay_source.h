// Replay of a recorded `terrain-sequence/1` folder as a frame source.
//
// A decoder thread (the replay's stand-in for the camera's DMA engine) reads
// PNGs ahead into a small ring of preallocated decoded slots; file I/O and
// PNG decoding, which allocate, therefore stay off the capture thread. The
// capture thread's read() only waits, paces and copies into the daemon slot.
//
// A missing, corrupt or mis-sized file is logged by the decoder thread with
// its path, counted as a source fault and skipped; replay goes on.
#pragma once

#include <atomic>
#include <filesystem>
#include <memory>
#include <thread>
#include <vector>

#include "canopy/common/spsc_ring.h"
#include "canopy/common/wake_signal.h"
#include "canopy/drivers/frame_source.h"
#include "canopy/drivers/sequence.h"

namespace canopy::drivers {

enum class ReplayPacing {
    kRealTime,          // deliver at the sequence fps; a late pipeline loses frames
    kAsFastAsConsumed,  // deliver as soon as the consumer asks: every frame is processed
};

struct ReplayConfig {
    std::filesystem::path sequenceDir;
    ReplayPacing pacing = ReplayPacing::kRealTime;
    bool loop = true;         // restart at frame 0 after the last frame
    int64_t maxFrames = 0;    // > 0: end of stream after this many frames (bounded runs)
    int prefetchFrames = 4;   // decoded slots ahead of the capture thread
    int expectedWidthPx = 0;  // 0: take the sequence's size
    int expectedHeightPx = 0;
};

// The geometry a sequence's sequence.yaml describes (also used offline by
// canopy-replay, which reads frames without a source).
SourceGeometry geometryFromSequence(const SequenceInfo& info);

class ReplaySource final : public FrameSource {
  public:
    // Reads and validates sequence.yaml and timestamps.txt; errors name the file.
    static Result<std::unique_ptr<ReplaySource>> create(const ReplayConfig& config);
    ~ReplaySource() override;

    const SourceGeometry& geometry() const override { return geometry_; }
    Status start() override;
    FrameStatus read(StereoFrame& out, int64_t timeoutNs) override;
    void stop() override;
    SourceState state() const override { return state_.load(std::memory_order_acquire); }
    const SourceCounters& counters() const override { return counters_; }
    const char* kind() const override { return "replay"; }

    const SequenceInfo& sequenceInfo() const { return info_; }

  private:
    struct Decoded {
        cv::Mat left;
        cv::Mat right;
        int64_t frameIndex = -1;
    };

    ReplaySource(ReplayConfig config, SequenceInfo info, int64_t periodNs);
    void decoderLoop();
    bool decodeInto(int64_t frameIndex, Decoded& slot);
    void paceUntil(int64_t deadlineMonoNs);

    ReplayConfig config_;
    SequenceInfo info_;
    SourceGeometry geometry_;
    int64_t periodNs_ = 0;  // > 0: checked by create()

    std::vector<Decoded> decoded_;
    SpscRing<uint32_t> freeSlots_;   // capture -> decoder
    SpscRing<uint32_t> readySlots_;  // decoder -> capture
    WakeSignal readySignal_;         // decoder -> capture
    WakeSignal freeSignal_;          // capture -> decoder (and stop)

    std::thread decoder_;
    std::atomic<bool> stopping_{false};
    std::atomic<bool> decoderDone_{false};
    std::atomic<SourceState> state_{SourceState::kStarting};
    SourceCounters counters_;

    uint64_t sequence_ = 0;           // capture thread only
    int64_t nextDeliveryMonoNs_ = 0;  // capture thread only
};

}  // namespace canopy::drivers
