// Subscriber: readers with QoS matching the Publisher, a waitset, and event
// counters fed by Cyclone's listener threads.
#include "canopy/dds/subscriber.h"

#include <array>
#include <atomic>

#include "canopy/common/clock.h"
#include "cyclone.h"
#include "wire.h"

namespace canopy::dds {

namespace {

// Readers ask for nothing shorter than this from a writer, whatever it offers.
constexpr double kReaderMaxBlockingS = 0.1;
// Both wire types start with their Header, so one filter serves both topics.
static_assert(offsetof(canopy_msg_TerrainMap, header) == 0 &&
              offsetof(canopy_msg_Health, header) == 0 &&
              offsetof(canopy_msg_DeadlineMiss, header) == 0);
constexpr size_t kWaitForCount = 5;  // entries of WaitFor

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

// The ROS 2 grid sample: Cyclone allocates its string and sequence on the
// first take and reuses them; freed here.
struct RosGridSample {
    nav_msgs_msg_dds__OccupancyGrid_ sample{};
    RosGridSample() = default;
    RosGridSample(const RosGridSample&) = delete;
    RosGridSample& operator=(const RosGridSample&) = delete;
    ~RosGridSample() {
        dds_sample_free(&sample, &nav_msgs_msg_dds__OccupancyGrid__desc, DDS_FREE_CONTENTS);
    }
};

}  // namespace

struct Subscriber::Impl {
    // Declared before the participant: it is deleted first (see Publisher).
    ReaderEvents mapEvents;
    ReaderEvents healthEvents;
    ReaderEvents missEvents;
    ReaderEvents rosGridEvents;
    RosGridSample rosGrid;
    uint32_t sensorFilter = 0;
    std::optional<Error> lastError;

    std::unique_ptr<canopy_msg_TerrainMap> mapSample = std::make_unique<canopy_msg_TerrainMap>();
    std::unique_ptr<canopy_msg_Health> healthSample = std::make_unique<canopy_msg_Health>();
    std::unique_ptr<canopy_msg_DeadlineMiss> missSample =
        std::make_unique<canopy_msg_DeadlineMiss>();

    cyclone::Participant participant;
    dds_entity_t mapReader = 0;
    dds_entity_t healthReader = 0;
    dds_entity_t missReader = 0;
    dds_entity_t rosGridReader = 0;                      // 0: not subscribed
    std::array<dds_entity_t, kWaitForCount> waitsets{};  // indexed by WaitFor

