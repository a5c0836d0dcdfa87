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
#include "child_process.h"
#include "dds_test_util.h"

namespace canopy::dds {
namespace {

using test::Child;
using test::makeGrid;
using test::waitUntil;

constexpr uint32_t kDomainRosGrid = 180;
constexpr uint32_t kDomainRosDisabled = 181;
constexpr uint32_t kDomainRosSubscriber = 182;
constexpr uint32_t kDomainRosAbsoluteName = 183;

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
            const int ours = grid.cost[static_cast<size_t>(row * kWidthCells + col)];
            mismatches += got.data[static_cast<size_t>(row + col * kHeightCells)] != ours;
        }
    }
    EXPECT_EQ(mismatches, 0);
    EXPECT_GE(sut.stats().rosGridsWritten, 1u);
    EXPECT_EQ(sut.stats().rosGridsFailed, 0u);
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
              grid.cost[static_cast<size_t>(row * kWidthCells + col)]);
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
