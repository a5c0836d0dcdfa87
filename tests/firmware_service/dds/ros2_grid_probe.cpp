// ros2-grid-probe: stands in for a ROS 2 node (rmw_cyclonedds) subscribing
// to nav_msgs/msg/OccupancyGrid (or, with --markers, to
// visualization_msgs/msg/MarkerArray). It knows nothing of Canopy: types from
// ros2/ros2_reference.idl, ROS 2 default QoS (RELIABLE, VOLATILE,
// KEEP_LAST 10) and XCDR1 only, as rmw_cyclonedds asks for. Takes one
// sample as serialised data, reports its encapsulation, decodes it and
// prints every field on stdout (parsed by test_dds_ros2).
//
// Usage: ros2-grid-probe DOMAIN TOPIC TIMEOUT_S [--markers]
// Exit: 0 a sample was printed; 1 DDS error; 2 usage; 3 no sample in time.
#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "canopy/tools/cli.h"  // the command line only: no Canopy types
#include "ros2_reference.h"

namespace {

constexpr int kExitDdsError = 1;
constexpr int kExitTimeout = 3;
constexpr int32_t kRosDefaultDepth = 10;
constexpr size_t kEncapsulationBytes = 4;  // RTPS encapsulation id + options
constexpr double kNsPerS = 1e9;

using Grid = nav_msgs_msg_dds__OccupancyGrid_;
using Markers = visualization_msgs_msg_dds__MarkerArray_;

// ROS 2 default QoS, or with `transientLocal` what nav2's static layer
// (map_subscribe_transient_local: true) and rviz's Map display ask for:
// RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1.
dds_qos_t* rosReaderQos(bool transientLocal) {
    dds_qos_t* qos = dds_create_qos();
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, transientLocal ? 1 : kRosDefaultDepth);
    dds_qset_durability(qos,
                        transientLocal ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
    const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
    dds_qset_data_representation(qos, 1, &xcdr1);
    return qos;
}

void printGrid(const Grid& grid, unsigned encapsulation, uint32_t serialisedBytes) {
    std::printf("encapsulation %04x\n", encapsulation);
    std::printf("serialised_bytes %u\n", serialisedBytes);
    std::printf("frame_id %s\n", grid.header.frame_id != nullptr ? grid.header.frame_id : "");
    std::printf("stamp %d %u\n", grid.header.stamp.sec, grid.header.stamp.nanosec);
    std::printf("map_load_time %d %u\n", grid.info.map_load_time.sec,
                grid.info.map_load_time.nanosec);
    std::printf("resolution %.9g\n", static_cast<double>(grid.info.resolution));
    std::printf("size %u %u\n", grid.info.width, grid.info.height);
    const auto& pose = grid.info.origin;
    std::printf("origin %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n", pose.position.x, pose.position.y,
                pose.position.z, pose.orientation.x, pose.orientation.y, pose.orientation.z,
                pose.orientation.w);
    std::printf("data %u", grid.data._length);
    for (uint32_t i = 0; i < grid.data._length; ++i) {
        std::printf(" %d", grid.data._buffer[i]);
    }
    std::printf("\n");
}

const char* text(const char* s) {
    return s != nullptr && s[0] != '\0' ? s : "-";
}

// One line per marker: the fields Canopy sets, then the sizes of the rest.
void printMarkers(const Markers& array, unsigned encapsulation, uint32_t serialisedBytes) {
    std::printf("encapsulation %04x\n", encapsulation);
    std::printf("serialised_bytes %u\n", serialisedBytes);
    std::printf("markers %u\n", array.markers._length);
    for (uint32_t i = 0; i < array.markers._length; ++i) {
        const auto& m = array.markers._buffer[i];
        std::printf(
            "marker %s %d %d %d %s %d %u pose %.9g %.9g %.9g %.9g %.9g %.9g %.9g scale %.9g %.9g "
            "%.9g color %.9g %.9g %.9g %.9g lifetime %d %u rest %d %u %u %s %s %u %u %s %s %s %u "
            "%d\n",
            text(m.ns), m.id, m.type, m.action, text(m.header.frame_id), m.header.stamp.sec,
            m.header.stamp.nanosec, m.pose.position.x, m.pose.position.y, m.pose.position.z,
            m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w,
            m.scale.x, m.scale.y, m.scale.z, static_cast<double>(m.color.r),
            static_cast<double>(m.color.g), static_cast<double>(m.color.b),
            static_cast<double>(m.color.a), m.lifetime.sec, m.lifetime.nanosec,
            m.frame_locked ? 1 : 0, m.points._length, m.colors._length, text(m.texture_resource),
            text(m.texture.format), m.texture.data._length, m.uv_coordinates._length, text(m.text),
            text(m.mesh_resource), text(m.mesh_file.filename), m.mesh_file.data._length,
            m.mesh_use_embedded_materials ? 1 : 0);
    }
}

// Takes one sample as serdata: the first bytes are its encapsulation
// (0x0001 CDR_LE = XCDR1, 0x0007/0x0009 = XCDR2). Returns false if none.
bool takeOne(dds_entity_t reader, bool markers) {
    ddsi_serdata* serdata = nullptr;
    dds_sample_info_t info{};
    if (dds_takecdr(reader, &serdata, 1, &info, DDS_ANY_STATE) != 1) {
        return false;
    }
    bool printed = false;
    if (info.valid_data) {
        unsigned char header[kEncapsulationBytes] = {};
        ddsi_serdata_to_ser(serdata, 0, kEncapsulationBytes, header);
        const unsigned encapsulation = (static_cast<unsigned>(header[0]) << 8) | header[1];
        const dds_topic_descriptor_t* desc = markers
                                                 ? &visualization_msgs_msg_dds__MarkerArray__desc
                                                 : &nav_msgs_msg_dds__OccupancyGrid__desc;
        void* sample = dds_alloc(desc->m_size);
        if (ddsi_serdata_to_sample(serdata, sample, nullptr, nullptr)) {
            if (markers) {
                printMarkers(*static_cast<Markers*>(sample), encapsulation,
                             ddsi_serdata_size(serdata));
            } else {
                printGrid(*static_cast<Grid*>(sample), encapsulation, ddsi_serdata_size(serdata));
            }
            printed = true;
        }
        dds_sample_free(sample, desc, DDS_FREE_ALL);
    }
    ddsi_serdata_unref(serdata);
    return printed;
}

int run(uint32_t domainId, const char* topicName, double timeoutS, bool markers,
        bool transientLocal) {
    const dds_entity_t participant = dds_create_participant(domainId, nullptr, nullptr);
    if (participant < 0) {
        return kExitDdsError;
    }
    const dds_entity_t topic =
        dds_create_topic(participant,
                         markers ? &visualization_msgs_msg_dds__MarkerArray__desc
                                 : &nav_msgs_msg_dds__OccupancyGrid__desc,
                         topicName, nullptr, nullptr);
    dds_qos_t* qos = rosReaderQos(transientLocal);
    const dds_entity_t reader = dds_create_reader(participant, topic, qos, nullptr);
    dds_delete_qos(qos);
    const dds_entity_t waitset = dds_create_waitset(participant);
    const dds_entity_t condition = dds_create_readcondition(reader, DDS_ANY_STATE);
    if (topic < 0 || reader < 0 || waitset < 0 || condition < 0 ||
        dds_waitset_attach(waitset, condition, reader) < 0) {
        dds_delete(participant);
        return kExitDdsError;
    }
    const dds_time_t deadline = dds_time() + static_cast<dds_duration_t>(timeoutS * kNsPerS);
    int result = kExitTimeout;
    while (result == kExitTimeout && dds_time() < deadline) {
        dds_waitset_wait_until(waitset, nullptr, 0, deadline);
        if (takeOne(reader, markers)) {
            result = 0;
        }
    }
    std::fflush(stdout);
    dds_delete(participant);
    return result;
}

}  // namespace

