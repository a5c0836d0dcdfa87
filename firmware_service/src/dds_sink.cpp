#include "canopy/service/dds_sink.h"

#include <cstring>

#include "canopy/common/clock.h"
#include "canopy/dds/publisher.h"

namespace canopy::service {
namespace {

uint32_t toUs(int64_t ns) {
    constexpr int64_t kMaxUs = UINT32_MAX;
    return static_cast<uint32_t>(std::clamp<int64_t>(ns / kNsPerUs, 0, kMaxUs));
}

dds::SourceState toWire(const char* state) {
    if (std::strcmp(state, "running") == 0) return dds::SourceState::kRunning;
    if (std::strcmp(state, "lost") == 0) return dds::SourceState::kLost;
    if (std::strcmp(state, "recovering") == 0) return dds::SourceState::kRecovering;
    if (std::strcmp(state, "ended") == 0) return dds::SourceState::kEnded;
    return dds::SourceState::kStarting;
}

class DdsSink final : public MapSink {
  public:
    explicit DdsSink(std::unique_ptr<dds::Publisher> publisher)
        : publisher_(std::move(publisher)) {}

    bool publishMap(const MapHeader& header, const algo::FrameResult& result) override {
        dds::MapHeaderInfo info;
        info.captureRealtimeNs = header.captureRealtimeNs;
        info.sequence = header.sequence;
        info.captureToPublishNs = header.publishStartMonoNs - header.captureMonoNs;
        return publisher_->publishMap(info, result.grid);
    }

    bool publishHealth(const HealthSnapshot& h) override {
        dds::HealthInfo w;
        w.fps = static_cast<float>(h.fps);
        w.framesCaptured = h.framesCaptured;
        w.framesProcessed = h.framesProcessed;
        w.framesPublished = h.framesPublished;
        w.dropsRingFull = h.dropsNoFrameSlot + h.dropsNoMapSlot + h.dropsStale;
        w.sourceFaults = h.sourceFaults;
        w.deadlineMisses = h.deadlineMisses;
        static_assert(kMetricStageCount == dds::kStageCount, "stage lists must match");
        for (size_t s = 0; s < w.stages.size(); ++s) {
            w.stages[s].p50Us = toUs(h.stages[s].p50Ns);
            w.stages[s].p99Us = toUs(h.stages[s].p99Ns);
            w.stages[s].maxUs = toUs(h.stages[s].maxNs);
        }
        w.sourceState = toWire(h.sourceState.data());
        w.stalledStage = h.stalledStage.data();
        w.cameraGainDb = h.cameraGainDb;
        w.cameraShutterMs = h.cameraShutterMs;
        w.cameraTemperatureC = h.cameraTemperatureC;
        return publisher_->publishHealth(w, h.stampRealtimeNs);
    }

    bool publishDeadlineMiss(const MissEvent& miss, const MapHeader& header) override {
        static_assert(
            static_cast<int>(MetricStage::kEndToEnd) == static_cast<int>(dds::Stage::kEndToEnd),
            "metric and wire stage orders must match");
        dds::DeadlineMissInfo info;
        info.captureRealtimeNs = header.captureRealtimeNs;
        info.frameSequence = miss.frameSequence;
        info.stage = static_cast<dds::Stage>(miss.worstStage);
        info.latenessNs = miss.latenessNs;
        info.endToEndNs = miss.endToEndNs;
        return publisher_->publishDeadlineMiss(info);
    }

  private:
    std::unique_ptr<dds::Publisher> publisher_;
};

}  // namespace

Result<std::unique_ptr<MapSink>> makeDdsSink(const ServiceConfig& config) {
    dds::DdsConfig d;
    d.domainId = config.dds.domainId;
    d.sensorId = config.sensorId;
    d.topicPrefix = config.dds.topicPrefix;
    d.frameId = config.dds.frameId;
    d.framePeriodS = 1.0 / config.frameRateHz;
    d.rosGridTopic = config.dds.rosGridTopic;
    auto publisher = dds::Publisher::create(d);
    if (!publisher) return publisher.error();
    return std::unique_ptr<MapSink>(new DdsSink(std::move(publisher.value())));
}

}  // namespace canopy::service
