// DdsSink: the daemon's MapSink over canopy_dds: converts and publishes.
// Publish thread only after create().
#include "canopy/service/dds_sink.h"

#include <algorithm>
#include <cstdlib>

#include "canopy/algo/grid_mapper.h"
#include "canopy/common/clock.h"
#include "canopy/common/log.h"
#include "canopy/dds/publisher.h"

namespace canopy::service {
namespace {

constexpr const char* kLog = "dds";

dds::TrunkInfo toWire(const algo::TrunkObject& t) {
    return {static_cast<float>(t.xM),          static_cast<float>(t.yM),
            static_cast<float>(t.diameterM),   static_cast<float>(t.rangeM),
            static_cast<float>(t.rangeSigmaM), static_cast<float>(t.bearingDeg),
            static_cast<float>(t.tiltDeg),     static_cast<float>(t.confidence)};
}

// The map's obstacle groups (grouped by perception, algo::ObstacleClusterer).
void copyObstacles(const algo::ObstacleGroups& in, dds::ObstacleListInfo& out) {
    out.obstacleCount = std::clamp(in.count, 0, dds::kMaxObstacles);
    out.obstaclesDropped = in.dropped;
    for (int i = 0; i < out.obstacleCount; ++i) {
        const algo::ObstacleGroup& g = in.groups[static_cast<size_t>(i)];
        out.obstacles[static_cast<size_t>(i)] = {g.xM,    g.yM,    g.minXM,      g.maxXM,
                                                 g.minYM, g.maxYM, g.maxHeightM, g.cellCount};
    }
}

void copyWater(const algo::FrameResult& result, dds::WaterBodiesInfo& out) {
    out.bodyCount = std::clamp(result.waterBodyCount, 0, dds::kMaxWaterBodies);
    for (int i = 0; i < out.bodyCount; ++i) {
        const algo::WaterBody& in = result.waterBodies[static_cast<size_t>(i)];
        dds::WaterBodyInfo& body = out.bodies[static_cast<size_t>(i)];
        body.nearestRangeM = static_cast<float>(in.nearestRangeM);
        body.areaM2 = static_cast<float>(in.areaM2);
        body.confidence = static_cast<float>(in.confidence);
        body.outlineCount = std::clamp(in.outlineCount, 0, dds::kMaxWaterOutline);
        std::copy_n(in.outlineXM.begin(), body.outlineCount, body.outlineXM.begin());
        std::copy_n(in.outlineYM.begin(), body.outlineCount, body.outlineYM.begin());
    }
}

class DdsSink final : public MapSink, public SensorIdWatch {
  public:
    explicit DdsSink(std::unique_ptr<dds::Publisher> publisher)
        : publisher_(std::move(publisher)) {}

    bool publishMap(const MapHeader& header, const algo::FrameResult& result) override {
        dds::MapHeaderInfo info;
        info.captureRealtimeNs = header.captureRealtimeNs;
        info.sequence = header.sequence;
        info.captureToPublishNs = header.publishStartMonoNs - header.captureMonoNs;
        const bool written = publisher_->publishMap(info, result.grid);
        publishObjects(header, info, result);
        return written;
    }

    // The health goes to the adapter as it is: canopy_dds converts it once.
    bool publishHealth(const Health& health) override { return publisher_->publishHealth(health); }

    // Supervisor thread: the watch reads its own DDS reader only.
    dds::DuplicateSensor check(double waitS) override {
        return publisher_->checkDuplicateSensor(waitS);
    }

    bool publishDeadlineMiss(const MissEvent& miss, const MapHeader& header) override {
        dds::DeadlineMissInfo info;
        info.captureRealtimeNs = header.captureRealtimeNs;
        info.frameSequence = miss.frameSequence;
        info.stage = miss.worstStage;
        info.latenessNs = miss.latenessNs;
        info.endToEndNs = miss.endToEndNs;
        info.deadlineNs = miss.deadlineNs;
        info.stageNs = miss.partNs;
        return publisher_->publishDeadlineMiss(info);
    }

