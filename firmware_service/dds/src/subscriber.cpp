// Subscriber: readers with QoS matching the Publisher, a waitset, and event
// counters fed by Cyclone's listener threads.
#include "canopy/dds/subscriber.h"

#include <dds/ddsc/dds_loan_api.h>

#include <array>
#include <atomic>

#include "canopy/common/clock.h"
#include "cyclone.h"
#include "wire.h"

namespace canopy::dds {

namespace {

// Readers ask for nothing shorter than this from a writer, whatever it offers.
constexpr double kReaderMaxBlockingS = 0.1;
// Every Canopy wire type starts with its Header, so one filter serves all topics.
static_assert(offsetof(canopy_msg_TerrainMap, header) == 0 &&
              offsetof(canopy_msg_Health, header) == 0 &&
              offsetof(canopy_msg_DeadlineMiss, header) == 0 &&
              offsetof(canopy_msg_ObstacleList, header) == 0 &&
              offsetof(canopy_msg_WaterBodies, header) == 0 &&
              offsetof(canopy_msg_LabelImage, header) == 0);

// Written by Cyclone's listener threads, read by events() on any thread.
struct ReaderEvents {
    std::atomic<uint64_t> deadlineMissed{0};
    std::atomic<uint64_t> livelinessLost{0};
    std::atomic<uint64_t> livelinessGained{0};
    std::atomic<int32_t> alive{0};
    std::atomic<int32_t> matched{0};
    std::atomic<uint64_t> incompatibleQos{0};
};

void onDeadlineMissed(dds_entity_t /*reader*/, const dds_requested_deadline_missed_status_t status,
                      void* arg) {
    static_cast<ReaderEvents*>(arg)->deadlineMissed.fetch_add(
        static_cast<uint64_t>(status.total_count_change > 0 ? status.total_count_change : 1));
}

void onLivelinessChanged(dds_entity_t /*reader*/, const dds_liveliness_changed_status_t status,
                         void* arg) {
    auto& events = *static_cast<ReaderEvents*>(arg);
    events.alive.store(static_cast<int32_t>(status.alive_count));
    if (status.alive_count_change < 0) {
        events.livelinessLost.fetch_add(static_cast<uint64_t>(-status.alive_count_change));
    } else if (status.alive_count_change > 0) {
        events.livelinessGained.fetch_add(static_cast<uint64_t>(status.alive_count_change));
    }
}

void onSubscriptionMatched(dds_entity_t /*reader*/, const dds_subscription_matched_status_t status,
                           void* arg) {
    static_cast<ReaderEvents*>(arg)->matched.store(static_cast<int32_t>(status.current_count));
}

void onIncompatibleQos(dds_entity_t /*reader*/,
                       const dds_requested_incompatible_qos_status_t /*status*/, void* arg) {
    static_cast<ReaderEvents*>(arg)->incompatibleQos.fetch_add(1);
}

cyclone::ListenerPtr makeListener(ReaderEvents& events) {
    cyclone::ListenerPtr listener(dds_create_listener(&events));
    dds_lset_requested_deadline_missed(listener.get(), onDeadlineMissed);
    dds_lset_liveliness_changed(listener.get(), onLivelinessChanged);
    dds_lset_subscription_matched(listener.get(), onSubscriptionMatched);
    dds_lset_requested_incompatible_qos(listener.get(), onIncompatibleQos);
    return listener;
}

// Runs on Cyclone's receive thread for every incoming sample.
bool acceptSensor(const void* sample, void* arg) {
    return static_cast<const canopy_msg_Header*>(sample)->sensor_id ==
           *static_cast<const uint32_t*>(arg);
}

// A sample with variable-size members (the ROS 2 types): Cyclone allocates
// them on the first take and reuses them; freed here.
template <typename T>
struct OwnedSample {
    T sample{};
    const dds_topic_descriptor_t* descriptor;
    explicit OwnedSample(const dds_topic_descriptor_t* desc) : descriptor(desc) {}
    OwnedSample(const OwnedSample&) = delete;
    OwnedSample& operator=(const OwnedSample&) = delete;
    ~OwnedSample() { dds_sample_free(&sample, descriptor, DDS_FREE_CONTENTS); }
};

// Every reader, also the index of its waitset (WaitFor minus kAny).
enum class Topic : uint8_t {
    kMap,
    kHealth,
    kDeadlineMiss,
    kRosGrid,
    kObstacles,
    kWaterBodies,
    kLabelImage,
    kRosMarkers,
    kCount
};
constexpr size_t kTopicCount = static_cast<size_t>(Topic::kCount);
static_assert(static_cast<size_t>(WaitFor::kRosMarkers) == kTopicCount,
              "WaitFor is kAny followed by one entry per Topic");

constexpr size_t index(Topic topic) {
    return static_cast<size_t>(topic);
}

}  // namespace

struct Subscriber::Impl {
    // Declared before the participant: it is deleted first (see Publisher).
    std::array<ReaderEvents, kTopicCount> events;
    OwnedSample<nav_msgs_msg_dds__OccupancyGrid_> rosGrid{&nav_msgs_msg_dds__OccupancyGrid__desc};
    OwnedSample<visualization_msgs_msg_dds__MarkerArray_> rosMarkers{
        &visualization_msgs_msg_dds__MarkerArray__desc};
    uint32_t sensorFilter = 0;
    std::optional<Error> lastError;
    cyclone::Transport transport;

