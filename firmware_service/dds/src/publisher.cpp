// Publisher: participant, writers, preallocated samples, counters.
#include "canopy/dds/publisher.h"

#include <dds/ddsc/dds_loan_api.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstring>
#include <vector>

#include "canopy/common/clock.h"
#include "cyclone.h"
#include "wire.h"

namespace canopy::dds {

namespace {

// ROS markers outlive one late frame, then vanish if no update comes.
constexpr double kMarkerLifetimeFramePeriods = 2.0;
// Health samples taken per dds_take in checkDuplicateSensor(), and the most
// duplicate writers it keeps track of (more are counted as this many).
constexpr size_t kWatchTakeBatch = 4;
constexpr size_t kMaxDuplicateWriters = 16;

// "0123abcd:..." : the 16-byte GUID as 4 groups of 8 hex digits.
std::string guidText(const dds_guid_t& guid) {
    std::string out;
    constexpr int kGroupBytes = 4;
    constexpr char kHex[] = "0123456789abcdef";
    for (size_t i = 0; i < sizeof(guid.v); ++i) {
        if (i > 0 && i % kGroupBytes == 0) out += ':';
        out += kHex[guid.v[i] >> 4];
        out += kHex[guid.v[i] & 0xF];
    }
    return out;
}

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
    // Counters of the object topics, as the map's (written by the publish thread).
    WriterEvents obstacleEvents;
    WriterEvents waterEvents;
    WriterEvents labelEvents;
    WriterEvents rosMarkerEvents;
    std::atomic<uint64_t> obstaclesWritten{0};
    std::atomic<uint64_t> obstaclesFailed{0};
    std::atomic<uint64_t> waterWritten{0};
    std::atomic<uint64_t> waterFailed{0};
    std::atomic<uint64_t> labelsWritten{0};
    std::atomic<uint64_t> labelsFailed{0};
    std::atomic<uint64_t> labelsRejected{0};
    std::atomic<uint64_t> rosMarkersWritten{0};
    std::atomic<uint64_t> rosMarkersFailed{0};
    std::unique_ptr<canopy_msg_ObstacleList> obstacleSample =
        std::make_unique<canopy_msg_ObstacleList>();
    std::unique_ptr<canopy_msg_WaterBodies> waterSample =
        std::make_unique<canopy_msg_WaterBodies>();
    std::unique_ptr<canopy_msg_LabelImage> labelSample;  // only when enabled (~300 KB)
    uint32_t labelPixels = 0;  // pixels of labelSample written by the previous call
    // The MarkerArray's markers and strings, owned here (see wire::initMarkerArray).
    visualization_msgs_msg_dds__MarkerArray_ rosMarkerSample{};
    std::vector<visualization_msgs_msg_dds__Marker_> rosMarkers =
        std::vector<visualization_msgs_msg_dds__Marker_>(wire::kMaxMarkers);
    wire::MarkerStrings markerStrings;
    int64_t markerLifetimeNs = 0;
    cyclone::Transport transport;
    uint64_t healthSequence = 0;
    uint64_t missSequence = 0;
    int usedCells = 0;  // cells of mapSample written by the previous publishMap()

    // The duplicate-sensor watch (supervisor thread): a reader of the health
    // topic that ignores this participant's own writer.
    uint32_t sensorId = 0;
    std::array<canopy_msg_Health, kWatchTakeBatch> watchSamples{};
    std::vector<dds_instance_handle_t> duplicateWriters;
    std::string watchNote;  // why there is no watch, "" if there is

    cyclone::Participant participant;
    dds_entity_t healthWatchReader = 0;
    dds_entity_t healthWatchWaitset = 0;
    dds_entity_t mapWriter = 0;
    dds_entity_t healthWriter = 0;
    dds_entity_t deadlineMissWriter = 0;
    dds_entity_t rosGridWriter = 0;  // 0: ROS 2 grid disabled
    dds_entity_t obstacleWriter = 0;
    dds_entity_t waterWriter = 0;
    dds_entity_t labelWriter = 0;      // 0: label image disabled
    dds_entity_t rosMarkerWriter = 0;  // 0: ROS 2 markers disabled

