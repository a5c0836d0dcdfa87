// Cyclone DDS wrappers: entity creation, QoS and error mapping.
#include "cyclone.h"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>

namespace canopy::dds::cyclone {

namespace {

// Every history in Canopy is KEEP_LAST 1: a planner wants the newest map,
// never a backlog, and a slow reader must not hold the writer back.
constexpr int32_t kHistoryDepth = 1;
// The map deadline allows one late frame before the reader hears about it.
constexpr double kDeadlineFramePeriods = 2.0;
// Deadline misses come in bursts (a stalled stage makes every frame late).
constexpr int32_t kDeadlineMissDepth = 32;
// rmw_qos_profile_default's history depth.
constexpr int32_t kRosDefaultDepth = 10;
// iceoryx 2.0's RouDi IPC channel (platform default on Linux).
constexpr const char* kRoudiSocketPath = "/tmp/roudi";
// Appended to CYCLONEDDS_URI (later sources override earlier ones).
// Cyclone 0.10 sizes the iceoryx queues from the KEEP_LAST depth (1 here).
constexpr const char* kShmOn =
    "<SharedMemory><Enable>true</Enable><LogLevel>warn</LogLevel></SharedMemory>";
constexpr const char* kShmOff = "<SharedMemory><Enable>false</Enable></SharedMemory>";

Result<dds_entity_t> checked(dds_entity_t entity, std::string_view what) {
    if (entity < 0) {
        return makeError(what, entity);
    }
    return entity;
}

}  // namespace

Error makeError(std::string_view what, dds_return_t rc) {
    return Error{"DDS: " + std::string(what) + " failed: " + dds_strretcode(rc) + " (" +
                 std::to_string(rc) + ")"};
}

Participant::~Participant() {
    reset();
}

Participant& Participant::operator=(Participant&& other) noexcept {
    if (this != &other) {
        reset();
        handle_ = other.handle_;
        other.handle_ = 0;
    }
    return *this;
}

void Participant::reset() {
    if (handle_ > 0) {
        dds_delete(handle_);  // nothing useful to do with an error at teardown
    }
    handle_ = 0;
}

dds_duration_t toDuration(double seconds) {
    if (!std::isfinite(seconds)) {
        return DDS_INFINITY;
    }
    return static_cast<dds_duration_t>(std::llround(seconds * 1e9));
}

QosPtr mapQos(double framePeriodS, double livelinessLeaseS, double maxBlockingS, bool deadline) {
    QosPtr qos(dds_create_qos());
    dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, toDuration(maxBlockingS));
    dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, kHistoryDepth);
    dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
    dds_qset_deadline(qos.get(),
                      deadline ? toDuration(kDeadlineFramePeriods * framePeriodS) : DDS_INFINITY);
    dds_qset_liveliness(qos.get(), DDS_LIVELINESS_AUTOMATIC, toDuration(livelinessLeaseS));
    return qos;
}

QosPtr healthQos(double maxBlockingS) {
    QosPtr qos(dds_create_qos());
    dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, toDuration(maxBlockingS));
    dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, kHistoryDepth);
    dds_qset_durability(qos.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
    return qos;
}

QosPtr deadlineMissQos(double maxBlockingS) {
    QosPtr qos(dds_create_qos());
    dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, toDuration(maxBlockingS));
    dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, kDeadlineMissDepth);
    dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
    return qos;
}

QosPtr rosDefaultQos(double maxBlockingS) {
    QosPtr qos(dds_create_qos());
    dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, toDuration(maxBlockingS));
    dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, kRosDefaultDepth);
    dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
    // ROS 2 (rmw_cyclonedds) reads XCDR1 only: never let Cyclone pick XCDR2.
    const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
    dds_qset_data_representation(qos.get(), 1, &xcdr1);
    return qos;
}

QosPtr rosLatchedQos(double maxBlockingS) {
    QosPtr qos = rosDefaultQos(maxBlockingS);
    dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 1);
    dds_qset_durability(qos.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
    return qos;
}

