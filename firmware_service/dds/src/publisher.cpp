// Publisher: participant, writers, preallocated samples, counters.
#include "canopy/dds/publisher.h"

#include <atomic>
#include <vector>

#include "canopy/common/clock.h"
#include "cyclone.h"
#include "wire.h"

namespace canopy::dds {

namespace {

// Written by Cyclone's listener thread, read by stats() on any thread.
struct WriterEvents {
    std::atomic<int32_t> matched{0};
    std::atomic<uint64_t> deadlineMissed{0};
};

void onPublicationMatched(dds_entity_t /*writer*/, const dds_publication_matched_status_t status,
                          void* arg) {
    static_cast<WriterEvents*>(arg)->matched.store(static_cast<int32_t>(status.current_count));
}

void onOfferedDeadlineMissed(dds_entity_t /*writer*/,
                             const dds_offered_deadline_missed_status_t /*status*/, void* arg) {
    static_cast<WriterEvents*>(arg)->deadlineMissed.fetch_add(1);
}

cyclone::ListenerPtr makeListener(WriterEvents& events) {
    cyclone::ListenerPtr listener(dds_create_listener(&events));
    dds_lset_publication_matched(listener.get(), onPublicationMatched);
    dds_lset_offered_deadline_missed(listener.get(), onOfferedDeadlineMissed);
    return listener;
}

}  // namespace

struct Publisher::Impl {
    // Counters first: the participant (declared after) is deleted first,
    // which waits for listener callbacks that still point here.
    WriterEvents mapEvents;
    WriterEvents healthEvents;
    std::atomic<uint64_t> mapsWritten{0};
    std::atomic<uint64_t> mapsFailed{0};
    std::atomic<uint64_t> mapsRejected{0};
    std::atomic<uint64_t> healthWritten{0};
    std::atomic<uint64_t> healthFailed{0};
    std::atomic<int64_t> lastMapWriteNs{0};
    std::atomic<int64_t> maxMapWriteNs{0};
    WriterEvents rosGridEvents;
    WriterEvents deadlineMissEvents;
    std::atomic<uint64_t> rosGridsWritten{0};
    std::atomic<uint64_t> rosGridsFailed{0};
    std::atomic<uint64_t> deadlineMissesWritten{0};
    std::atomic<uint64_t> deadlineMissesFailed{0};

    // Wire samples, allocated once (the map is ~280 KB, too big for a stack).
    std::unique_ptr<canopy_msg_TerrainMap> mapSample = std::make_unique<canopy_msg_TerrainMap>();
    std::unique_ptr<canopy_msg_Health> healthSample = std::make_unique<canopy_msg_Health>();
    std::unique_ptr<canopy_msg_DeadlineMiss> missSample =
        std::make_unique<canopy_msg_DeadlineMiss>();
    // The ROS 2 grid's variable-size members point into storage owned here.
    nav_msgs_msg_dds__OccupancyGrid_ rosGridSample{};
    std::vector<int8_t> rosGridData = std::vector<int8_t>(kMaxMapCells);
    std::vector<char> rosFrameId;
    uint64_t healthSequence = 0;
    uint64_t missSequence = 0;
    int usedCells = 0;  // cells of mapSample written by the previous publishMap()

    cyclone::Participant participant;
    dds_entity_t mapWriter = 0;
    dds_entity_t healthWriter = 0;
    dds_entity_t deadlineMissWriter = 0;
    dds_entity_t rosGridWriter = 0;  // 0: ROS 2 grid disabled

