// The ROS 2 face of the cost layer: a ROS 2-shaped subscriber in another
// process (ros2-grid-probe, types from ros2/ros2_reference.idl, ROS 2
// default QoS, XCDR1 only) matches the Publisher's nav_msgs/OccupancyGrid
// writer and decodes what it sent. Domain ids 180..184 belong to this file.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "canopy/dds/publisher.h"
#include "canopy/dds/subscriber.h"
#include "canopy/test/dds_domains.h"
#include "child_process.h"
#include "dds_test_util.h"

namespace canopy::dds {
namespace {

using test::Child;
using test::makeGrid;
using test::waitUntil;

constexpr uint32_t kDomainRosGrid = canopy::test::domain::kRosGrid;
constexpr uint32_t kDomainRosDisabled = canopy::test::domain::kRosDisabled;
constexpr uint32_t kDomainRosSubscriber = canopy::test::domain::kRosSubscriber;
constexpr uint32_t kDomainRosAbsoluteName = canopy::test::domain::kRosAbsoluteName;
constexpr uint32_t kDomainRosMarkers = canopy::test::domain::kRosMarkers;
constexpr uint32_t kDomainRosMarkersSubscriber = canopy::test::domain::kRosMarkersSubscriber;
constexpr uint32_t kDomainRosMarkersDisabled = canopy::test::domain::kRosMarkersDisabled;

constexpr int64_t kFramePeriodNs = kNsPerS / 15;
constexpr int64_t kProbeTimeoutNs = 10 * kNsPerS * test::kTimingScale;
constexpr uint32_t kSensorId = 5;
constexpr const char* kFrameId = "base_link";
// A non-square grid, so a missing transpose or swapped width/height shows.
constexpr int kWidthCells = 120;   // along y
constexpr int kHeightCells = 200;  // along x
constexpr float kOriginXM = 0.5f;
constexpr float kOriginYM = -6.0f;
constexpr int64_t kCaptureRealtimeNs = 1'765'000'000'123'456'789;
constexpr unsigned kXcdr1LittleEndian = 0x0001;  // RTPS encapsulation CDR_LE

std::filesystem::path makeTempDir(const std::string& name) {
    const auto dir = std::filesystem::temp_directory_path() /
                     ("canopy_dds_" + name + "_" + std::to_string(getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

// ROS 2 visualization_msgs/Marker constants (Marker.msg).
constexpr int kCube = 1;
constexpr int kCylinder = 3;
constexpr int kDeleteAll = 3;
constexpr double kTrunkMarkerHeightM = 2.0;  // nominal, documented in docs/dds.md

ObstacleListInfo makeObstacleList() {
    ObstacleListInfo list;
    list.trunkCount = 1;
    list.trunks[0] = {/*xM=*/4.0f,          /*yM=*/-1.5f,          /*diameterM=*/0.3f,
                      /*rangeM=*/4.3f,
                      /*rangeSigmaM=*/0.2f, /*bearingDeg=*/-20.0f, /*tiltDeg=*/2.0f,
                      /*confidence=*/0.8f};
    list.obstacleCount = 1;
    list.obstacles[0] = {
        /*xM=*/6.05f,   /*yM=*/2.0f,     /*minXM=*/5.5f,      /*maxXM=*/6.5f,
        /*minYM=*/1.5f, /*maxYM=*/2.75f, /*maxHeightM=*/0.6f, /*cellCount=*/40};
    return list;
}

// One "marker ..." line of ros2-grid-probe --markers.
struct ProbedMarker {
    std::string ns;
    int id = 0;
    int type = 0;
    int action = 0;
    std::string frameId;
    int64_t stampSec = 0;
    int64_t stampNanosec = 0;
    double pose[7] = {};
    double scale[3] = {};
    double color[4] = {};
    int64_t lifetimeSec = 0;
    int64_t lifetimeNanosec = 0;
    std::string rest;  // the unused fields, as printed
};

std::vector<ProbedMarker> parseMarkers(const std::string& text, unsigned& encapsulation) {
    std::vector<ProbedMarker> out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
        std::istringstream fields(line);
        std::string key;
        fields >> key;
        if (key == "encapsulation") {
            fields >> std::hex >> encapsulation;
        } else if (key == "marker") {
            ProbedMarker m;
            std::string word;
            fields >> m.ns >> m.id >> m.type >> m.action >> m.frameId >> m.stampSec >>
                m.stampNanosec >> word;
            for (double& v : m.pose) fields >> v;
            fields >> word;
            for (double& v : m.scale) fields >> v;
            fields >> word;
            for (double& v : m.color) fields >> v;
            fields >> word >> m.lifetimeSec >> m.lifetimeNanosec >> word;
            std::getline(fields, m.rest);
            out.push_back(m);
        }
    }
    return out;
}

// What ros2-grid-probe printed, one field per line.
struct ProbedGrid {
    unsigned encapsulation = 0;
    uint32_t serialisedBytes = 0;
    std::string frameId;
    int64_t stampSec = 0;
    int64_t stampNanosec = 0;
    int64_t loadSec = 0;
    int64_t loadNanosec = 0;
    double resolution = 0.0;
    uint32_t width = 0;
    uint32_t height = 0;
    double position[3] = {};
    double orientation[4] = {};
    std::vector<int> data;
};

ProbedGrid parseProbe(const std::string& text) {
    ProbedGrid out;
    std::istringstream in(text);
    std::string key;
    while (in >> key) {
        if (key == "encapsulation") {
            in >> std::hex >> out.encapsulation >> std::dec;
        } else if (key == "serialised_bytes") {
            in >> out.serialisedBytes;
        } else if (key == "frame_id") {
            in >> out.frameId;
        } else if (key == "stamp") {
            in >> out.stampSec >> out.stampNanosec;
        } else if (key == "map_load_time") {
            in >> out.loadSec >> out.loadNanosec;
        } else if (key == "resolution") {
            in >> out.resolution;
        } else if (key == "size") {
            in >> out.width >> out.height;
        } else if (key == "origin") {
            for (double& v : out.position) in >> v;
            for (double& v : out.orientation) in >> v;
        } else if (key == "data") {
            size_t n = 0;
            in >> n;
            out.data.resize(n);
            for (int& v : out.data) in >> v;
        }
    }
    return out;
}

DdsConfig publisherConfig(uint32_t domainId) {
    DdsConfig config;
    config.domainId = domainId;
    config.sensorId = kSensorId;
    config.frameId = kFrameId;
    return config;
}

// Publishes `grid` at 15 Hz until the probe exits or the timeout passes.
std::optional<int> publishUntilExit(Publisher& pub, Child& probe, const algo::TerrainGrid& grid) {
    const int64_t deadlineNs = monotonicNs() + kProbeTimeoutNs;
    uint64_t sequence = 0;
    while (!probe.poll().has_value() && monotonicNs() < deadlineNs) {
        pub.publishMap({kCaptureRealtimeNs, sequence++, 0}, grid);
        std::this_thread::sleep_for(std::chrono::nanoseconds(kFramePeriodNs));
    }
    return probe.waitExit(kFramePeriodNs);
}

TEST(DdsRos2, Ros2ShapedSubscriberMatchesAndDecodesTheCostLayer) {
    const auto dir = makeTempDir("ros2_grid");
    auto created = Publisher::create(publisherConfig(kDomainRosGrid));
    ASSERT_TRUE(created.ok()) << created.error().message;
    Publisher& sut = **created;
    auto grid = makeGrid(0, kWidthCells, kHeightCells);
    grid.originXM = kOriginXM;
    grid.originYM = kOriginYM;
    const double timeoutS = static_cast<double>(kProbeTimeoutNs) / kNsPerS;
    auto probe = Child::spawn({CANOPY_ROS2_PROBE_PATH, std::to_string(kDomainRosGrid),
                               "rt/canopy/costmap", std::to_string(timeoutS)},
                              dir);
    ASSERT_TRUE(probe.has_value());

    const bool matched = waitUntil([&] { return sut.stats().rosGridSubscribers >= 1; });
    const std::optional<int> exitCode = publishUntilExit(sut, *probe, grid);

    ASSERT_TRUE(matched) << "publication never matched the ROS 2-shaped reader";
    ASSERT_EQ(exitCode, 0) << probe->err();
    const ProbedGrid got = parseProbe(probe->out());
    EXPECT_EQ(got.encapsulation, kXcdr1LittleEndian);
    std::printf("ROS 2 grid %dx%d: %u bytes serialised (XCDR1, with the 4-byte header)\n",
                kHeightCells, kWidthCells, got.serialisedBytes);
    EXPECT_EQ(got.frameId, kFrameId);
    EXPECT_EQ(got.stampSec, kCaptureRealtimeNs / kNsPerS);
    EXPECT_EQ(got.stampNanosec, kCaptureRealtimeNs % kNsPerS);
    EXPECT_EQ(got.loadSec, got.stampSec);
    EXPECT_FLOAT_EQ(static_cast<float>(got.resolution), test::kCellM);
    // ROS width runs along the map x axis = vehicle forward = our rows.
    EXPECT_EQ(got.width, static_cast<uint32_t>(kHeightCells));
    EXPECT_EQ(got.height, static_cast<uint32_t>(kWidthCells));
    EXPECT_FLOAT_EQ(static_cast<float>(got.position[0]), kOriginXM);
    EXPECT_FLOAT_EQ(static_cast<float>(got.position[1]), kOriginYM);
    EXPECT_EQ(got.position[2], 0.0);
    EXPECT_EQ(got.orientation[0], 0.0);
    EXPECT_EQ(got.orientation[1], 0.0);
    EXPECT_EQ(got.orientation[2], 0.0);
    EXPECT_EQ(got.orientation[3], 1.0);
    ASSERT_EQ(got.data.size(), grid.cost.size());
    int mismatches = 0;
    for (int row = 0; row < kHeightCells; ++row) {
        for (int col = 0; col < kWidthCells; ++col) {
            const int ours = grid.cost[static_cast<size_t>(grid.cellIndex(row, col))];
            mismatches += got.data[static_cast<size_t>(row + col * kHeightCells)] != ours;
        }
    }
    EXPECT_EQ(mismatches, 0);
    EXPECT_GE(sut.stats().rosGridsWritten, 1u);
    EXPECT_EQ(sut.stats().rosGridsFailed, 0u);
    std::filesystem::remove_all(dir);
}

TEST(DdsRos2, LatchedGridReachesANav2StaticLayerSubscriberThatJoinsLate) {
    // Arrange: dds.ros_grid_transient_local; one grid written before anyone listens.
    const auto dir = makeTempDir("ros2_latched");
    const uint32_t domain = canopy::test::domain::kRosGridLatched;
    DdsConfig config = publisherConfig(domain);
    config.rosGridTransientLocal = true;
    auto created = Publisher::create(config);
    ASSERT_TRUE(created.ok()) << created.error().message;
    Publisher& sut = **created;
    const auto grid = makeGrid(0, kWidthCells, kHeightCells);
    ASSERT_TRUE(sut.publishMap({kCaptureRealtimeNs, 0, 0}, grid));

    // Act: a reader with nav2's static-layer QoS (TRANSIENT_LOCAL, KEEP_LAST 1).
    const double timeoutS = static_cast<double>(kProbeTimeoutNs) / kNsPerS;
    auto probe = Child::spawn({CANOPY_ROS2_PROBE_PATH, std::to_string(domain), "rt/canopy/costmap",
                               std::to_string(timeoutS), "--transient-local"},
                              dir);
    ASSERT_TRUE(probe.has_value());
    const std::optional<int> exitCode = probe->waitExit(kProbeTimeoutNs + kNsPerS);

    // Assert: it got the one grid from the writer's cache, nothing written since.
    ASSERT_EQ(exitCode, 0) << probe->err();
    const ProbedGrid got = parseProbe(probe->out());
    EXPECT_EQ(got.stampSec, kCaptureRealtimeNs / kNsPerS);
    EXPECT_EQ(got.data.size(), grid.cost.size());
    EXPECT_EQ(sut.stats().rosGridsWritten, 1u);
    std::filesystem::remove_all(dir);
}

TEST(DdsRos2, DefaultVolatileGridDoesNotMatchANav2StaticLayerSubscriber) {
    // The issue this key answers: nav2 with its defaults receives nothing.
    constexpr double kProbeWaitS = 1.5;
    constexpr int kProbeExitTimeout = 3;  // ros2-grid-probe: nothing received
    const auto dir = makeTempDir("ros2_volatile_nav2");
    const uint32_t domain = canopy::test::domain::kRosGridVolatileNav2;
    auto created = Publisher::create(publisherConfig(domain));
    ASSERT_TRUE(created.ok()) << created.error().message;
    Publisher& sut = **created;
    const auto grid = makeGrid(0, kWidthCells, kHeightCells);
    auto probe = Child::spawn({CANOPY_ROS2_PROBE_PATH, std::to_string(domain), "rt/canopy/costmap",
                               std::to_string(kProbeWaitS), "--transient-local"},
                              dir);
    ASSERT_TRUE(probe.has_value());
    const std::optional<int> exitCode = publishUntilExit(sut, *probe, grid);
    EXPECT_EQ(exitCode, kProbeExitTimeout) << probe->err();
    EXPECT_EQ(sut.stats().rosGridSubscribers, 0);
    std::filesystem::remove_all(dir);
}

TEST(DdsRos2, EmptyTopicNameDisablesTheRosGrid) {
    DdsConfig config = publisherConfig(kDomainRosDisabled);
    config.rosGridTopic.clear();
    auto created = Publisher::create(config);
    ASSERT_TRUE(created.ok()) << created.error().message;
    Publisher& sut = **created;

    const bool written = sut.publishMap({kCaptureRealtimeNs, 0, 0}, makeGrid());

    EXPECT_TRUE(written);
    EXPECT_EQ(sut.stats().mapsWritten, 1u);
    EXPECT_EQ(sut.stats().rosGridsWritten, 0u);
}

TEST(DdsRos2, SubscriberReadsTheRosGridWhenAskedTo) {
    // Arrange
    auto created = Publisher::create(publisherConfig(kDomainRosSubscriber));
    ASSERT_TRUE(created.ok()) << created.error().message;
    Publisher& pub = **created;
    SubscriberConfig config;
    config.domainId = kDomainRosSubscriber;
    config.rosGridTopic = DdsConfig{}.rosGridTopic;
    auto sut = Subscriber::create(config);
    ASSERT_TRUE(sut.ok()) << sut.error().message;
    ASSERT_TRUE(waitUntil([&] {
        return pub.stats().rosGridSubscribers >= 1 && (*sut)->events().matchedRosGridWriters >= 1;
    }));
    auto grid = makeGrid(/*salt=*/9, kWidthCells, kHeightCells);
    grid.originXM = kOriginXM;
    grid.originYM = kOriginYM;

    // Act
    ASSERT_TRUE(pub.publishMap({kCaptureRealtimeNs, 0, 0}, grid));
    ReceivedRosGrid received;
    ASSERT_TRUE(waitUntil([&] { return (*sut)->takeRosGrid(received); }));

    // Assert
    EXPECT_EQ(received.stampRealtimeNs, kCaptureRealtimeNs);
    EXPECT_EQ(received.frameId, kFrameId);
    EXPECT_EQ(received.width, static_cast<uint32_t>(kHeightCells));
    EXPECT_EQ(received.height, static_cast<uint32_t>(kWidthCells));
    EXPECT_FLOAT_EQ(received.resolutionM, test::kCellM);
    EXPECT_FLOAT_EQ(static_cast<float>(received.originXM), kOriginXM);
    EXPECT_FLOAT_EQ(static_cast<float>(received.originYM), kOriginYM);
    ASSERT_EQ(received.data.size(), grid.cost.size());
    const int row = kHeightCells - 1;  // far corner: the last element of each layout
    const int col = kWidthCells - 2;
    EXPECT_EQ(received.data[static_cast<size_t>(row + col * kHeightCells)],
              grid.cost[static_cast<size_t>(grid.cellIndex(row, col))]);
    EXPECT_GE(received.receiveRealtimeNs, received.sourceTimestampNs);
}

TEST(DdsRos2, AbsoluteRosTopicNameMapsToTheSameDdsTopic) {
    // Arrange
    DdsConfig config = publisherConfig(kDomainRosAbsoluteName);
    config.rosGridTopic = "/canopy/costmap";
    auto sut = Publisher::create(config);
    ASSERT_TRUE(sut.ok()) << sut.error().message;
    SubscriberConfig subConfig;
    subConfig.domainId = kDomainRosAbsoluteName;
    subConfig.rosGridTopic = "canopy/costmap";

    // Act
    auto sub = Subscriber::create(subConfig);

    // Assert
    ASSERT_TRUE(sub.ok()) << sub.error().message;
    EXPECT_TRUE(waitUntil([&] { return (*sut)->stats().rosGridSubscribers >= 1; }));
}

}  // namespace
}  // namespace canopy::dds

namespace canopy::dds {
namespace {

TEST(DdsRos2, Ros2ShapedSubscriberMatchesAndDecodesTheObstacleMarkers) {
    // Arrange
    const auto dir = makeTempDir("ros2_markers");
    auto created = Publisher::create(publisherConfig(kDomainRosMarkers));
    ASSERT_TRUE(created.ok()) << created.error().message;
    Publisher& sut = **created;
    const double timeoutS = static_cast<double>(kProbeTimeoutNs) / kNsPerS;
    auto probe = Child::spawn({CANOPY_ROS2_PROBE_PATH, std::to_string(kDomainRosMarkers),
                               "rt/canopy/obstacle_markers", std::to_string(timeoutS), "--markers"},
                              dir);
    ASSERT_TRUE(probe.has_value());
    const ObstacleListInfo list = makeObstacleList();

    // Act
    const bool matched = waitUntil([&] { return sut.stats().rosMarkerSubscribers >= 1; });
    const int64_t deadlineNs = monotonicNs() + kProbeTimeoutNs;
    while (!probe->poll().has_value() && monotonicNs() < deadlineNs) {
        sut.publishObstacles({kCaptureRealtimeNs, 0, 0}, list);
        std::this_thread::sleep_for(std::chrono::nanoseconds(kFramePeriodNs));
    }

    // Assert
    ASSERT_TRUE(matched) << "publication never matched the ROS 2-shaped reader";
    ASSERT_EQ(probe->waitExit(kFramePeriodNs), 0) << probe->err();
    unsigned encapsulation = 0;
    const auto markers = parseMarkers(probe->out(), encapsulation);
    EXPECT_EQ(encapsulation, kXcdr1LittleEndian);
    ASSERT_EQ(markers.size(), 3u) << probe->out();
    EXPECT_EQ(markers[0].action, kDeleteAll);  // the previous frame's markers go first
    const ProbedMarker& trunk = markers[1];
    EXPECT_EQ(trunk.ns, "trunks");
    EXPECT_EQ(trunk.id, 0);
    EXPECT_EQ(trunk.type, kCylinder);
    EXPECT_EQ(trunk.action, 0);
    EXPECT_EQ(trunk.frameId, kFrameId);
    EXPECT_EQ(trunk.stampSec, kCaptureRealtimeNs / kNsPerS);
    EXPECT_EQ(trunk.stampNanosec, kCaptureRealtimeNs % kNsPerS);
    EXPECT_FLOAT_EQ(static_cast<float>(trunk.pose[0]), list.trunks[0].xM);
    EXPECT_FLOAT_EQ(static_cast<float>(trunk.pose[1]), list.trunks[0].yM);
    EXPECT_DOUBLE_EQ(trunk.pose[2], kTrunkMarkerHeightM / 2.0);
    EXPECT_EQ(trunk.pose[6], 1.0);  // identity orientation
    EXPECT_FLOAT_EQ(static_cast<float>(trunk.scale[0]), list.trunks[0].diameterM);
    EXPECT_FLOAT_EQ(static_cast<float>(trunk.scale[1]), list.trunks[0].diameterM);
    EXPECT_DOUBLE_EQ(trunk.scale[2], kTrunkMarkerHeightM);
    EXPECT_GT(trunk.color[3], 0.0);  // visible
    const int64_t lifetimeNs = trunk.lifetimeSec * kNsPerS + trunk.lifetimeNanosec;
    EXPECT_NEAR(static_cast<double>(lifetimeNs), 2.0 * static_cast<double>(kFramePeriodNs), 1e3);
    EXPECT_EQ(trunk.rest, " 0 0 0 - - 0 0 - - - 0 0");  // every other field empty
    const ProbedMarker& box = markers[2];
    const ObstacleInfo& o = list.obstacles[0];
    EXPECT_EQ(box.ns, "obstacles");
    EXPECT_EQ(box.type, kCube);
    EXPECT_FLOAT_EQ(static_cast<float>(box.pose[0]), (o.minXM + o.maxXM) / 2.0f);
    EXPECT_FLOAT_EQ(static_cast<float>(box.pose[1]), (o.minYM + o.maxYM) / 2.0f);
    EXPECT_FLOAT_EQ(static_cast<float>(box.pose[2]), o.maxHeightM / 2.0f);
    EXPECT_FLOAT_EQ(static_cast<float>(box.scale[0]), o.maxXM - o.minXM);
    EXPECT_FLOAT_EQ(static_cast<float>(box.scale[1]), o.maxYM - o.minYM);
    EXPECT_FLOAT_EQ(static_cast<float>(box.scale[2]), o.maxHeightM);
    EXPECT_EQ(sut.stats().rosMarkersFailed, 0u);
    std::filesystem::remove_all(dir);
}

TEST(DdsRos2, SubscriberReadsTheRosMarkersWhenAskedTo) {
    // Arrange
    auto created = Publisher::create(publisherConfig(kDomainRosMarkersSubscriber));
    ASSERT_TRUE(created.ok()) << created.error().message;
    Publisher& pub = **created;
    SubscriberConfig config;
    config.domainId = kDomainRosMarkersSubscriber;
    config.rosObstacleTopic = DdsConfig{}.rosObstacleTopic;
    auto sut = Subscriber::create(config);
    ASSERT_TRUE(sut.ok()) << sut.error().message;
    ASSERT_TRUE(waitUntil([&] { return (*sut)->events().matchedRosMarkerWriters >= 1; }));

    // Act
    ASSERT_TRUE(pub.publishObstacles({kCaptureRealtimeNs, 0, 0}, makeObstacleList()));
    ReceivedRosMarkers received;
    ASSERT_TRUE(waitUntil([&] { return (*sut)->takeRosMarkers(received); }));

    // Assert
    EXPECT_EQ(received.stampRealtimeNs, kCaptureRealtimeNs);
    EXPECT_EQ(received.frameId, kFrameId);
    ASSERT_EQ(received.markers.size(), 3u);
    EXPECT_EQ(received.markers[1].ns, "trunks");
    EXPECT_EQ(received.markers[1].type, kCylinder);
    EXPECT_EQ(received.markers[2].ns, "obstacles");
    EXPECT_EQ(received.markers[2].type, kCube);
}

TEST(DdsRos2, EmptyObstacleTopicNameDisablesTheMarkers) {
    // Arrange
    DdsConfig config = publisherConfig(kDomainRosMarkersDisabled);
    config.rosObstacleTopic.clear();
    auto created = Publisher::create(config);
    ASSERT_TRUE(created.ok()) << created.error().message;

    // Act
    const bool written =
        (*created)->publishObstacles({kCaptureRealtimeNs, 0, 0}, makeObstacleList());

    // Assert
    EXPECT_TRUE(written);
    EXPECT_EQ((*created)->stats().obstaclesWritten, 1u);
    EXPECT_EQ((*created)->stats().rosMarkersWritten, 0u);
}

}  // namespace
}  // namespace canopy::dds