    Status open(const SubscriberConfig& config);
    Status openDeadlineMissReader(const SubscriberConfig& config);
    Status openRosGridReader(const std::string& rosTopic);
    Status openWaitsets();
    Result<dds_entity_t> openTopic(const dds_topic_descriptor_t* descriptor,
                                   const std::string& name, bool filter);
    // Takes one valid sample into `sample`; skips instance-state-only notifications.
    bool takeOne(dds_entity_t reader, void* sample, dds_sample_info_t& info);
};

Result<dds_entity_t> Subscriber::Impl::openTopic(const dds_topic_descriptor_t* descriptor,
                                                 const std::string& name, bool filter) {
    auto topic = cyclone::createTopic(participant.get(), descriptor, name);
    if (topic && filter) {
        const dds_return_t rc = dds_set_topic_filter_and_arg(*topic, acceptSensor, &sensorFilter);
        if (rc < 0) {
            return cyclone::makeError("dds_set_topic_filter_and_arg(" + name + ")", rc);
        }
    }
    return topic;
}

Status Subscriber::Impl::open(const SubscriberConfig& config) {
    sensorFilter = config.sensorId.value_or(0);
    auto created = cyclone::createParticipant(config.domainId);
    if (!created) {
        return created.error();
    }
    participant = std::move(created.value());
    const bool filter = config.sensorId.has_value();
    auto mapTopic =
        openTopic(&canopy_msg_TerrainMap_desc, cyclone::mapTopicName(config.topicPrefix), filter);
    if (!mapTopic) {
        return mapTopic.error();
    }
    auto healthTopic =
        openTopic(&canopy_msg_Health_desc, cyclone::healthTopicName(config.topicPrefix), filter);
    if (!healthTopic) {
        return healthTopic.error();
    }
    const auto mapQos =
        cyclone::mapQos(config.framePeriodS, config.livelinessLeaseS, kReaderMaxBlockingS);
    auto reader = cyclone::createReader(participant.get(), *mapTopic, mapQos.get(),
                                        makeListener(mapEvents).get());
    if (!reader) {
        return reader.error();
    }
    mapReader = *reader;
    const auto healthQos = cyclone::healthQos(kReaderMaxBlockingS);
    reader = cyclone::createReader(participant.get(), *healthTopic, healthQos.get(),
                                   makeListener(healthEvents).get());
    if (!reader) {
        return reader.error();
    }
    healthReader = *reader;
    if (Status opened = openDeadlineMissReader(config); !opened) {
        return opened;
    }
    if (!config.rosGridTopic.empty()) {
        if (Status opened = openRosGridReader(config.rosGridTopic); !opened) {
            return opened;
        }
    }
    return openWaitsets();
}

Status Subscriber::Impl::openRosGridReader(const std::string& rosTopic) {
    auto topic = cyclone::createTopic(participant.get(), &nav_msgs_msg_dds__OccupancyGrid__desc,
                                      cyclone::rosTopicName(rosTopic));
    if (!topic) {
        return topic.error();
    }
    const auto qos = cyclone::rosDefaultQos(kReaderMaxBlockingS);
    auto reader = cyclone::createReader(participant.get(), *topic, qos.get(),
                                        makeListener(rosGridEvents).get());
    if (!reader) {
        return reader.error();
    }
    rosGridReader = *reader;
    return Status::success();
}

Status Subscriber::Impl::openDeadlineMissReader(const SubscriberConfig& config) {
    auto topic =
        openTopic(&canopy_msg_DeadlineMiss_desc, cyclone::deadlineMissTopicName(config.topicPrefix),
                  config.sensorId.has_value());
    if (!topic) {
        return topic.error();
    }
    const auto qos = cyclone::deadlineMissQos(kReaderMaxBlockingS);
    auto reader =
        cyclone::createReader(participant.get(), *topic, qos.get(), makeListener(missEvents).get());
    if (!reader) {
        return reader.error();
    }
    missReader = *reader;
    return Status::success();
}

Status Subscriber::Impl::openWaitsets() {
    for (dds_entity_t& waitset : waitsets) {
        auto created = cyclone::createWaitset(participant.get());
        if (!created) {
            return created.error();
        }
        waitset = *created;
    }
    const auto any = static_cast<size_t>(WaitFor::kAny);
    const auto map = static_cast<size_t>(WaitFor::kMap);
    const auto health = static_cast<size_t>(WaitFor::kHealth);
    const auto miss = static_cast<size_t>(WaitFor::kDeadlineMiss);
    for (const auto& [index, reader] :
         {std::pair{any, mapReader}, std::pair{any, healthReader}, std::pair{any, missReader},
          std::pair{map, mapReader}, std::pair{health, healthReader},
          std::pair{miss, missReader}}) {
        if (Status attached = cyclone::attachReadCondition(waitsets[index], reader); !attached) {
            return attached;
        }
    }
    if (rosGridReader == 0) {
        return Status::success();
    }
    for (const size_t index : {any, static_cast<size_t>(WaitFor::kRosGrid)}) {
        if (Status attached = cyclone::attachReadCondition(waitsets[index], rosGridReader);
            !attached) {
            return attached;
        }
    }
    return Status::success();
}

bool Subscriber::Impl::takeOne(dds_entity_t reader, void* sample, dds_sample_info_t& info) {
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
    while (impl_->takeOne(impl_->mapReader, impl_->mapSample.get(), info)) {
        if (wire::readMap(*impl_->mapSample, out.grid)) {
            wire::readHeader(impl_->mapSample->header, out.header);
            out.sourceTimestampNs = info.source_timestamp;
            out.receiveRealtimeNs = realtimeNs();
            return true;
        }
    }
    return false;
}

bool Subscriber::takeHealth(ReceivedHealth& out) {
    dds_sample_info_t info{};
    if (!impl_->takeOne(impl_->healthReader, impl_->healthSample.get(), info)) {
        return false;
    }
    wire::readHeader(impl_->healthSample->header, out.header);
    wire::readHealth(*impl_->healthSample, out.health);
    out.sourceTimestampNs = info.source_timestamp;
    out.receiveRealtimeNs = realtimeNs();
    return true;
}

bool Subscriber::takeDeadlineMiss(ReceivedDeadlineMiss& out) {
    dds_sample_info_t info{};
    if (!impl_->takeOne(impl_->missReader, impl_->missSample.get(), info)) {
        return false;
    }
    wire::readDeadlineMiss(*impl_->missSample, out);
    out.sourceTimestampNs = info.source_timestamp;
    out.receiveRealtimeNs = realtimeNs();
    return true;
}

bool Subscriber::takeRosGrid(ReceivedRosGrid& out) {
    dds_sample_info_t info{};
    if (impl_->rosGridReader == 0 ||
        !impl_->takeOne(impl_->rosGridReader, &impl_->rosGrid.sample, info)) {
        return false;
    }
    wire::readRosGrid(impl_->rosGrid.sample, out);
    out.sourceTimestampNs = info.source_timestamp;
    out.receiveRealtimeNs = realtimeNs();
    return true;
}

SubscriberEvents Subscriber::events() const {
    const Impl& s = *impl_;
    SubscriberEvents out;
    out.deadlineMissed = s.mapEvents.deadlineMissed.load();
    out.livelinessLost = s.mapEvents.livelinessLost.load();
    out.livelinessGained = s.mapEvents.livelinessGained.load();
    out.aliveMapWriters = s.mapEvents.alive.load();
    out.matchedMapWriters = s.mapEvents.matched.load();
    out.matchedHealthWriters = s.healthEvents.matched.load();
    out.matchedDeadlineMissWriters = s.missEvents.matched.load();
    out.matchedRosGridWriters = s.rosGridEvents.matched.load();
    out.incompatibleQos = s.mapEvents.incompatibleQos.load() +
                          s.healthEvents.incompatibleQos.load() +
                          s.missEvents.incompatibleQos.load();
    return out;
}

const std::optional<Error>& Subscriber::lastError() const {
    return impl_->lastError;
}

}  // namespace canopy::dds
