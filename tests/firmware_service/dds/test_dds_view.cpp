// Multi-process DDS tests: canopy-view as a child process against a
// publisher in this process, and a publisher child process that is killed.
// The test binary doubles as that publisher: `test_dds_view --child-publisher
// DOMAIN SENSOR` publishes maps at 15 Hz until it is killed.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "canopy/dds/publisher.h"
#include "canopy/dds/subscriber.h"
#include "canopy/test/dds_domains.h"
#include "child_process.h"
#include "dds_test_util.h"
#include "map_image.h"

extern char** environ;

namespace canopy::dds {
namespace {

using test::Child;
using test::makeGrid;
using test::readFile;
using test::receiveMap;
using test::waitUntil;

// Domain ids 170..179 belong to test_dds_view.
constexpr uint32_t kDomainRecord = canopy::test::domain::kViewRecord;
constexpr uint32_t kDomainSigterm = canopy::test::domain::kViewSigterm;
constexpr uint32_t kDomainKilled = canopy::test::domain::kViewKilled;
constexpr uint32_t kDomainSlowReader = canopy::test::domain::kViewSlowReader;
constexpr uint32_t kDomainDeadlineMiss = canopy::test::domain::kViewDeadlineMiss;
constexpr uint32_t kDomainAcks = canopy::test::domain::kViewAcks;
constexpr uint32_t kInvalidDomain = 300;

constexpr uint32_t kSensorId = 7;
constexpr uint32_t kOtherSensorId = 8;
constexpr int64_t kFramePeriodNs = kNsPerS / 15;
constexpr int64_t kChildTimeoutNs = 20 * kNsPerS;
constexpr int64_t kExitTimeoutNs = 5 * kNsPerS;
constexpr double kAckTimeoutS = 5.0 * test::kTimingScale;
constexpr int64_t kHealthPeriodNs = kNsPerS;
constexpr int kMaxMaps = 5;
constexpr int kLatencySamples = 15;
constexpr int64_t kPerceptionNs = 20 * kNsPerMs;  // pretended capture-to-publish time
constexpr double kLivelinessLeaseS = 1.0;
// Lease plus Cyclone's lease-check granularity and a loaded 2-core machine.
constexpr int64_t kLivelinessBoundNs = 3 * kNsPerS * test::kTimingScale;

std::filesystem::path freshDir(const std::string& name) {
    auto dir = std::filesystem::temp_directory_path() /
               ("canopy_dds_" + name + "_" + std::to_string(getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

std::vector<std::string> viewArgs(uint32_t domainId, std::vector<std::string> extra) {
    std::vector<std::string> args = {CANOPY_VIEW_PATH, "--domain", std::to_string(domainId)};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
}

DdsConfig publisherConfig(uint32_t domainId, uint32_t sensorId) {
    DdsConfig config;
    config.domainId = domainId;
    config.sensorId = sensorId;
    config.livelinessLeaseS = kLivelinessLeaseS;
    return config;
}

// Publishes at 15 Hz (maps) and 1 Hz (health) until `done` or the timeout.
// Map sequence numbers advance by `sequenceStep` (> 1 simulates lost maps).
void publishUntil(Publisher& pub, const std::function<bool()>& done, int64_t timeoutNs,
                  uint64_t sequenceStep = 1) {
    const auto grid = makeGrid();
    const int64_t deadlineNs = monotonicNs() + timeoutNs;
    int64_t nextHealthNs = 0;
    uint64_t sequence = 0;
    auto next = std::chrono::steady_clock::now();
    while (!done() && monotonicNs() < deadlineNs) {
        if (monotonicNs() >= nextHealthNs) {
            Health health;
            health.sourceState = SourceState::kRunning;
            health.framesPublished = sequence;
            pub.publishHealth(health);
            nextHealthNs = monotonicNs() + kHealthPeriodNs;
        }
        const int64_t captureNs = realtimeNs() - kPerceptionNs;
        pub.publishMap({captureNs, sequence, kPerceptionNs}, grid);
        sequence += sequenceStep;
        std::this_thread::sleep_until(next += std::chrono::nanoseconds(kFramePeriodNs));
    }
}

int countLines(const std::string& text) {
    return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

// Values of one CSV column (0-based), header line skipped.
std::vector<double> csvColumn(const std::string& csv, int column) {
    std::istringstream lines(csv);
    std::string line;
    std::getline(lines, line);
    std::vector<double> values;
    while (std::getline(lines, line)) {
        std::istringstream cells(line);
        std::string cell;
        for (int i = 0; i <= column && std::getline(cells, cell, ','); ++i) {
        }
        values.push_back(std::stod(cell));
    }
    return values;
}

// Value of `key=N` in canopy-view's final summary line, -1 if absent.
double summaryValue(const std::string& out, const std::string& key) {
    const size_t line = out.rfind("canopy-view: maps=");
    const size_t at = line == std::string::npos ? line : out.find(" " + key + "=", line);
    if (at == std::string::npos) {
        return -1.0;
    }
    return std::stod(out.substr(at + key.size() + 2));
}

TEST(DdsView, CanopyViewReceivesMapsAndSavesOutputs) {
    // Arrange
    const auto dir = freshDir("record");
    auto pub = Publisher::create(publisherConfig(kDomainRecord, kSensorId));
    auto other = Publisher::create(publisherConfig(kDomainRecord, kOtherSensorId));  // filtered out
    ASSERT_TRUE(pub.ok() && other.ok());
    auto sut = Child::spawn(
        viewArgs(kDomainRecord,
                 {"--sensor-id", std::to_string(kSensorId), "--max-maps", std::to_string(kMaxMaps),
                  "--duration-s", "20", "--output", (dir / "out").string()}),
        dir);
    ASSERT_TRUE(sut);

    // Act
    (*other)->publishMap({realtimeNs(), 0, 0}, makeGrid());
    constexpr uint64_t kSequenceStep = 2;  // one missing sequence number per map
    publishUntil(
        **pub, [&] { return sut->poll().has_value(); }, kChildTimeoutNs, kSequenceStep);
    const std::optional<int> exitCode = sut->waitExit(kExitTimeoutNs);

    // Assert
    ASSERT_EQ(exitCode, 0) << sut->err();
    const std::string out = sut->out();
    EXPECT_NE(out.find("canopy-view: maps=5 health="), std::string::npos) << out;
    EXPECT_GE(summaryValue(out, "health"), 1) << out;  // the TRANSIENT_LOCAL health got through
    EXPECT_EQ(summaryValue(out, "out_of_order"), 0) << out;
    EXPECT_EQ(summaryValue(out, "liveliness_lost"), 0) << out;
    EXPECT_GE(summaryValue(out, "ros_grids"), 1) << out;    // the ROS 2 cost layer too
    EXPECT_EQ(summaryValue(out, "interleaved"), 0) << out;  // one writer per sensor_id
    const int expectedPx = test::kGridCells * kMapImagePxPerCell;
    for (int i = 0; i < kMaxMaps; ++i) {
        char name[16];
        std::snprintf(name, sizeof(name), "%06d.png", i);
        const cv::Mat image = cv::imread((dir / "out" / "maps" / name).string());
        // The map at the top left, its colour key right of it and the scale
        // bar and caption below (map_image.h).
        EXPECT_GT(image.cols, expectedPx) << name;
        EXPECT_GT(image.rows, expectedPx) << name;
    }
    const std::string csv = readFile(dir / "out" / "received.csv");
    EXPECT_EQ(countLines(csv), 1 + kMaxMaps) << csv;
    constexpr int kSequenceColumn = 2;
    const std::vector<double> sequences = csvColumn(csv, kSequenceColumn);
    // Every step skips one number; a slow viewer (sanitizer build) also
    // loses whole maps by design (KEEP_LAST 1). Either way: gaps = holes.
    double expectedGaps = 0;
    for (size_t i = 1; i < sequences.size(); ++i) {
        expectedGaps += sequences[i] - sequences[i - 1] - 1;
    }
    EXPECT_GE(expectedGaps, static_cast<double>(kMaxMaps - 1));
    EXPECT_EQ(summaryValue(out, "gaps"), expectedGaps) << out << csv;
    constexpr int kSensorColumn = 1;
    for (const double sensor : csvColumn(csv, kSensorColumn)) {
        EXPECT_EQ(sensor, kSensorId) << "sensor " << kOtherSensorId << " must be filtered out";
    }
    const std::string health = readFile(dir / "out" / "health.json");
    EXPECT_NE(health.find("\"sensor_id\": 7"), std::string::npos) << health;
    EXPECT_NE(health.find("\"source_state\": \"running\""), std::string::npos) << health;
    constexpr int kCaptureToPublishColumn = 6;
    constexpr int kPublishToReceiveColumn = 7;
    for (const double us : csvColumn(csv, kCaptureToPublishColumn)) {
        EXPECT_EQ(us, static_cast<double>(kPerceptionNs / kNsPerUs));
    }
    for (const double us : csvColumn(csv, kPublishToReceiveColumn)) {
        EXPECT_GE(us, 0.0);  // same host clock: never before the write
    }
    std::filesystem::remove_all(dir);
}

TEST(DdsView, CanopyViewEndsCleanlyOnSigterm) {
    // Arrange
    const auto dir = freshDir("sigterm");
    auto pub = Publisher::create(publisherConfig(kDomainSigterm, kSensorId));
    ASSERT_TRUE(pub.ok());
    auto sut = Child::spawn(viewArgs(kDomainSigterm, {"--duration-s", "60", "--quiet"}), dir);
    ASSERT_TRUE(sut);
    ASSERT_TRUE(waitUntil([&] { return (*pub)->stats().mapSubscribers >= 1; }));

    // Act
    sut->signal(SIGTERM);
    const std::optional<int> exitCode = sut->waitExit(kExitTimeoutNs);

    // Assert
    EXPECT_EQ(exitCode, 0) << sut->err();
    EXPECT_NE(sut->out().find("canopy-view: maps=0 health=0 gaps=0"), std::string::npos)
        << sut->out();
    std::filesystem::remove_all(dir);
}

TEST(DdsView, CanopyViewCountsAndPrintsDeadlineMissEvents) {
    // Arrange
    constexpr int kMisses = 3;
    constexpr int kMapsToExit = 2;
    const auto dir = freshDir("deadline_miss");
    auto pub = Publisher::create(publisherConfig(kDomainDeadlineMiss, kSensorId));
    ASSERT_TRUE(pub.ok());
    auto sut = Child::spawn(viewArgs(kDomainDeadlineMiss, {"--duration-s", "20", "--max-maps",
                                                           std::to_string(kMapsToExit)}),
                            dir);
    ASSERT_TRUE(sut);
    ASSERT_TRUE(waitUntil([&] { return (*pub)->stats().deadlineMissSubscribers >= 1; }));

    // Act: the misses go out before any map and are acknowledged (so in the
    // view's reader cache, whenever its side of discovery completes) before
    // the first map, so the view has them before it stops.
    for (int i = 0; i < kMisses; ++i) {
        DeadlineMissInfo miss;
        miss.captureRealtimeNs = realtimeNs();
        miss.frameSequence = static_cast<uint64_t>(i);
        miss.stage = Stage::kGround;
        miss.latenessNs = 5 * kNsPerMs;
        miss.endToEndNs = kFramePeriodNs + miss.latenessNs;
        ASSERT_TRUE((*pub)->publishDeadlineMiss(miss));
    }
    ASSERT_TRUE((*pub)->waitForAcknowledgements(kAckTimeoutS));
    publishUntil(
        **pub, [&] { return sut->poll().has_value(); }, kChildTimeoutNs);
    const std::optional<int> exitCode = sut->waitExit(kExitTimeoutNs);

    // Assert
    ASSERT_EQ(exitCode, 0) << sut->err();
    const std::string out = sut->out();
    EXPECT_EQ(summaryValue(out, "deadline_miss_events"), kMisses) << out;
    EXPECT_NE(out.find("deadline miss sensor=7 frame=2 stage=ground late=5.000 ms"),
              std::string::npos)
        << out;
    std::filesystem::remove_all(dir);
}

TEST(DdsView, AcknowledgementWaitEndsOnlyOnceTheViewHasTheSample) {
    // Arrange
    constexpr double kStoppedWaitS = 0.3;
    const auto dir = freshDir("acks");
    auto pub = Publisher::create(publisherConfig(kDomainAcks, kSensorId));
    ASSERT_TRUE(pub.ok());
    auto sut = Child::spawn(viewArgs(kDomainAcks, {"--duration-s", "20", "--max-maps", "1"}), dir);
    ASSERT_TRUE(sut);
    ASSERT_TRUE(waitUntil([&] { return (*pub)->stats().deadlineMissSubscribers >= 1; }));
    DeadlineMissInfo miss;
    miss.captureRealtimeNs = realtimeNs();
    miss.frameSequence = 1;
    miss.latenessNs = 2 * kNsPerMs;

    // Act: the view's process is stopped, so it cannot acknowledge.
    ASSERT_TRUE(sut->stop());
    ASSERT_TRUE((*pub)->publishDeadlineMiss(miss));
    const bool ackedWhileStopped = (*pub)->waitForAcknowledgements(kStoppedWaitS);
    const bool checkedWhileStopped = (*pub)->waitForAcknowledgements(0.0) ||
                                     (*pub)->waitForAcknowledgements(-1.0) ||
                                     (*pub)->waitForAcknowledgements(std::nan(""));
    sut->signal(SIGCONT);
    const bool ackedAfterwards = (*pub)->waitForAcknowledgements(kAckTimeoutS);
    publishUntil(
        **pub, [&] { return sut->poll().has_value(); }, kChildTimeoutNs);
    const std::optional<int> exitCode = sut->waitExit(kExitTimeoutNs);

    // Assert
    EXPECT_FALSE(ackedWhileStopped);
    EXPECT_FALSE(checkedWhileStopped);  // no wait, and no undefined cast
    EXPECT_TRUE(ackedAfterwards);
    ASSERT_EQ(exitCode, 0) << sut->err();
    EXPECT_EQ(summaryValue(sut->out(), "deadline_miss_events"), 1) << sut->out();
    std::filesystem::remove_all(dir);
}

TEST(DdsView, CanopyViewFlagsTwoWritersInterleavingOneSensorId) {
    // Arrange: two publishers with one sensor_id (two daemons), maps taking turns.
    constexpr int kMaps = 10;
    const uint32_t domain = canopy::test::domain::kViewInterleaved;
    const auto dir = freshDir("interleaved");
    auto first = Publisher::create(publisherConfig(domain, kSensorId));
    auto second = Publisher::create(publisherConfig(domain, kSensorId));
    ASSERT_TRUE(first.ok() && second.ok());
    auto sut = Child::spawn(
        viewArgs(domain, {"--duration-s", "20", "--max-maps", std::to_string(kMaps)}), dir);
    ASSERT_TRUE(sut);
    ASSERT_TRUE(waitUntil([&] {
        return (*first)->stats().mapSubscribers >= 1 && (*second)->stats().mapSubscribers >= 1;
    }));

    // Act: the two take turns at 15 Hz until the view has its maps.
    const auto grid = makeGrid();
    const int64_t untilNs = monotonicNs() + kChildTimeoutNs;
    auto next = std::chrono::steady_clock::now();
    for (uint64_t i = 0; !sut->poll().has_value() && monotonicNs() < untilNs; ++i) {
        Publisher& pub = i % 2 == 0 ? **first : **second;
        pub.publishMap({realtimeNs(), i / 2, 0}, grid);
        std::this_thread::sleep_until(next += std::chrono::nanoseconds(kFramePeriodNs));
    }
    const std::optional<int> exitCode = sut->waitExit(kExitTimeoutNs);

    // Assert: the view saw the stream return to a writer it had before.
    ASSERT_EQ(exitCode, 0) << sut->err();
    EXPECT_GE(summaryValue(sut->out(), "interleaved"), 1) << sut->out();
    EXPECT_NE(sut->err().find("interleave"), std::string::npos) << sut->err();
    std::filesystem::remove_all(dir);
}

TEST(DdsView, CanopyViewFailsClearlyOnDdsError) {
    // Arrange
    const auto dir = freshDir("error");
    auto sut = Child::spawn(viewArgs(kInvalidDomain, {"--duration-s", "1"}), dir);
    ASSERT_TRUE(sut);

    // Act
    const std::optional<int> exitCode = sut->waitExit(kExitTimeoutNs);

    // Assert
    ASSERT_TRUE(exitCode.has_value());
    EXPECT_NE(*exitCode, 0);
    EXPECT_NE(sut->err().find("canopy-view: DDS: dds_create_participant"), std::string::npos)
        << sut->err();
    std::filesystem::remove_all(dir);
}

TEST(DdsView, CanopyViewRejectsBadArguments) {
    // Arrange
    constexpr int kExitUsage = 2;
    const auto dir = freshDir("usage");
    auto sut = Child::spawn({CANOPY_VIEW_PATH, "--max-maps", "-3"}, dir);
    ASSERT_TRUE(sut);

    // Act
    const std::optional<int> exitCode = sut->waitExit(kExitTimeoutNs);

    // Assert
    EXPECT_EQ(exitCode, kExitUsage);
    EXPECT_NE(sut->err().find("--max-maps"), std::string::npos) << sut->err();
    std::filesystem::remove_all(dir);
}

TEST(DdsView, KilledPublisherProcessTriggersLivelinessLostWithinBound) {
    // Arrange
    const auto dir = freshDir("killed");
    SubscriberConfig config;
    config.domainId = kDomainKilled;
    config.livelinessLeaseS = kLivelinessLeaseS;
    auto sub = Subscriber::create(config);
    ASSERT_TRUE(sub.ok());
    auto child = Child::spawn({"/proc/self/exe", "--child-publisher", std::to_string(kDomainKilled),
                               std::to_string(kSensorId)},
                              dir);
    ASSERT_TRUE(child);
    ReceivedMap received;
    ASSERT_TRUE(receiveMap(**sub, received, kChildTimeoutNs)) << child->err();
    ASSERT_EQ(received.header.sensorId, kSensorId);
    ASSERT_TRUE(waitUntil([&] { return (*sub)->events().aliveMapWriters == 1; }));
    std::vector<int64_t> latencyNs;  // measured on the way: another process, real loopback
    for (int i = 0; i < kLatencySamples && receiveMap(**sub, received); ++i) {
        latencyNs.push_back(received.receiveRealtimeNs - received.sourceTimestampNs);
    }
    std::sort(latencyNs.begin(), latencyNs.end());
    ASSERT_EQ(latencyNs.size(), static_cast<size_t>(kLatencySamples));
    std::printf(
        "map from another process over loopback: publish-to-receive p50 %.3f ms max %.3f ms (%d "
        "maps)\n",
        static_cast<double>(latencyNs[latencyNs.size() / 2]) / 1e6,
        static_cast<double>(latencyNs.back()) / 1e6, kLatencySamples);
    const uint64_t missedBefore = (*sub)->events().deadlineMissed;

    // Act: no goodbye, as in a crash.
    const int64_t killedNs = monotonicNs();
    child->signal(SIGKILL);
    const bool lost =
        waitUntil([&] { return (*sub)->events().livelinessLost >= 1; }, kLivelinessBoundNs);
    const int64_t detectNs = monotonicNs() - killedNs;

    // Assert
    EXPECT_TRUE(lost);
    EXPECT_GT((*sub)->events().deadlineMissed, missedBefore);
    std::printf("SIGKILLed publisher: liveliness lost after %.0f ms (lease %.1f s)\n",
                static_cast<double>(detectNs) / 1e6, kLivelinessLeaseS);
    std::filesystem::remove_all(dir);
}

std::vector<int64_t> publishBackToBack(Publisher& pub, int count) {
    const auto grid = makeGrid();
    std::vector<int64_t> callNs;
    for (int i = 0; i < count; ++i) {
        const int64_t startNs = monotonicNs();
        pub.publishMap({realtimeNs(), static_cast<uint64_t>(i), 0}, grid);
        callNs.push_back(monotonicNs() - startNs);
    }
    std::sort(callNs.begin(), callNs.end());
    return callNs;
}

TEST(DdsView, PublishIntoReaderThatNeverTakesOrIsStoppedStaysBounded) {
    // Arrange: a reader in another process that never takes (maps and the
    // ROS 2 grid, whose KEEP_LAST 10 keeps more unacknowledged data).
    constexpr int kMaps = 45;  // 3 s worth of maps at 15 Hz, back to back
    constexpr int64_t kMaxCallNs = kFramePeriodNs * test::kTimingScale;
    const auto dir = freshDir("slow");
    DdsConfig config = publisherConfig(kDomainSlowReader, kSensorId);
    auto sut = Publisher::create(config);
    ASSERT_TRUE(sut.ok());
    auto reader = Child::spawn(
        {"/proc/self/exe", "--child-subscriber", std::to_string(kDomainSlowReader)}, dir);
    ASSERT_TRUE(reader);
    ASSERT_TRUE(waitUntil([&] {
        return (*sut)->stats().mapSubscribers == 1 && (*sut)->stats().rosGridSubscribers == 1;
    })) << reader->err();

    // Act 1: the reader's DDS threads still acknowledge (KEEP_LAST 1 replaces).
    const std::vector<int64_t> idleNs = publishBackToBack(**sut, kMaps);
    const PublisherStats idle = (*sut)->stats();
    // Act 2: the reader process is frozen: nothing is acknowledged any more.
    reader->signal(SIGSTOP);
    const std::vector<int64_t> stoppedNs = publishBackToBack(**sut, kMaps);
    const PublisherStats stopped = (*sut)->stats();
    reader->signal(SIGCONT);

    // Assert
    EXPECT_EQ(idle.mapsFailed, 0u);
    EXPECT_LT(idleNs.back(), kMaxCallNs);
    EXPECT_LT(stoppedNs.back(), kMaxCallNs);
    EXPECT_EQ(stopped.mapsWritten + stopped.mapsFailed, static_cast<uint64_t>(2 * kMaps));
    EXPECT_EQ(stopped.rosGridsWritten + stopped.rosGridsFailed, static_cast<uint64_t>(2 * kMaps));
    std::printf("ROS 2 grid writes into the frozen reader: %llu of %d timed out\n",
                static_cast<unsigned long long>(stopped.rosGridsFailed - idle.rosGridsFailed),
                kMaps);
    std::printf(
        "reader never takes: publishMap p50 %.3f ms max %.3f ms; reader SIGSTOPped: p50 %.3f ms "
        "max %.3f ms, %lu of %d writes timed out\n",
        static_cast<double>(idleNs[idleNs.size() / 2]) / 1e6,
        static_cast<double>(idleNs.back()) / 1e6,
        static_cast<double>(stoppedNs[stoppedNs.size() / 2]) / 1e6,
        static_cast<double>(stoppedNs.back()) / 1e6,
        static_cast<unsigned long>(stopped.mapsFailed - idle.mapsFailed), kMaps);
    std::filesystem::remove_all(dir);
}

// Child mode: a reader that never takes (bounded, in case the parent died).
int runChildSubscriber(uint32_t domainId) {
    SubscriberConfig config;
    config.domainId = domainId;
    config.rosGridTopic = DdsConfig{}.rosGridTopic;
    auto sub = Subscriber::create(config);
    if (!sub) {
        std::fprintf(stderr, "%s\n", sub.error().message.c_str());
        return 1;
    }
    std::this_thread::sleep_for(std::chrono::nanoseconds(kChildTimeoutNs));
    return 0;
}

// Child mode: publish until killed (bounded, in case the parent died).
int runChildPublisher(uint32_t domainId, uint32_t sensorId) {
    auto pub = Publisher::create(publisherConfig(domainId, sensorId));
    if (!pub) {
        std::fprintf(stderr, "%s\n", pub.error().message.c_str());
        return 1;
    }
    publishUntil(
        **pub, [] { return false; }, kChildTimeoutNs);
    return 0;
}

}  // namespace
}  // namespace canopy::dds

int main(int argc, char** argv) {
    constexpr int kChildPublisherArgs = 4;   // --child-publisher DOMAIN SENSOR
    constexpr int kChildSubscriberArgs = 3;  // --child-subscriber DOMAIN
    if (argc == kChildPublisherArgs && std::strcmp(argv[1], "--child-publisher") == 0) {
        return canopy::dds::runChildPublisher(static_cast<uint32_t>(std::stoul(argv[2])),
                                              static_cast<uint32_t>(std::stoul(argv[3])));
    }
    if (argc == kChildSubscriberArgs && std::strcmp(argv[1], "--child-subscriber") == 0) {
        return canopy::dds::runChildSubscriber(static_cast<uint32_t>(std::stoul(argv[2])));
    }
    testing::InitGoogleTest(&argc, argv);
    return RUN_ALL_TESTS();
}
