// Replay source: see replay_source.h for the threading design.
#include "canopy/drivers/replay_source.h"

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <optional>

#include "canopy/common/clock.h"
#include "canopy/common/log.h"

namespace canopy::drivers {

namespace {
constexpr const char* kLogCategory = "replay";
// How long the decoder waits for a free slot before re-checking for stop.
constexpr int64_t kDecoderWaitNs = 100 * kNsPerMs;

// The pacing period of a sequence's rate. readSequenceInfo already refuses a
// rate outside kSequenceFpsRangeHz; checking again here means the period can
// never be 0 (read() divides by it) nor overflow int64 (a rate near 0).
Result<int64_t> framePeriodNs(double fps, const std::filesystem::path& file) {
    if (!(fps >= kSequenceFpsRangeHz.min && fps <= kSequenceFpsRangeHz.max)) {
        char text[96];
        std::snprintf(text, sizeof(text), "%g Hz cannot be replayed (outside [%g, %g] Hz)", fps,
                      kSequenceFpsRangeHz.min, kSequenceFpsRangeHz.max);
        return Error{file.string() + ": key 'fps': " + text};
    }
    // Truncated as before: the range keeps it within [1 ms, 10 s].
    return static_cast<int64_t>(static_cast<double>(kNsPerS) / fps);
}
}  // namespace

SourceGeometry geometryFromSequence(const SequenceInfo& info) {
    SourceGeometry g;
    g.widthPx = info.imageWidthPx;
    g.heightPx = info.imageHeightPx;
    g.fps = info.fps;
    g.focalPx = info.focalPx;
    g.cxPx = info.cxPx;
    g.cyPx = info.cyPx;
    g.baselineM = info.baselineM;
    g.mountHeightM = info.mountHeightM;
    g.mountPitchDeg = info.mountPitchDeg;
    g.referenceIsLeft = info.referenceIsLeft();
    g.rectified = info.rectified;
    g.K1 = info.K1;
    g.D1 = info.D1;
    g.K2 = info.K2;
    g.D2 = info.D2;
    g.R = info.R;
    g.T = info.T;
    return g;
}

Result<std::unique_ptr<ReplaySource>> ReplaySource::create(const ReplayConfig& config) {
    auto info = readSequenceInfo(config.sequenceDir);
    if (!info) return info.error();
    if (info->frameCount <= 0) {
        return Error{(config.sequenceDir / "sequence.yaml").string() + ": frame_count is 0"};
    }
    if (config.expectedWidthPx > 0 && (info->imageWidthPx != config.expectedWidthPx ||
                                       info->imageHeightPx != config.expectedHeightPx)) {
        return Error{(config.sequenceDir / "sequence.yaml").string() + ": image size " +
                     std::to_string(info->imageWidthPx) + "x" +
                     std::to_string(info->imageHeightPx) + " does not match the configured " +
                     std::to_string(config.expectedWidthPx) + "x" +
                     std::to_string(config.expectedHeightPx)};
    }
    if (config.prefetchFrames < 1) return Error{"replay: prefetch_frames must be >= 1"};
    auto stamps = readTimestamps(config.sequenceDir);
    if (!stamps) return stamps.error();
    auto periodNs = framePeriodNs(info->fps, config.sequenceDir / "sequence.yaml");
    if (!periodNs) return periodNs.error();
    return std::unique_ptr<ReplaySource>(
        new ReplaySource(config, std::move(info.value()), periodNs.value()));
}

ReplaySource::ReplaySource(ReplayConfig config, SequenceInfo info, int64_t periodNs)
    : config_(std::move(config)),
      info_(std::move(info)),
      periodNs_(periodNs),
      decoded_(static_cast<size_t>(config_.prefetchFrames)),
      freeSlots_(static_cast<size_t>(config_.prefetchFrames)),
      readySlots_(static_cast<size_t>(config_.prefetchFrames)) {
    geometry_ = geometryFromSequence(info_);
    for (uint32_t i = 0; i < decoded_.size(); ++i) {
        decoded_[i].left.create(info_.imageHeightPx, info_.imageWidthPx, CV_8UC3);
        decoded_[i].right.create(info_.imageHeightPx, info_.imageWidthPx, CV_8UC3);
        (void)freeSlots_.tryPush(i);
    }
}

ReplaySource::~ReplaySource() {
    stop();
}

Status ReplaySource::start() {
    if (decoder_.joinable()) return Error{"replay: already started"};
    stopping_.store(false);
    state_.store(SourceState::kRunning, std::memory_order_release);
    decoder_ = std::thread([this] { decoderLoop(); });
    return {};
}

void ReplaySource::stop() {
    stopping_.store(true, std::memory_order_release);
    freeSignal_.notify();
    readySignal_.notify();
    if (decoder_.joinable()) decoder_.join();
}

bool ReplaySource::decodeInto(int64_t frameIndex, Decoded& slot) {
    const int idx = static_cast<int>(frameIndex);
    const int w = info_.imageWidthPx;
    const int h = info_.imageHeightPx;
    auto left =
        readFrameImage(framePath(config_.sequenceDir, SequenceStream::kLeft, idx), w, h, CV_8UC3);
    if (!left) {
        logMessage(LogLevel::kWarning, kLogCategory, "source fault: " + left.error().message);
        return false;
    }
    auto right =
        readFrameImage(framePath(config_.sequenceDir, SequenceStream::kRight, idx), w, h, CV_8UC3);
    if (!right) {
        logMessage(LogLevel::kWarning, kLogCategory, "source fault: " + right.error().message);
        return false;
    }
    left->copyTo(slot.left);
    right->copyTo(slot.right);
    slot.frameIndex = frameIndex;
    return true;
}

// Decoder thread: fills free slots in frame order until stopped or, without
// loop, until the last frame.
void ReplaySource::decoderLoop() {
    int64_t frameIndex = 0;
    // A slot whose decode failed stays held for the next frame: only the
    // capture thread pushes into freeSlots_ (SPSC).
    constexpr uint32_t kNoSlot = UINT32_MAX;
    uint32_t slot = kNoSlot;
    int64_t decodedFrames = 0;
    while (!stopping_.load(std::memory_order_acquire)) {
        if (config_.maxFrames > 0 && decodedFrames >= config_.maxFrames) break;
        if (frameIndex >= info_.frameCount) {
            if (!config_.loop) break;
            frameIndex = 0;
        }
        const uint32_t seen = freeSignal_.generation();
        if (slot == kNoSlot) slot = freeSlots_.tryPop().value_or(kNoSlot);
        if (slot == kNoSlot) {
            freeSignal_.waitFor(seen, kDecoderWaitNs);
            continue;
        }
        if (decodeInto(frameIndex, decoded_[slot])) {
            (void)readySlots_.tryPush(slot);  // cannot fail: capacity == slot count
            slot = kNoSlot;
            ++decodedFrames;
            readySignal_.notify();
        } else {
            counters_.faults.fetch_add(1, std::memory_order_relaxed);
            // A camera would lose this frame's time slot too; waiting one period
            // also keeps a wholly broken sequence from flooding the log.
            timespec pause{0, static_cast<long>(std::min<int64_t>(periodNs_, kNsPerS - 1))};
            nanosleep(&pause, nullptr);
        }
        ++frameIndex;
    }
    decoderDone_.store(true, std::memory_order_release);
    readySignal_.notify();
}

void ReplaySource::paceUntil(int64_t deadlineMonoNs) {
    sleepUntilMonotonicNs(deadlineMonoNs);
}

// Capture thread. Real-time pacing emulates a camera: frame k is exposed at
// t0 + k*period; a reader that falls behind by more than a period loses the
// frames it missed (counted as skipped), as a camera's DMA ring would.
FrameStatus ReplaySource::read(StereoFrame& out, int64_t timeoutNs) {
    const int64_t startNs = monotonicNs();
    const int64_t giveUpNs = startNs + timeoutNs;
    if (config_.pacing == ReplayPacing::kRealTime) {
        if (nextDeliveryMonoNs_ == 0) nextDeliveryMonoNs_ = startNs;
        if (nextDeliveryMonoNs_ > giveUpNs) {
            paceUntil(giveUpNs);
            counters_.timeouts.fetch_add(1, std::memory_order_relaxed);
            return FrameStatus::kTimeout;
        }
        paceUntil(nextDeliveryMonoNs_);
    }
    for (;;) {
        const uint32_t seen = readySignal_.generation();
        if (const auto slot = readySlots_.tryPop()) {
            Decoded& d = decoded_[*slot];
            d.left.copyTo(out.left);
            d.right.copyTo(out.right);
            out.sourceIndex = d.frameIndex;
            (void)freeSlots_.tryPush(*slot);
            freeSignal_.notify();
            break;
        }
        if (decoderDone_.load(std::memory_order_acquire) && readySlots_.empty()) {
            state_.store(SourceState::kEnded, std::memory_order_release);
            return FrameStatus::kEndOfStream;
        }
        const int64_t now = monotonicNs();
        if (now >= giveUpNs || stopping_.load(std::memory_order_acquire)) {
            counters_.timeouts.fetch_add(1, std::memory_order_relaxed);
            return FrameStatus::kTimeout;
        }
        readySignal_.waitFor(seen, giveUpNs - now);
    }
    const int64_t now = monotonicNs();
    // Real time: the frame's exposure is its slot in the schedule, so a late
    // decoder shows up as capture latency, as a late camera driver would.
    const int64_t exposureNs =
        config_.pacing == ReplayPacing::kRealTime ? nextDeliveryMonoNs_ : now;
    out.captureMonoNs = exposureNs;
    out.captureRealtimeNs = realtimeNs() - (now - exposureNs);
    out.referenceIsLeft = geometry_.referenceIsLeft;
    out.sequence = sequence_++;
    if (config_.pacing == ReplayPacing::kRealTime) {
        nextDeliveryMonoNs_ += periodNs_;
        if (now > nextDeliveryMonoNs_ + periodNs_) {
            const int64_t missed = (now - nextDeliveryMonoNs_) / periodNs_;
            counters_.skipped.fetch_add(static_cast<uint64_t>(missed), std::memory_order_relaxed);
            sequence_ += static_cast<uint64_t>(missed);
            nextDeliveryMonoNs_ += missed * periodNs_;
        }
    }
    counters_.delivered.fetch_add(1, std::memory_order_relaxed);
    return FrameStatus::kOk;
}

}  // namespace canopy::drivers