  private:
    // After the map: the object lists and the label image of the same
    // frame, each stamped with its own capture-to-publish time.
    void publishObjects(const MapHeader& header, dds::MapHeaderInfo& info,
                        const algo::FrameResult& result) {
        objects_.trunkCount = std::clamp(result.trunkCount, 0, algo::kMaxTrunks);
        for (int i = 0; i < objects_.trunkCount; ++i) {
            objects_.trunks[static_cast<size_t>(i)] = toWire(result.trunks[static_cast<size_t>(i)]);
        }
        copyObstacles(result.obstacles, objects_);
        info.captureToPublishNs = monotonicNs() - header.captureMonoNs;
        publisher_->publishObstacles(info, objects_);
        copyWater(result, water_);
        info.captureToPublishNs = monotonicNs() - header.captureMonoNs;
        publisher_->publishWaterBodies(info, water_);
        if (publisher_->labelImageEnabled() && !result.labels.empty()) {
            const dds::LabelImageView view{result.labels.data, result.labels.cols,
                                           result.labels.rows,
                                           static_cast<int>(result.labels.step[0])};
            info.captureToPublishNs = monotonicNs() - header.captureMonoNs;
            publisher_->publishLabelImage(info, view);
        }
    }

    std::unique_ptr<dds::Publisher> publisher_;
    dds::ObstacleListInfo objects_;  // reused every frame (fixed size)
    dds::WaterBodiesInfo water_;
};

}  // namespace

namespace {
dds::DdsConfig ddsConfigFrom(const ServiceConfig& config, double sourceFps) {
    dds::DdsConfig d;
    d.domainId = config.dds.domainId;
    d.sensorId = config.sensorId;
    d.topicPrefix = config.dds.topicPrefix;
    d.frameId = config.dds.frameId;
    d.framePeriodS = 1.0 / sourceFps;  // the map writer's DEADLINE QoS follows the real rate
    d.rosGridTopic = config.dds.rosGridTopic;
    d.rosGridTransientLocal = config.dds.rosGridTransientLocal;
    d.rosObstacleTopic = config.dds.rosObstacleTopic;
    d.publishLabelImage = config.dds.publishLabelImage;
    d.sharedMemory = config.dds.sharedMemory;
    return d;
}
}  // namespace

Status checkDdsSink(const ServiceConfig& config, double sourceFps) {
    const std::string file = config.sourceFile.string();
    if (Status s = dds::validateDdsConfig(ddsConfigFrom(config, sourceFps)); !s) {
        return Error{file + ": " + s.error().message};
    }
    // The grid as the perception sizes it, against what one sample carries.
    auto mapper = algo::GridMapper::create(config.pipeline.grid, config.imageWidthPx);
    if (!mapper) return Error{file + ": perception." + mapper.error().message};
    const int64_t cells =
        static_cast<int64_t>(mapper->widthCells()) * static_cast<int64_t>(mapper->heightCells());
    if (cells > dds::kMaxMapCells) {
        return Error{file + ": perception.grid: " + std::to_string(mapper->heightCells()) + " x " +
                     std::to_string(mapper->widthCells()) + " = " + std::to_string(cells) +
                     " cells, more than the " + std::to_string(dds::kMaxMapCells) +
                     " a TerrainMap sample carries: widen cell_m or shrink the extent"};
    }
    return dds::checkCycloneEnvironment(std::getenv("CYCLONEDDS_URI"));
}

Result<std::unique_ptr<MapSink>> makeDdsSink(const ServiceConfig& config, double sourceFps,
                                             SensorIdWatch** watch) {
    if (Status s = checkDdsSink(config, sourceFps); !s) return s.error();
    const dds::DdsConfig d = ddsConfigFrom(config, sourceFps);
    auto publisher = dds::Publisher::create(d);
    if (!publisher) return publisher.error();
    if (!publisher.value()->transportNote().empty()) {
        logMessage(LogLevel::kWarning, kLog, publisher.value()->transportNote());
    } else if (d.sharedMemory) {
        logMessage(LogLevel::kInfo, kLog,
                   publisher.value()->sharedMemoryActive()
                       ? "shared memory (iceoryx) in use for the map topics; DEADLINE off"
                       : "shared memory requested, RouDi found, but the map writer is not on it");
    }
    if (!publisher.value()->duplicateWatchNote().empty()) {
        logMessage(LogLevel::kWarning, kLog, publisher.value()->duplicateWatchNote());
    }
    auto sink = std::make_unique<DdsSink>(std::move(publisher.value()));
    if (watch != nullptr) *watch = sink.get();
    return std::unique_ptr<MapSink>(std::move(sink));
}

}  // namespace canopy::service