    Status open(const DdsConfig& config);
    Status openObjectWriters(const DdsConfig& config, const dds_qos_t* mapQos);
    Status openRosMarkerWriter(const DdsConfig& config);
    Status openEventWriters(const DdsConfig& config);
    Status openHealthWatch(const DdsConfig& config);
    void takeForeignHealth();
    void forgetUnmatchedWriters();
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
    const auto rosQos = config.rosGridTransientLocal
                            ? cyclone::rosLatchedQos(config.writeMaxBlockingS)
                            : cyclone::rosDefaultQos(config.writeMaxBlockingS);
    writer = openWriter(&nav_msgs_msg_dds__OccupancyGrid__desc,
                        cyclone::rosTopicName(config.rosGridTopic), rosQos.get(), rosGridEvents);
    if (!writer) {
        return writer.error();
    }
    rosGridWriter = *writer;
    return Status::success();
}

// obstacles, water_bodies and (if enabled) label_image: the map's QoS.
Status Publisher::Impl::openObjectWriters(const DdsConfig& config, const dds_qos_t* mapQos) {
    wire::initHeader(obstacleSample->header, config.sensorId, config.frameId);
    wire::initHeader(waterSample->header, config.sensorId, config.frameId);
    auto writer =
        openWriter(&canopy_msg_ObstacleList_desc, cyclone::obstaclesTopicName(config.topicPrefix),
                   mapQos, obstacleEvents);
    if (!writer) {
        return writer.error();
    }
    obstacleWriter = *writer;
    writer = openWriter(&canopy_msg_WaterBodies_desc, cyclone::waterTopicName(config.topicPrefix),
                        mapQos, waterEvents);
    if (!writer) {
        return writer.error();
    }
    waterWriter = *writer;
    if (config.publishLabelImage) {
        labelSample = std::make_unique<canopy_msg_LabelImage>();
        std::memset(labelSample.get(), 0, sizeof(canopy_msg_LabelImage));
        wire::initHeader(labelSample->header, config.sensorId, config.frameId);
        writer = openWriter(&canopy_msg_LabelImage_desc,
                            cyclone::labelImageTopicName(config.topicPrefix), mapQos, labelEvents);
        if (!writer) {
            return writer.error();
        }
        labelWriter = *writer;
    }
    return openRosMarkerWriter(config);
}

Status Publisher::Impl::openRosMarkerWriter(const DdsConfig& config) {
    if (config.rosObstacleTopic.empty()) {
        return Status::success();
    }
    if (rosFrameId.empty()) {
        rosFrameId.assign(config.frameId.begin(), config.frameId.end());
        rosFrameId.push_back('\0');
    }
    markerLifetimeNs =
        static_cast<int64_t>(kMarkerLifetimeFramePeriods * config.framePeriodS * 1e9);
    wire::initMarkerArray(rosMarkerSample, rosMarkers.data(), wire::kMaxMarkers, rosFrameId.data(),
                          markerStrings);
    const auto rosQos = cyclone::rosDefaultQos(config.writeMaxBlockingS);
    auto writer =
        openWriter(&visualization_msgs_msg_dds__MarkerArray__desc,
                   cyclone::rosTopicName(config.rosObstacleTopic), rosQos.get(), rosMarkerEvents);
    if (!writer) {
        return writer.error();
    }
    rosMarkerWriter = *writer;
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

    auto created = cyclone::createParticipant(config.domainId, config.sharedMemory, &transport);
    if (!created) {
        return created.error();
    }
    participant = std::move(created.value());
    // Cyclone's shared-memory path needs an infinite DEADLINE (docs/dds.md).
    const auto mapQos = cyclone::mapQos(config.framePeriodS, config.livelinessLeaseS,
                                        config.writeMaxBlockingS, !transport.sharedMemory);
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
    if (Status opened = openObjectWriters(config, mapQos.get()); !opened) {
        return opened;
    }
    // Optional: a participant whose permissions (DDS Security) allow
    // publishing only cannot read the health topic; it runs without the watch.
    if (Status watching = openHealthWatch(config); !watching) {
        healthWatchReader = 0;
        watchNote = "duplicate sensor_id check off: " + watching.error().message;
    }
    return openEventWriters(config);
}

Status Publisher::Impl::openHealthWatch(const DdsConfig& config) {
    sensorId = config.sensorId;
    duplicateWriters.reserve(kMaxDuplicateWriters);
    auto topic = cyclone::createTopic(participant.get(), &canopy_msg_Health_desc,
                                      cyclone::healthTopicName(config.topicPrefix));
    if (!topic) {
        return topic.error();
    }
    const auto qos = cyclone::healthQos(config.writeMaxBlockingS);
    dds_qset_ignorelocal(qos.get(), DDS_IGNORELOCAL_PARTICIPANT);
    auto reader = cyclone::createReader(participant.get(), *topic, qos.get(), nullptr);
    if (!reader) {
        return reader.error();
    }
    healthWatchReader = *reader;
    auto waitset = cyclone::createWaitset(participant.get());
    if (!waitset) {
        return waitset.error();
    }
    healthWatchWaitset = *waitset;
    return cyclone::attachReadCondition(healthWatchWaitset, healthWatchReader);
}

// Notes every writer whose health carries our sensor_id.
void Publisher::Impl::takeForeignHealth() {
    std::array<void*, kWatchTakeBatch> buffers{};
    std::array<dds_sample_info_t, kWatchTakeBatch> infos{};
    for (size_t i = 0; i < kWatchTakeBatch; ++i) buffers[i] = &watchSamples[i];
    for (;;) {
        const dds_return_t n = dds_take(healthWatchReader, buffers.data(), infos.data(),
                                        kWatchTakeBatch, static_cast<uint32_t>(kWatchTakeBatch));
        if (n <= 0) return;
        for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
            const dds_instance_handle_t writer = infos[i].publication_handle;
            if (!infos[i].valid_data || watchSamples[i].header.sensor_id != sensorId ||
                std::find(duplicateWriters.begin(), duplicateWriters.end(), writer) !=
                    duplicateWriters.end() ||
                duplicateWriters.size() >= kMaxDuplicateWriters) {
                continue;
            }
            duplicateWriters.push_back(writer);
        }
    }
}