    Status open(const DdsConfig& config);
    Status openEventWriters(const DdsConfig& config);
    Result<dds_entity_t> openWriter(const dds_topic_descriptor_t* descriptor,
                                    const std::string& topicName, const dds_qos_t* qos,
                                    WriterEvents& events);
    void publishRosGrid(const MapHeaderInfo& info, const algo::TerrainGrid& grid);
};

Result<dds_entity_t> Publisher::Impl::openWriter(const dds_topic_descriptor_t* descriptor,
                                                 const std::string& topicName, const dds_qos_t* qos,
                                                 WriterEvents& events) {
    auto topic = cyclone::createTopic(participant.get(), descriptor, topicName);
    if (!topic) {
        return topic.error();
    }
    return cyclone::createWriter(participant.get(), *topic, qos, makeListener(events).get());
}

// The deadline_miss writer and (unless disabled) the ROS 2 grid writer.
Status Publisher::Impl::openEventWriters(const DdsConfig& config) {
    wire::initHeader(missSample->header, config.sensorId, config.frameId);
    const auto missQos = cyclone::deadlineMissQos(config.writeMaxBlockingS);
    auto writer = openWriter(&canopy_msg_DeadlineMiss_desc,
                             cyclone::deadlineMissTopicName(config.topicPrefix), missQos.get(),
                             deadlineMissEvents);
    if (!writer) {
        return writer.error();
    }
    deadlineMissWriter = *writer;
    if (config.rosGridTopic.empty()) {
        return Status::success();
    }
    rosFrameId.assign(config.frameId.begin(), config.frameId.end());
    rosFrameId.push_back('\0');
    wire::initRosGrid(rosGridSample, rosFrameId.data(), rosGridData.data(),
                      static_cast<uint32_t>(rosGridData.size()));
    const auto rosQos = cyclone::rosDefaultQos(config.writeMaxBlockingS);
    writer = openWriter(&nav_msgs_msg_dds__OccupancyGrid__desc,
                        cyclone::rosTopicName(config.rosGridTopic), rosQos.get(), rosGridEvents);
    if (!writer) {
        return writer.error();
    }
    rosGridWriter = *writer;
    return Status::success();
}

void Publisher::Impl::publishRosGrid(const MapHeaderInfo& info, const algo::TerrainGrid& grid) {
    if (rosGridWriter == 0) {
        return;
    }
    wire::copyRosGrid(grid, info.captureRealtimeNs, rosGridSample);
    const dds_return_t rc = dds_write(rosGridWriter, &rosGridSample);
    (rc < 0 ? rosGridsFailed : rosGridsWritten).fetch_add(1, std::memory_order_relaxed);
}

Status Publisher::Impl::open(const DdsConfig& config) {
    wire::initHeader(mapSample->header, config.sensorId, config.frameId);
    wire::initHeader(healthSample->header, config.sensorId, config.frameId);
    wire::initHealth(*healthSample);

    auto created = cyclone::createParticipant(config.domainId);
    if (!created) {
        return created.error();
    }
    participant = std::move(created.value());
    const auto mapQos =
        cyclone::mapQos(config.framePeriodS, config.livelinessLeaseS, config.writeMaxBlockingS);
    auto writer = openWriter(&canopy_msg_TerrainMap_desc, cyclone::mapTopicName(config.topicPrefix),
                             mapQos.get(), mapEvents);
    if (!writer) {
        return writer.error();
    }
    mapWriter = *writer;
    const auto healthQos = cyclone::healthQos(config.writeMaxBlockingS);
    writer = openWriter(&canopy_msg_Health_desc, cyclone::healthTopicName(config.topicPrefix),
                        healthQos.get(), healthEvents);
    if (!writer) {
        return writer.error();
    }
    healthWriter = *writer;
    return openEventWriters(config);
}

Result<std::unique_ptr<Publisher>> Publisher::create(const DdsConfig& config) {
    if (config.frameId.size() >= canopy_msg_FRAME_ID_CAPACITY) {
        return Error{"DDS: frame id '" + config.frameId + "' longer than " +
                     std::to_string(canopy_msg_FRAME_ID_CAPACITY - 1) + " characters"};
    }
    if (!(config.framePeriodS > 0.0) || !(config.livelinessLeaseS > 0.0)) {
        return Error{"DDS: frame period and liveliness lease must be positive"};
    }
    auto impl = std::make_unique<Impl>();
    if (Status opened = impl->open(config); !opened) {
        return opened.error();
    }
    return std::unique_ptr<Publisher>(new Publisher(std::move(impl)));
}

Publisher::Publisher(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Publisher::~Publisher() = default;

bool Publisher::publishMap(const MapHeaderInfo& info, const algo::TerrainGrid& grid) {
    Impl& s = *impl_;
    if (!wire::fits(grid)) {
        s.mapsRejected.fetch_add(1, std::memory_order_relaxed);
        return false;
    }
    wire::setStamp(s.mapSample->header, info.captureRealtimeNs, info.sequence,
                   info.captureToPublishNs);
    wire::copyGrid(grid, *s.mapSample, s.usedCells);
    s.usedCells = grid.widthCells * grid.heightCells;

    const int64_t startNs = monotonicNs();
    const dds_return_t rc = dds_write(s.mapWriter, s.mapSample.get());
    const int64_t durationNs = monotonicNs() - startNs;
    s.lastMapWriteNs.store(durationNs, std::memory_order_relaxed);
    if (durationNs > s.maxMapWriteNs.load(std::memory_order_relaxed)) {
        s.maxMapWriteNs.store(durationNs, std::memory_order_relaxed);  // single writer thread
    }
    (rc < 0 ? s.mapsFailed : s.mapsWritten).fetch_add(1, std::memory_order_relaxed);
    s.publishRosGrid(info, grid);
    return rc >= 0;
}

bool Publisher::publishDeadlineMiss(const DeadlineMissInfo& miss) {
    Impl& s = *impl_;
    const int64_t nowNs = realtimeNs();
    wire::setStamp(s.missSample->header, miss.captureRealtimeNs, s.missSequence++,
                   nowNs - miss.captureRealtimeNs);
    wire::copyDeadlineMiss(miss, *s.missSample);
    const dds_return_t rc = dds_write(s.deadlineMissWriter, s.missSample.get());
    (rc < 0 ? s.deadlineMissesFailed : s.deadlineMissesWritten)
        .fetch_add(1, std::memory_order_relaxed);
    return rc >= 0;
}

bool Publisher::publishHealth(const HealthInfo& health, int64_t stampRealtimeNs) {
    Impl& s = *impl_;
    const int64_t stampNs = stampRealtimeNs != 0 ? stampRealtimeNs : realtimeNs();
    wire::setStamp(s.healthSample->header, stampNs, s.healthSequence++, 0);
    wire::copyHealth(health, *s.healthSample);
    const dds_return_t rc = dds_write(s.healthWriter, s.healthSample.get());
    (rc < 0 ? s.healthFailed : s.healthWritten).fetch_add(1, std::memory_order_relaxed);
    return rc >= 0;
}

PublisherStats Publisher::stats() const {
    const Impl& s = *impl_;
    PublisherStats out;
    out.mapsWritten = s.mapsWritten.load(std::memory_order_relaxed);
    out.mapsFailed = s.mapsFailed.load(std::memory_order_relaxed);
    out.mapsRejected = s.mapsRejected.load(std::memory_order_relaxed);
    out.healthWritten = s.healthWritten.load(std::memory_order_relaxed);
    out.healthFailed = s.healthFailed.load(std::memory_order_relaxed);
    out.lastMapWriteNs = s.lastMapWriteNs.load(std::memory_order_relaxed);
    out.maxMapWriteNs = s.maxMapWriteNs.load(std::memory_order_relaxed);
    out.offeredDeadlineMissed = s.mapEvents.deadlineMissed.load();
    out.mapSubscribers = s.mapEvents.matched.load();
    out.healthSubscribers = s.healthEvents.matched.load();
    out.rosGridsWritten = s.rosGridsWritten.load(std::memory_order_relaxed);
    out.rosGridsFailed = s.rosGridsFailed.load(std::memory_order_relaxed);
    out.rosGridSubscribers = s.rosGridEvents.matched.load();
    out.deadlineMissesWritten = s.deadlineMissesWritten.load(std::memory_order_relaxed);
    out.deadlineMissesFailed = s.deadlineMissesFailed.load(std::memory_order_relaxed);
    out.deadlineMissSubscribers = s.deadlineMissEvents.matched.load();
    return out;
}

}  // namespace canopy::dds