std::string deadlineMissTopicName(const std::string& prefix) {
    return prefix + "/deadline_miss";
}
std::string rosTopicName(const std::string& name) {
    // ROS 2 names are absolute ("/canopy/costmap") or relative to "/"; the
    // DDS name drops the leading slash either way.
    const bool absolute = !name.empty() && name.front() == '/';
    return "rt/" + (absolute ? name.substr(1) : name);
}

std::string mapTopicName(const std::string& prefix) {
    return prefix + "/terrain_map";
}
std::string healthTopicName(const std::string& prefix) {
    return prefix + "/health";
}

std::string obstaclesTopicName(const std::string& prefix) {
    return prefix + "/obstacles";
}
std::string waterTopicName(const std::string& prefix) {
    return prefix + "/water_bodies";
}
std::string labelImageTopicName(const std::string& prefix) {
    return prefix + "/label_image";
}

bool roudiRunning() {
    const int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        return false;
    }
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strncpy(address.sun_path, kRoudiSocketPath, sizeof(address.sun_path) - 1);
    const bool connected =
        connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) == 0;
    close(fd);
    return connected;
}

namespace {

// Creates the domain with shared memory on or off; an existing domain of
// this process (PRECONDITION_NOT_MET) is kept as it is.
Status createShmDomain(uint32_t domainId, bool enable) {
    const char* uri = std::getenv("CYCLONEDDS_URI");
    std::string config = uri != nullptr && uri[0] != '\0' ? std::string(uri) + "," : "";
    config += enable ? kShmOn : kShmOff;
    const dds_entity_t domain = dds_create_domain(domainId, config.c_str());
    if (domain < 0 && domain != DDS_RETCODE_PRECONDITION_NOT_MET) {
        return makeError("dds_create_domain(" + std::to_string(domainId) + ", shared memory)",
                         domain);
    }
    return Status::success();
}

}  // namespace

Result<Participant> createParticipant(uint32_t domainId, bool sharedMemory, Transport* transport) {
    if (sharedMemory) {
        const bool roudi = roudiRunning();
        if (Status created = createShmDomain(domainId, roudi); !created) {
            return created.error();
        }
        if (transport != nullptr) {
            transport->sharedMemory = roudi;
            transport->note = roudi ? ""
                                    : std::string("shared memory requested but iox-roudi is ") +
                                          "not running (" + kRoudiSocketPath +
                                          "): using the network (loopback) instead";
        }
    }
    const dds_entity_t handle = dds_create_participant(domainId, nullptr, nullptr);
    if (handle < 0) {
        return makeError("dds_create_participant(domain " + std::to_string(domainId) + ")", handle);
    }
    return Participant(handle);
}

Result<dds_entity_t> createTopic(dds_entity_t participant, const dds_topic_descriptor_t* descriptor,
                                 const std::string& name) {
    return checked(dds_create_topic(participant, descriptor, name.c_str(), nullptr, nullptr),
                   "dds_create_topic(" + name + ")");
}

Result<dds_entity_t> createWriter(dds_entity_t participant, dds_entity_t topic,
                                  const dds_qos_t* qos, const dds_listener_t* listener) {
    return checked(dds_create_writer(participant, topic, qos, listener), "dds_create_writer");
}

Result<dds_entity_t> createReader(dds_entity_t participant, dds_entity_t topic,
                                  const dds_qos_t* qos, const dds_listener_t* listener) {
    return checked(dds_create_reader(participant, topic, qos, listener), "dds_create_reader");
}

Result<dds_entity_t> createWaitset(dds_entity_t participant) {
    return checked(dds_create_waitset(participant), "dds_create_waitset");
}

Status attachReadCondition(dds_entity_t waitset, dds_entity_t reader) {
    const dds_entity_t condition = dds_create_readcondition(reader, DDS_ANY_STATE);
    if (condition < 0) {
        return makeError("dds_create_readcondition", condition);
    }
    const dds_return_t rc = dds_waitset_attach(waitset, condition, reader);
    if (rc < 0) {
        return makeError("dds_waitset_attach", rc);
    }
    return Status::success();
}

}  // namespace canopy::dds::cyclone