// A writer that is gone (its daemon stopped) no longer counts.
void Publisher::Impl::forgetUnmatchedWriters() {
    std::array<dds_instance_handle_t, kMaxDuplicateWriters * 4> matched{};
    const dds_return_t n =
        dds_get_matched_publications(healthWatchReader, matched.data(), matched.size());
    const auto end = matched.begin() + std::clamp<dds_return_t>(n, 0, matched.size());
    duplicateWriters.erase(std::remove_if(duplicateWriters.begin(), duplicateWriters.end(),
                                          [&](dds_instance_handle_t h) {
                                              return std::find(matched.begin(), end, h) == end;
                                          }),
                           duplicateWriters.end());
}

Result<std::unique_ptr<Publisher>> Publisher::create(const DdsConfig& config) {
    if (Status valid = validateDdsConfig(config); !valid) return valid.error();
    auto impl = std::make_unique<Impl>();
    if (Status opened = impl->open(config); !opened) {
        return opened.error();
    }
    return std::unique_ptr<Publisher>(new Publisher(std::move(impl)));
}

bool sharedMemoryDaemonRunning() {
    return cyclone::roudiRunning();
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

bool Publisher::waitForAcknowledgements(double timeoutS) const {
    const Impl& s = *impl_;
    // NaN or negative: do not wait; a year bounds the cast.
    constexpr double kMaxWaitS = 365.0 * 24 * 3600;
    const double waitS = timeoutS > 0.0 ? std::min(timeoutS, kMaxWaitS) : 0.0;
    const int64_t deadlineNs = monotonicNs() + static_cast<int64_t>(waitS * kNsPerS);
    for (const dds_entity_t writer :
         {s.mapWriter, s.healthWriter, s.deadlineMissWriter, s.rosGridWriter, s.obstacleWriter,
          s.waterWriter, s.labelWriter, s.rosMarkerWriter}) {
        if (writer == 0) {
            continue;  // topic disabled
        }
        const int64_t leftNs = std::max<int64_t>(deadlineNs - monotonicNs(), 0);
        if (dds_wait_for_acks(writer, leftNs) != DDS_RETCODE_OK) {
            return false;
        }
    }
    return true;
}

bool Publisher::publishHealth(const Health& health) {
    Impl& s = *impl_;
    const int64_t stampNs = health.stampRealtimeNs != 0 ? health.stampRealtimeNs : realtimeNs();
    wire::setStamp(s.healthSample->header, stampNs, s.healthSequence++, 0);
    wire::copyHealth(health, *s.healthSample);
    const dds_return_t rc = dds_write(s.healthWriter, s.healthSample.get());
    (rc < 0 ? s.healthFailed : s.healthWritten).fetch_add(1, std::memory_order_relaxed);
    return rc >= 0;
}

bool Publisher::publishObstacles(const MapHeaderInfo& info, const ObstacleListInfo& list) {
    Impl& s = *impl_;
    wire::setStamp(s.obstacleSample->header, info.captureRealtimeNs, info.sequence,
                   info.captureToPublishNs);
    wire::copyObstacles(list, *s.obstacleSample);
    const dds_return_t rc = dds_write(s.obstacleWriter, s.obstacleSample.get());
    (rc < 0 ? s.obstaclesFailed : s.obstaclesWritten).fetch_add(1, std::memory_order_relaxed);
    if (s.rosMarkerWriter != 0) {
        wire::copyMarkers(list, info.captureRealtimeNs, s.markerLifetimeNs, s.markerStrings,
                          s.rosMarkerSample);
        const dds_return_t rosRc = dds_write(s.rosMarkerWriter, &s.rosMarkerSample);
        (rosRc < 0 ? s.rosMarkersFailed : s.rosMarkersWritten)
            .fetch_add(1, std::memory_order_relaxed);
    }
    return rc >= 0;
}

bool Publisher::publishWaterBodies(const MapHeaderInfo& info, const WaterBodiesInfo& water) {
    Impl& s = *impl_;
    wire::setStamp(s.waterSample->header, info.captureRealtimeNs, info.sequence,
                   info.captureToPublishNs);
    wire::copyWaterBodies(water, *s.waterSample);
    const dds_return_t rc = dds_write(s.waterWriter, s.waterSample.get());
    (rc < 0 ? s.waterFailed : s.waterWritten).fetch_add(1, std::memory_order_relaxed);
    return rc >= 0;
}

bool Publisher::publishLabelImage(const MapHeaderInfo& info, const LabelImageView& labels) {
    Impl& s = *impl_;
    if (s.labelWriter == 0) {
        return false;
    }
    if (!wire::copyLabelImage(labels, *s.labelSample, s.labelPixels)) {
        s.labelsRejected.fetch_add(1, std::memory_order_relaxed);
        return false;
    }
    s.labelPixels = s.labelSample->width * s.labelSample->height;
    wire::setStamp(s.labelSample->header, info.captureRealtimeNs, info.sequence,
                   info.captureToPublishNs);
    const dds_return_t rc = dds_write(s.labelWriter, s.labelSample.get());
    (rc < 0 ? s.labelsFailed : s.labelsWritten).fetch_add(1, std::memory_order_relaxed);
    return rc >= 0;
}

bool Publisher::labelImageEnabled() const {
    return impl_->labelWriter != 0;
}

bool Publisher::sharedMemoryActive() const {
    return dds_is_shared_memory_available(impl_->mapWriter);
}

const std::string& Publisher::transportNote() const {
    return impl_->transport.note;
}

DuplicateSensor Publisher::checkDuplicateSensor(double waitS) {
    Impl& s = *impl_;
    if (s.healthWatchReader == 0) {
        return {};
    }
    constexpr double kMaxWaitS = 3600.0;
    const int64_t untilNs =
        monotonicNs() + static_cast<int64_t>(std::clamp(waitS, 0.0, kMaxWaitS) * kNsPerS);
    for (;;) {
        s.takeForeignHealth();
        s.forgetUnmatchedWriters();
        const int64_t leftNs = untilNs - monotonicNs();
        if (!s.duplicateWriters.empty() || leftNs <= 0) break;
        (void)dds_waitset_wait(s.healthWatchWaitset, nullptr, 0, leftNs);
    }
    DuplicateSensor out;
    out.writers = static_cast<uint32_t>(s.duplicateWriters.size());
    if (!s.duplicateWriters.empty()) {
        dds_builtintopic_endpoint_t* endpoint =
            dds_get_matched_publication_data(s.healthWatchReader, s.duplicateWriters.front());
        if (endpoint != nullptr) {
            out.writerGuid = guidText(endpoint->key);
            dds_builtintopic_free_endpoint(endpoint);
        }
    }
    return out;
}

const std::string& Publisher::duplicateWatchNote() const {
    return impl_->watchNote;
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
    out.obstaclesWritten = s.obstaclesWritten.load(std::memory_order_relaxed);
    out.obstaclesFailed = s.obstaclesFailed.load(std::memory_order_relaxed);
    out.obstacleSubscribers = s.obstacleEvents.matched.load();
    out.waterWritten = s.waterWritten.load(std::memory_order_relaxed);
    out.waterFailed = s.waterFailed.load(std::memory_order_relaxed);
    out.waterSubscribers = s.waterEvents.matched.load();
    out.labelImagesWritten = s.labelsWritten.load(std::memory_order_relaxed);
    out.labelImagesFailed = s.labelsFailed.load(std::memory_order_relaxed);
    out.labelImagesRejected = s.labelsRejected.load(std::memory_order_relaxed);
    out.labelImageSubscribers = s.labelEvents.matched.load();
    out.rosMarkersWritten = s.rosMarkersWritten.load(std::memory_order_relaxed);
    out.rosMarkersFailed = s.rosMarkersFailed.load(std::memory_order_relaxed);
    out.rosMarkerSubscribers = s.rosMarkerEvents.matched.load();
    return out;
}

}  // namespace canopy::dds