int main(int argc, char** argv) {
    canopy::tools::CommandLine cli(
        "ros2-grid-probe",
        "usage: ros2-grid-probe DOMAIN TOPIC TIMEOUT_S [--markers] [--transient-local]\n",
        "Waits for one ROS 2 OccupancyGrid (or MarkerArray) sample on "
        "rt/TOPIC with the ROS 2 reference types and prints it.");
    CLI::App& app = cli.app();
    uint32_t domainId = 0;  // set by the required DOMAIN argument
    std::string topic;
    double timeoutS = 0.0;
    bool markers = false;
    bool transientLocal = false;
    app.add_option("DOMAIN", domainId, "DDS domain")->required()->check(canopy::tools::kUnsigned);
    app.add_option("TOPIC", topic, "ROS 2 topic name, without rt/")->required();
    app.add_option("TIMEOUT_S", timeoutS, "give up after this many seconds")->required();
    app.add_flag("--markers", markers, "read a visualization_msgs/MarkerArray instead");
    app.add_flag("--transient-local", transientLocal,
                 "subscribe as nav2's static layer does: TRANSIENT_LOCAL, KEEP_LAST 1");
    if (auto exit = cli.parse(argc, argv)) return *exit;
    return run(domainId, topic.c_str(), timeoutS, markers, transientLocal);
}