    std::unique_ptr<canopy_msg_TerrainMap> mapSample = std::make_unique<canopy_msg_TerrainMap>();
    std::unique_ptr<canopy_msg_Health> healthSample = std::make_unique<canopy_msg_Health>();
    std::unique_ptr<canopy_msg_DeadlineMiss> missSample =
        std::make_unique<canopy_msg_DeadlineMiss>();
    std::unique_ptr<canopy_msg_ObstacleList> obstacleSample =
        std::make_unique<canopy_msg_ObstacleList>();
    std::unique_ptr<canopy_msg_WaterBodies> waterSample =
        std::make_unique<canopy_msg_WaterBodies>();
    std::unique_ptr<canopy_msg_LabelImage> labelSample = std::make_unique<canopy_msg_LabelImage>();

    cyclone::Participant participant;
    std::array<dds_entity_t, kTopicCount> readers{};       // 0: not subscribed
    std::array<dds_entity_t, kTopicCount + 1> waitsets{};  // indexed by WaitFor

    Status open(const SubscriberConfig& config);
    Status openCanopyReaders(const SubscriberConfig& config);
    Status openReader(Topic topic, const dds_topic_descriptor_t* descriptor,
                      const std::string& name, const dds_qos_t* qos, bool filter);
    Status openWaitsets();
    // Takes one valid sample into `sample`; skips instance-state-only notifications.
    bool takeOne(dds_entity_t reader, void* sample, dds_sample_info_t& info);
    template <typename Out>
    void stampReceived(Out& out, const dds_sample_info_t& info) const {
        out.sourceTimestampNs = info.source_timestamp;
        out.receiveRealtimeNs = realtimeNs();
    }
};

Status Subscriber::Impl::openReader(Topic topic, const dds_topic_descriptor_t* descriptor,
                                    const std::string& name, const dds_qos_t* qos, bool filter) {
    auto created = cyclone::createTopic(participant.get(), descriptor, name);
    if (!created) {
        return created.error();
    }
    if (filter) {
        const dds_return_t rc = dds_set_topic_filter_and_arg(*created, acceptSensor, &sensorFilter);
        if (rc < 0) {
            return cyclone::makeError("dds_set_topic_filter_and_arg(" + name + ")", rc);
        }
    }
    auto reader = cyclone::createReader(participant.get(), *created, qos,
                                        makeListener(events[index(topic)]).get());
    if (!reader) {
        return reader.error();
    }
    readers[index(topic)] = *reader;
    return Status::success();
}

Status Subscriber::Impl::openCanopyReaders(const SubscriberConfig& config) {
    const bool filter = config.sensorId.has_value();
    const std::string& prefix = config.topicPrefix;
    const bool deadline = config.deadline && !transport.sharedMemory;
    const auto mapQos = cyclone::mapQos(config.framePeriodS, config.livelinessLeaseS,
                                        kReaderMaxBlockingS, deadline && !config.sharedMemory);
    const auto healthQos = cyclone::healthQos(kReaderMaxBlockingS);
    const auto missQos = cyclone::deadlineMissQos(kReaderMaxBlockingS);
    struct Entry {
        Topic topic;
        const dds_topic_descriptor_t* descriptor;
        std::string name;
        const dds_qos_t* qos;
    };
    const Entry entries[] = {
        {Topic::kMap, &canopy_msg_TerrainMap_desc, cyclone::mapTopicName(prefix), mapQos.get()},
        {Topic::kHealth, &canopy_msg_Health_desc, cyclone::healthTopicName(prefix),
         healthQos.get()},
        {Topic::kDeadlineMiss, &canopy_msg_DeadlineMiss_desc,
         cyclone::deadlineMissTopicName(prefix), missQos.get()},
        {Topic::kObstacles, &canopy_msg_ObstacleList_desc, cyclone::obstaclesTopicName(prefix),
         mapQos.get()},
        {Topic::kWaterBodies, &canopy_msg_WaterBodies_desc, cyclone::waterTopicName(prefix),
         mapQos.get()},
        {Topic::kLabelImage, &canopy_msg_LabelImage_desc, cyclone::labelImageTopicName(prefix),
         mapQos.get()},
    };
    for (const Entry& e : entries) {
        if (Status opened = openReader(e.topic, e.descriptor, e.name, e.qos, filter); !opened) {
            return opened;
        }
    }
    return Status::success();
}

Status Subscriber::Impl::open(const SubscriberConfig& config) {
    sensorFilter = config.sensorId.value_or(0);
    auto created = cyclone::createParticipant(config.domainId, config.sharedMemory, &transport);
    if (!created) {
        return created.error();
    }
    participant = std::move(created.value());
    if (Status opened = openCanopyReaders(config); !opened) {
        return opened;
    }
    const auto rosQos = cyclone::rosDefaultQos(kReaderMaxBlockingS);
    if (!config.rosGridTopic.empty()) {
        if (Status opened =
                openReader(Topic::kRosGrid, &nav_msgs_msg_dds__OccupancyGrid__desc,
                           cyclone::rosTopicName(config.rosGridTopic), rosQos.get(), false);
            !opened) {
            return opened;
        }
    }
    if (!config.rosObstacleTopic.empty()) {
        if (Status opened =
                openReader(Topic::kRosMarkers, &visualization_msgs_msg_dds__MarkerArray__desc,
                           cyclone::rosTopicName(config.rosObstacleTopic), rosQos.get(), false);
            !opened) {
            return opened;
        }
    }
    return openWaitsets();
}

// waitsets[0] (kAny) waits on every reader, waitsets[1 + topic] on one.
Status Subscriber::Impl::openWaitsets() {
    for (dds_entity_t& waitset : waitsets) {
        auto created = cyclone::createWaitset(participant.get());
        if (!created) {
            return created.error();
        }
        waitset = *created;
    }
    for (size_t topic = 0; topic < kTopicCount; ++topic) {
        if (readers[topic] == 0) {
            continue;
        }
        for (const size_t waitset : {size_t{0}, topic + 1}) {
            if (Status attached = cyclone::attachReadCondition(waitsets[waitset], readers[topic]);
                !attached) {
                return attached;
            }
        }
    }
    return Status::success();
}

bool Subscriber::Impl::takeOne(dds_entity_t reader, void* sample, dds_sample_info_t& info) {
    if (reader == 0) {
        return false;
    }
    void* samples[1] = {sample};
    for (;;) {
        const dds_return_t n = dds_take(reader, samples, &info, 1, 1);
        if (n < 0) {
            lastError = cyclone::makeError("dds_take", n);
            return false;
        }
        if (n == 0) {
            return false;
        }
        if (info.valid_data) {
            return true;
        }
    }
}

Result<std::unique_ptr<Subscriber>> Subscriber::create(const SubscriberConfig& config) {
    if (!(config.framePeriodS > 0.0) || !(config.livelinessLeaseS > 0.0)) {
        return Error{"DDS: frame period and liveliness lease must be positive"};
    }
    auto impl = std::make_unique<Impl>();
    if (Status opened = impl->open(config); !opened) {
        return opened.error();
    }
    return std::unique_ptr<Subscriber>(new Subscriber(std::move(impl)));
}

Subscriber::Subscriber(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Subscriber::~Subscriber() = default;

bool Subscriber::waitForData(int64_t timeoutNs, WaitFor what) {
    const dds_entity_t waitset = impl_->waitsets[static_cast<size_t>(what)];
    const dds_return_t n = dds_waitset_wait(waitset, nullptr, 0, timeoutNs);
    if (n < 0) {
        impl_->lastError = cyclone::makeError("dds_waitset_wait", n);
        return false;
    }
    return n > 0;
}

bool Subscriber::takeMap(ReceivedMap& out) {
    dds_sample_info_t info{};
    while (impl_->takeOne(impl_->readers[index(Topic::kMap)], impl_->mapSample.get(), info)) {
        if (wire::readMap(*impl_->mapSample, out.grid)) {
            wire::readHeader(impl_->mapSample->header, out.header);
            impl_->stampReceived(out, info);
            out.writerHandle = info.publication_handle;
            return true;
        }
    }
    return false;
}

bool Subscriber::takeHealth(ReceivedHealth& out) {
    dds_sample_info_t info{};
    if (!impl_->takeOne(impl_->readers[index(Topic::kHealth)], impl_->healthSample.get(), info)) {
        return false;
    }
    wire::readHeader(impl_->healthSample->header, out.header);
    wire::readHealth(*impl_->healthSample, out.health);
    impl_->stampReceived(out, info);
    return true;
}

bool Subscriber::takeDeadlineMiss(ReceivedDeadlineMiss& out) {
    dds_sample_info_t info{};
    if (!impl_->takeOne(impl_->readers[index(Topic::kDeadlineMiss)], impl_->missSample.get(),
                        info)) {
        return false;
    }
    wire::readDeadlineMiss(*impl_->missSample, out);
    impl_->stampReceived(out, info);
    return true;
}

bool Subscriber::takeRosGrid(ReceivedRosGrid& out) {
    dds_sample_info_t info{};
    if (!impl_->takeOne(impl_->readers[index(Topic::kRosGrid)], &impl_->rosGrid.sample, info)) {
        return false;
    }
    wire::readRosGrid(impl_->rosGrid.sample, out);
    impl_->stampReceived(out, info);
    return true;
}

bool Subscriber::takeObstacles(ReceivedObstacles& out) {
    dds_sample_info_t info{};
    if (!impl_->takeOne(impl_->readers[index(Topic::kObstacles)], impl_->obstacleSample.get(),
                        info)) {
        return false;
    }
    wire::readHeader(impl_->obstacleSample->header, out.header);
    wire::readObstacles(*impl_->obstacleSample, out.list);
    impl_->stampReceived(out, info);
    return true;
}

bool Subscriber::takeWaterBodies(ReceivedWaterBodies& out) {
    dds_sample_info_t info{};
    if (!impl_->takeOne(impl_->readers[index(Topic::kWaterBodies)], impl_->waterSample.get(),
                        info)) {
        return false;
    }
    wire::readHeader(impl_->waterSample->header, out.header);
    wire::readWaterBodies(*impl_->waterSample, out.water);
    impl_->stampReceived(out, info);
    return true;
}

bool Subscriber::takeLabelImage(ReceivedLabelImage& out) {
    dds_sample_info_t info{};
    while (
        impl_->takeOne(impl_->readers[index(Topic::kLabelImage)], impl_->labelSample.get(), info)) {
        if (wire::readLabelImage(*impl_->labelSample, out)) {
            wire::readHeader(impl_->labelSample->header, out.header);
            impl_->stampReceived(out, info);
            return true;
        }
    }
    return false;
}

bool Subscriber::takeRosMarkers(ReceivedRosMarkers& out) {
    dds_sample_info_t info{};
    if (!impl_->takeOne(impl_->readers[index(Topic::kRosMarkers)], &impl_->rosMarkers.sample,
                        info)) {
        return false;
    }
    wire::readMarkers(impl_->rosMarkers.sample, out);
    impl_->stampReceived(out, info);
    return true;
}

bool Subscriber::sharedMemoryActive() const {
    return dds_is_shared_memory_available(impl_->readers[index(Topic::kMap)]);
}

const std::string& Subscriber::transportNote() const {
    return impl_->transport.note;
}

SubscriberEvents Subscriber::events() const {
    const auto& e = impl_->events;
    const ReaderEvents& map = e[index(Topic::kMap)];
    SubscriberEvents out;
    out.deadlineMissed = map.deadlineMissed.load();
    out.livelinessLost = map.livelinessLost.load();
    out.livelinessGained = map.livelinessGained.load();
    out.aliveMapWriters = map.alive.load();
    out.matchedMapWriters = map.matched.load();
    out.matchedHealthWriters = e[index(Topic::kHealth)].matched.load();
    out.matchedDeadlineMissWriters = e[index(Topic::kDeadlineMiss)].matched.load();
    out.matchedRosGridWriters = e[index(Topic::kRosGrid)].matched.load();
    out.matchedObstacleWriters = e[index(Topic::kObstacles)].matched.load();
    out.matchedWaterWriters = e[index(Topic::kWaterBodies)].matched.load();
    out.matchedLabelImageWriters = e[index(Topic::kLabelImage)].matched.load();
    out.matchedRosMarkerWriters = e[index(Topic::kRosMarkers)].matched.load();
    out.obstacleDeadlineMissed = e[index(Topic::kObstacles)].deadlineMissed.load();
    for (const ReaderEvents& topic : e) {
        out.incompatibleQos += topic.incompatibleQos.load();
    }
    return out;
}

const std::optional<Error>& Subscriber::lastError() const {
    return impl_->lastError;
}

}  // namespace canopy::dds
