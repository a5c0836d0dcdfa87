// DdsSink: the daemon's MapSink over canopy_dds, and the obstacle-cell
// grouping it publishes with every map. Publish thread only after create().
#include "canopy/service/dds_sink.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "canopy/algo/grid_mapper.h"
#include "canopy/common/class_ids.h"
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

class DdsSink final : public MapSink {
  public:
    explicit DdsSink(std::unique_ptr<dds::Publisher> publisher)
        : publisher_(std::move(publisher)), clusterer_(dds::kMaxMapCells) {}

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
        clusterer_.extract(result.grid, objects_);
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
    ObstacleClusterer clusterer_;
    dds::ObstacleListInfo objects_;  // reused every frame (fixed size)
    dds::WaterBodiesInfo water_;
};

}  // namespace

// Running totals of one group of cells while it grows.
struct ObstacleClusterer::Group {
    int64_t rowSum = 0;
    int64_t colSum = 0;
    int minRow = std::numeric_limits<int>::max();
    int maxRow = -1;
    int minCol = std::numeric_limits<int>::max();
    int maxCol = -1;
    float maxHeightM = 0.0f;
    uint32_t cells = 0;
};

ObstacleClusterer::ObstacleClusterer(int maxCells)
    : visited_(static_cast<size_t>(std::max(maxCells, 0))),
      stack_(static_cast<size_t>(std::max(maxCells, 0))) {}

bool ObstacleClusterer::extract(const algo::TerrainGrid& grid, dds::ObstacleListInfo& list) {
    list.obstacleCount = 0;
    list.obstaclesDropped = 0;
    const int64_t cells = static_cast<int64_t>(grid.widthCells) * grid.heightCells;
    if (cells <= 0 || cells > static_cast<int64_t>(visited_.size()) ||
        grid.classId.size() < static_cast<size_t>(cells) ||
        grid.heightM.size() < static_cast<size_t>(cells)) {
        return false;
    }
    std::memset(visited_.data(), 0, static_cast<size_t>(cells));
    const uint8_t obstacle = toByte(ClassId::kObstacle);
    for (int cell = 0; cell < static_cast<int>(cells); ++cell) {
        const auto at = static_cast<size_t>(cell);
        if (visited_[at] != 0 || grid.classId[at] != obstacle) {
            continue;
        }
        Group group;
        grow(grid, cell, group);
        if (list.obstacleCount >= dds::kMaxObstacles) {
            ++list.obstaclesDropped;
            continue;
        }
        const float cellM = grid.cellM;
        const auto cellMD = static_cast<double>(cellM);
        const double n = static_cast<double>(group.cells);
        dds::ObstacleInfo& o = list.obstacles[static_cast<size_t>(list.obstacleCount++)];
        // Cell centres: + half a cell from the cell's lower edge.
        o.xM = grid.originXM +
               static_cast<float>((static_cast<double>(group.rowSum) / n + 0.5) * cellMD);
        o.yM = grid.originYM +
               static_cast<float>((static_cast<double>(group.colSum) / n + 0.5) * cellMD);
        o.minXM = grid.originXM + static_cast<float>(group.minRow) * cellM;
        o.maxXM = grid.originXM + static_cast<float>(group.maxRow + 1) * cellM;
        o.minYM = grid.originYM + static_cast<float>(group.minCol) * cellM;
        o.maxYM = grid.originYM + static_cast<float>(group.maxCol + 1) * cellM;
        o.maxHeightM = group.maxHeightM;
        o.cellCount = group.cells;
    }
    return true;
}

// Depth-first flood fill over 4-neighbours; a cell is marked when pushed,
// so the stack never holds more than every cell once.
void ObstacleClusterer::grow(const algo::TerrainGrid& grid, int seed, Group& group) {
    const int width = grid.widthCells;
    const int height = grid.heightCells;
    const uint8_t obstacle = toByte(ClassId::kObstacle);
    size_t top = 0;
    stack_[top++] = seed;
    visited_[static_cast<size_t>(seed)] = 1;
    const auto push = [&](int cell) {
        const auto at = static_cast<size_t>(cell);
        if (visited_[at] == 0 && grid.classId[at] == obstacle) {
            visited_[at] = 1;
            stack_[top++] = cell;
        }
    };
    while (top > 0) {
        const int cell = stack_[--top];
        const int row = cell / width;
        const int col = cell % width;
        group.rowSum += row;
        group.colSum += col;
        group.minRow = std::min(group.minRow, row);
        group.maxRow = std::max(group.maxRow, row);
        group.minCol = std::min(group.minCol, col);
        group.maxCol = std::max(group.maxCol, col);
        group.maxHeightM = std::max(group.maxHeightM, grid.heightM[static_cast<size_t>(cell)]);
        ++group.cells;
        if (row > 0) push(cell - width);
        if (row + 1 < height) push(cell + width);
        if (col > 0) push(cell - 1);
        if (col + 1 < width) push(cell + 1);
    }
}

namespace {
dds::DdsConfig ddsConfigFrom(const ServiceConfig& config, double sourceFps) {
    dds::DdsConfig d;
    d.domainId = config.dds.domainId;
    d.sensorId = config.sensorId;
    d.topicPrefix = config.dds.topicPrefix;
    d.frameId = config.dds.frameId;
    d.framePeriodS = 1.0 / sourceFps;  // the map writer's DEADLINE QoS follows the real rate
    d.rosGridTopic = config.dds.rosGridTopic;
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

Result<std::unique_ptr<MapSink>> makeDdsSink(const ServiceConfig& config, double sourceFps) {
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
    return std::unique_ptr<MapSink>(new DdsSink(std::move(publisher.value())));
}

}  // namespace canopy::service
