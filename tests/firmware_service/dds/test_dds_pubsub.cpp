// Publisher/Subscriber over real Cyclone DDS on loopback, in one process.
// Every test uses its own domain id: ctest may run them in parallel.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include "canopy/dds/publisher.h"
#include "canopy/dds/subscriber.h"
#include "canopy/test/dds_domains.h"
#include "dds_test_util.h"

namespace canopy::dds {
namespace {

using test::makeGrid;
using test::receiveHealth;
using test::receiveMap;
using test::waitUntil;

// Domain ids 150..169 belong to test_dds_pubsub (170..179: test_dds_view).
constexpr uint32_t kDomainMapRoundTrip = canopy::test::domain::kMapRoundTrip;
constexpr uint32_t kDomainHealthRoundTrip = canopy::test::domain::kHealthRoundTrip;
constexpr uint32_t kDomainLateJoiner = canopy::test::domain::kLateJoiner;
constexpr uint32_t kDomainTwoSensors = canopy::test::domain::kTwoSensors;
constexpr uint32_t kDomainDestroyed = canopy::test::domain::kDestroyed;
constexpr uint32_t kDomainSilent = canopy::test::domain::kSilent;
constexpr uint32_t kDomainLatency = canopy::test::domain::kLatency;
constexpr uint32_t kDomainReject = canopy::test::domain::kReject;
constexpr uint32_t kDomainIncompatible = canopy::test::domain::kIncompatible;
constexpr uint32_t kDomainDeadlineMiss = canopy::test::domain::kPubsubDeadlineMiss;
constexpr uint32_t kDomainDeadlineMissBurst = canopy::test::domain::kPubsubDeadlineMissBurst;

constexpr double kFramePeriodS = 1.0 / 15;
constexpr int64_t kFramePeriodNs = kNsPerS / 15;
constexpr uint32_t kSensorA = 11;
constexpr uint32_t kSensorB = 22;

DdsConfig publisherConfig(uint32_t domainId, uint32_t sensorId = kSensorA) {
    DdsConfig config;
    config.domainId = domainId;
    config.sensorId = sensorId;
    config.frameId = "base_link";
    config.framePeriodS = kFramePeriodS;
    return config;
}

SubscriberConfig subscriberConfig(uint32_t domainId,
                                  std::optional<uint32_t> sensorId = std::nullopt) {
    SubscriberConfig config;
    config.domainId = domainId;
    config.sensorId = sensorId;
    config.framePeriodS = kFramePeriodS;
    return config;
}

std::unique_ptr<Publisher> makePublisher(const DdsConfig& config) {
    auto created = Publisher::create(config);
    EXPECT_TRUE(created.ok()) << (created.ok() ? "" : created.error().message);
    return created.ok() ? std::move(created.value()) : nullptr;
}

std::unique_ptr<Subscriber> makeSubscriber(const SubscriberConfig& config) {
    auto created = Subscriber::create(config);
    EXPECT_TRUE(created.ok()) << (created.ok() ? "" : created.error().message);
    return created.ok() ? std::move(created.value()) : nullptr;
}

bool mapsMatched(const Publisher& pub, const Subscriber& sub) {
    return pub.stats().mapSubscribers >= 1 && sub.events().matchedMapWriters >= 1;
}

// Whole microseconds everywhere: the wire's unit.
Health makeHealth(int salt) {
    Health health;
    health.fps = 14.5 + salt;
    health.framesCaptured = 1000 + static_cast<uint64_t>(salt);
    health.framesProcessed = 990 + static_cast<uint64_t>(salt);
    health.framesPublished = 980 + static_cast<uint64_t>(salt);
    health.dropsNoFrameSlot = 1;
    health.dropsNoMapSlot = 2;
    health.dropsStale = 4;
    health.duplicateWriters = 1;
    health.sourceFaults = 2;
    health.deadlineMisses = 1;
    for (size_t i = 0; i < health.stages.size(); ++i) {
        const int64_t baseNs = (100 * static_cast<int64_t>(i + 1) + salt) * kNsPerUs;
        health.stages[i].p50Ns = baseNs;
        health.stages[i].p99Ns = baseNs + 10 * kNsPerUs;
        health.stages[i].maxNs = baseNs + 20 * kNsPerUs;
    }
    health.sourceState = SourceState::kRecovering;
    const std::string stalled = "perception";
    std::copy(stalled.begin(), stalled.end(), health.stalledStage.begin());
    health.cameraGainDb = 6.5f;
    health.cameraShutterMs = 8.25f;
    return health;  // temperature stays NaN (unknown)
}

uint64_t percentile(std::vector<int64_t> values, double fraction) {
    std::sort(values.begin(), values.end());
    const auto index = static_cast<size_t>(fraction * static_cast<double>(values.size() - 1));
    return static_cast<uint64_t>(values[index]);
}

TEST(DdsPubSub, MapRoundTripCarriesEveryField) {
    // Arrange
    const auto config = publisherConfig(kDomainMapRoundTrip);
    auto sut = makePublisher(config);
    auto sub = makeSubscriber(subscriberConfig(kDomainMapRoundTrip));
    ASSERT_TRUE(sut && sub);
    ASSERT_TRUE(waitUntil([&] { return mapsMatched(*sut, *sub); }));
    const auto grid = makeGrid(/*salt=*/7);
    const int64_t captureNs = realtimeNs() - 30 * kNsPerMs;
    const MapHeaderInfo info{captureNs, /*sequence=*/42, /*captureToPublishNs=*/30 * kNsPerMs};

    // Act
    ASSERT_TRUE(sut->publishMap(info, grid));
    ReceivedMap received;
    ASSERT_TRUE(receiveMap(*sub, received));

    // Assert
    EXPECT_EQ(received.header.stampRealtimeNs, captureNs);
    EXPECT_EQ(received.header.frameId, config.frameId);
    EXPECT_EQ(received.header.sensorId, kSensorA);
    EXPECT_EQ(received.header.sequence, info.sequence);
    EXPECT_EQ(received.header.captureToPublishNs, info.captureToPublishNs);
    EXPECT_EQ(received.grid.widthCells, grid.widthCells);
    EXPECT_EQ(received.grid.heightCells, grid.heightCells);
    EXPECT_FLOAT_EQ(received.grid.cellM, grid.cellM);
    EXPECT_FLOAT_EQ(received.grid.originXM, grid.originXM);
    EXPECT_FLOAT_EQ(received.grid.originYM, grid.originYM);
    EXPECT_EQ(received.grid.classId, grid.classId);
    EXPECT_EQ(received.grid.confidence, grid.confidence);
    EXPECT_EQ(received.grid.heightM, grid.heightM);
    EXPECT_EQ(received.grid.cost, grid.cost);
    EXPECT_GE(received.receiveRealtimeNs, received.sourceTimestampNs);
    EXPECT_GE(received.sourceTimestampNs, captureNs);
    EXPECT_EQ(sut->stats().mapsWritten, 1u);
    EXPECT_GT(sut->stats().lastMapWriteNs, 0);
}

TEST(DdsPubSub, SmallerGridRoundTripsWithoutStaleCells) {
    // Arrange
    auto sut = makePublisher(publisherConfig(kDomainMapRoundTrip + 10));
    auto sub = makeSubscriber(subscriberConfig(kDomainMapRoundTrip + 10));
    ASSERT_TRUE(sut && sub);
    ASSERT_TRUE(waitUntil([&] { return mapsMatched(*sut, *sub); }));
    constexpr int kSmallWidth = 50;
    constexpr int kSmallHeight = 80;
    const auto small = makeGrid(/*salt=*/3, kSmallWidth, kSmallHeight);

    // Act
    ASSERT_TRUE(sut->publishMap({realtimeNs(), 0, 0}, makeGrid(/*salt=*/1)));
    ASSERT_TRUE(sut->publishMap({realtimeNs(), 1, 0}, small));
    ReceivedMap received;
    ASSERT_TRUE(
        waitUntil([&] { return receiveMap(*sub, received) && received.header.sequence == 1; }));

    // Assert
    EXPECT_EQ(received.grid.widthCells, kSmallWidth);
    EXPECT_EQ(received.grid.heightCells, kSmallHeight);
    EXPECT_EQ(received.grid.cost, small.cost);
    EXPECT_EQ(received.grid.heightM, small.heightM);
}

TEST(DdsPubSub, HealthRoundTripCarriesEveryField) {
    // Arrange
    auto sut = makePublisher(publisherConfig(kDomainHealthRoundTrip));
    auto sub = makeSubscriber(subscriberConfig(kDomainHealthRoundTrip));
    ASSERT_TRUE(sut && sub);
    ASSERT_TRUE(waitUntil([&] { return sut->stats().healthSubscribers >= 1; }));
    Health health = makeHealth(/*salt=*/5);
    const int64_t stampNs = realtimeNs();
    health.stampRealtimeNs = stampNs;

    // Act
    ASSERT_TRUE(sut->publishHealth(health));
    ReceivedHealth received;
    ASSERT_TRUE(receiveHealth(*sub, received));

    // Assert
    const Health& got = received.health;
    EXPECT_EQ(received.header.sensorId, kSensorA);
    EXPECT_EQ(received.header.stampRealtimeNs, stampNs);
    EXPECT_EQ(received.header.sequence, 0u);
    EXPECT_EQ(received.header.frameId, "base_link");
    EXPECT_FLOAT_EQ(static_cast<float>(got.fps), static_cast<float>(health.fps));
    EXPECT_EQ(got.framesCaptured, health.framesCaptured);
    EXPECT_EQ(got.framesProcessed, health.framesProcessed);
    EXPECT_EQ(got.framesPublished, health.framesPublished);
    EXPECT_EQ(got.dropsNoFrameSlot, health.dropsNoFrameSlot);  // each cause on the wire
    EXPECT_EQ(got.dropsNoMapSlot, health.dropsNoMapSlot);
    EXPECT_EQ(got.dropsStale, health.dropsStale);
    EXPECT_EQ(got.duplicateWriters, health.duplicateWriters);
    EXPECT_EQ(got.sourceFaults, health.sourceFaults);
    EXPECT_EQ(got.deadlineMisses, health.deadlineMisses);
    for (size_t i = 0; i < health.stages.size(); ++i) {
        EXPECT_EQ(got.stages[i].p50Ns, health.stages[i].p50Ns) << kStages[i].name;
        EXPECT_EQ(got.stages[i].p99Ns, health.stages[i].p99Ns) << kStages[i].name;
        EXPECT_EQ(got.stages[i].maxNs, health.stages[i].maxNs) << kStages[i].name;
    }
    EXPECT_EQ(got.sourceState, health.sourceState);
    EXPECT_EQ(got.stalledStage, health.stalledStage);
    EXPECT_FLOAT_EQ(got.cameraGainDb, health.cameraGainDb);
    EXPECT_FLOAT_EQ(got.cameraShutterMs, health.cameraShutterMs);
    EXPECT_TRUE(std::isnan(got.cameraTemperatureC));
}

TEST(DdsPubSub, LateJoiningSubscriberGetsLastHealthAtOnce) {
    // Arrange: three health samples written before anyone listens.
    constexpr int kWrites = 3;
    auto sut = makePublisher(publisherConfig(kDomainLateJoiner));
    ASSERT_TRUE(sut);
    for (int i = 0; i < kWrites; ++i) {
        ASSERT_TRUE(sut->publishHealth(makeHealth(i)));
    }

    // Act
    auto sub = makeSubscriber(subscriberConfig(kDomainLateJoiner));
    ASSERT_TRUE(sub);
    ReceivedHealth received;
    ASSERT_TRUE(receiveHealth(*sub, received));

    // Assert: only the newest one (TRANSIENT_LOCAL, KEEP_LAST 1).
    EXPECT_EQ(received.header.sequence, static_cast<uint64_t>(kWrites - 1));
    EXPECT_EQ(received.health.framesCaptured, makeHealth(kWrites - 1).framesCaptured);
    ReceivedHealth extra;
    EXPECT_FALSE(sub->takeHealth(extra));
}

TEST(DdsPubSub, TwoSensorsOnOneDomainAreToldApart) {
    // Arrange
    auto pubA = makePublisher(publisherConfig(kDomainTwoSensors, kSensorA));
    auto pubB = makePublisher(publisherConfig(kDomainTwoSensors, kSensorB));
    auto subAny = makeSubscriber(subscriberConfig(kDomainTwoSensors));
    auto sut = makeSubscriber(subscriberConfig(kDomainTwoSensors, kSensorB));
    ASSERT_TRUE(pubA && pubB && subAny && sut);
    ASSERT_TRUE(waitUntil([&] {
        return pubA->stats().mapSubscribers == 2 && pubB->stats().mapSubscribers == 2 &&
               subAny->events().matchedMapWriters == 2;
    }));

    // Act: both sensors publish the same sequence number.
    ASSERT_TRUE(pubA->publishMap({realtimeNs(), 5, 0}, makeGrid(kSensorA)));
    ASSERT_TRUE(pubB->publishMap({realtimeNs(), 5, 0}, makeGrid(kSensorB)));
    std::vector<uint32_t> anySensors;
    ReceivedMap received;
    while (anySensors.size() < 2 && receiveMap(*subAny, received)) {
        anySensors.push_back(received.header.sensorId);
        EXPECT_EQ(received.grid.cost, makeGrid(static_cast<int>(received.header.sensorId)).cost);
    }
    ReceivedMap filtered;
    const bool gotFiltered = receiveMap(*sut, filtered);

    // Assert: the unfiltered reader keeps both instances (KEEP_LAST 1 is per
    // sensor); the filtered one saw sensor B only, although A's sample
    // reached this process (subAny has it).
    std::sort(anySensors.begin(), anySensors.end());
    EXPECT_EQ(anySensors, (std::vector<uint32_t>{kSensorA, kSensorB}));
    ASSERT_TRUE(gotFiltered);
    EXPECT_EQ(filtered.header.sensorId, kSensorB);
    EXPECT_FALSE(sut->takeMap(filtered));
}

TEST(DdsPubSub, AnotherWriterWithOurSensorIdIsFoundAndAnotherIdIsNot) {
    // Arrange: two publishers share sensor A (two daemons with one id), a
    // third has sensor B; each has written its health.
    constexpr double kDiscoveryWaitS = 10.0;  // ends as soon as the other one is seen
    constexpr double kNoDuplicateWaitS = 1.0;
    constexpr size_t kGuidChars = 35;  // 32 hex digits and 3 colons
    const uint32_t domain = canopy::test::domain::kDuplicatePublishers;
    auto first = makePublisher(publisherConfig(domain, kSensorA));
    auto second = makePublisher(publisherConfig(domain, kSensorA));
    auto other = makePublisher(publisherConfig(domain, kSensorB));
    ASSERT_TRUE(first && second && other);
    ASSERT_TRUE(first->publishHealth(makeHealth(1)));
    ASSERT_TRUE(second->publishHealth(makeHealth(2)));
    ASSERT_TRUE(other->publishHealth(makeHealth(3)));

    // Act
    const DuplicateSensor seenByFirst = first->checkDuplicateSensor(kDiscoveryWaitS);
    const DuplicateSensor seenBySecond = second->checkDuplicateSensor(kDiscoveryWaitS);
    const DuplicateSensor seenByOther = other->checkDuplicateSensor(kNoDuplicateWaitS);

    // Assert: each of the pair sees the other (never itself), B sees no one.
    EXPECT_EQ(seenByFirst.writers, 1u);
    EXPECT_EQ(seenBySecond.writers, 1u);
    EXPECT_EQ(seenByFirst.writerGuid.size(), kGuidChars);
    EXPECT_NE(seenByFirst.writerGuid, seenBySecond.writerGuid);
    EXPECT_EQ(seenByOther.writers, 0u);
    EXPECT_EQ(seenByOther.writerGuid, "");

    // The other one stops: it no longer counts.
    second.reset();
    const int64_t untilNs = monotonicNs() + static_cast<int64_t>(kDiscoveryWaitS * kNsPerS);
    uint32_t writers = first->checkDuplicateSensor(0.0).writers;
    while (writers > 0 && monotonicNs() < untilNs) {
        writers = first->checkDuplicateSensor(kNoDuplicateWaitS / 10).writers;
    }
    EXPECT_EQ(writers, 0u);
}

TEST(DdsPubSub, DestroyedPublisherTriggersLivelinessLost) {
    // Arrange
    auto pub = makePublisher(publisherConfig(kDomainDestroyed));
    auto sut = makeSubscriber(subscriberConfig(kDomainDestroyed));
    ASSERT_TRUE(pub && sut);
    ASSERT_TRUE(
        waitUntil([&] { return mapsMatched(*pub, *sut) && sut->events().aliveMapWriters == 1; }));
    ASSERT_TRUE(pub->publishMap({realtimeNs(), 0, 0}, makeGrid()));
    ReceivedMap received;
    ASSERT_TRUE(receiveMap(*sut, received));

    // Act
    const int64_t destroyedNs = monotonicNs();
    pub.reset();
    const bool lost = waitUntil([&] { return sut->events().livelinessLost >= 1; });
    const int64_t detectNs = monotonicNs() - destroyedNs;

    // Assert
    EXPECT_TRUE(lost);
    EXPECT_EQ(sut->events().aliveMapWriters, 0);
    EXPECT_EQ(sut->events().matchedMapWriters, 0);
    std::printf("liveliness lost detected %.1f ms after the publisher was destroyed\n",
                static_cast<double>(detectNs) / 1e6);
}

TEST(DdsPubSub, SilentPublisherTriggersDeadlineMissed) {
    // Arrange
    auto pub = makePublisher(publisherConfig(kDomainSilent));
    auto sut = makeSubscriber(subscriberConfig(kDomainSilent));
    ASSERT_TRUE(pub && sut);
    ASSERT_TRUE(waitUntil([&] { return mapsMatched(*pub, *sut); }));
    const uint64_t missedBefore = sut->events().deadlineMissed;  // no instance yet: 0
    ASSERT_TRUE(pub->publishMap({realtimeNs(), 0, 0}, makeGrid()));
    ReceivedMap received;
    ASSERT_TRUE(receiveMap(*sut, received));

    // Act: no more maps. The deadline is 2 frame periods; allow 10.
    constexpr int64_t kBoundNs = 10 * kFramePeriodNs * test::kTimingScale;
    const bool missed =
        waitUntil([&] { return sut->events().deadlineMissed > missedBefore; }, kBoundNs);

    // Assert: both sides notice.
    EXPECT_TRUE(missed);
    EXPECT_TRUE(waitUntil([&] { return pub->stats().offeredDeadlineMissed >= 1; }, kBoundNs));
}

TEST(DdsPubSub, MapLatencyOnLoopbackStaysWithinAFrame) {
    // Arrange
    constexpr int kMaps = 30;  // 2 s at 15 Hz
    auto sut = makePublisher(publisherConfig(kDomainLatency));
    auto sub = makeSubscriber(subscriberConfig(kDomainLatency));
    ASSERT_TRUE(sut && sub);
    ASSERT_TRUE(waitUntil([&] { return mapsMatched(*sut, *sub); }));
    const auto grid = makeGrid();
    std::vector<int64_t> writeNs;
    std::vector<int64_t> latencyNs;
    ReceivedMap received;
    auto nextNs = std::chrono::steady_clock::now();

    // Act: paced like the daemon; each map is taken before the next is sent.
    for (int i = 0; i < kMaps; ++i) {
        std::this_thread::sleep_until(nextNs += std::chrono::nanoseconds(kFramePeriodNs));
        ASSERT_TRUE(sut->publishMap({realtimeNs(), static_cast<uint64_t>(i), 0}, grid));
        writeNs.push_back(sut->stats().lastMapWriteNs);
        ASSERT_TRUE(receiveMap(*sub, received));
        latencyNs.push_back(received.receiveRealtimeNs - received.sourceTimestampNs);
    }

    // Assert
    EXPECT_LT(percentile(latencyNs, 0.5), static_cast<uint64_t>(kFramePeriodNs));
    std::printf(
        "loopback map (%zu B): dds_write p50 %.3f ms p99 %.3f ms; publish-to-receive p50 %.3f ms "
        "p99 %.3f ms\n",
        sizeof(float) * grid.cellCount() + 3 * grid.cellCount(),
        static_cast<double>(percentile(writeNs, 0.5)) / 1e6,
        static_cast<double>(percentile(writeNs, 0.99)) / 1e6,
        static_cast<double>(percentile(latencyNs, 0.5)) / 1e6,
        static_cast<double>(percentile(latencyNs, 0.99)) / 1e6);
}

TEST(DdsPubSub, SubscriberReportsWriterWithLongerDeadlineAsIncompatible) {
    // Arrange: a 5 Hz daemon offers a 400 ms deadline; we ask for 133 ms.
    constexpr double kSlowFramePeriodS = 0.2;
    DdsConfig slow = publisherConfig(kDomainIncompatible);
    slow.framePeriodS = kSlowFramePeriodS;
    auto pub = makePublisher(slow);
    auto sut = makeSubscriber(subscriberConfig(kDomainIncompatible));
    ASSERT_TRUE(pub && sut);

    // Act
    const bool reported = waitUntil([&] { return sut->events().incompatibleQos >= 1; });

    // Assert: health still matches (no deadline there); maps do not.
    EXPECT_TRUE(reported);
    EXPECT_TRUE(waitUntil([&] { return sut->events().matchedHealthWriters == 1; }));
    EXPECT_EQ(sut->events().matchedMapWriters, 0);
}

TEST(DdsPubSub, OversizeGridIsRejectedAndCounted) {
    // Arrange
    constexpr int kTooWide = 300;
    auto sut = makePublisher(publisherConfig(kDomainReject));
    ASSERT_TRUE(sut);

    // Act
    const bool written = sut->publishMap({realtimeNs(), 0, 0}, makeGrid(0, kTooWide, kTooWide));

    // Assert
    EXPECT_FALSE(written);
    EXPECT_EQ(sut->stats().mapsRejected, 1u);
    EXPECT_EQ(sut->stats().mapsWritten, 0u);
}

TEST(DdsPubSub, TooLongFrameIdFailsCreateWithReason) {
    // Arrange
    DdsConfig config = publisherConfig(kDomainReject);
    config.frameId = std::string(40, 'x');

    // Act
    auto sut = Publisher::create(config);

    // Assert
    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find("dds.frame_id"), std::string::npos);
    EXPECT_NE(sut.error().message.find("longer than 31"), std::string::npos);
}

TEST(DdsPubSub, InvalidDomainFailsCreateWithDdsReason) {
    // Arrange
    constexpr uint32_t kInvalidDomain = 300;  // RTPS port mapping tops out at 232

    // Act
    auto sut = Subscriber::create(subscriberConfig(kInvalidDomain));

    // Assert
    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find("dds_create_participant"), std::string::npos);
}

bool deadlineMissMatched(const Publisher& pub, const Subscriber& sub) {
    return pub.stats().deadlineMissSubscribers >= 1 && sub.events().matchedDeadlineMissWriters >= 1;
}

bool receiveDeadlineMiss(Subscriber& sub, ReceivedDeadlineMiss& out) {
    const int64_t deadlineNs = monotonicNs() + test::kDiscoveryTimeoutNs;
    while (!sub.takeDeadlineMiss(out)) {
        const int64_t leftNs = deadlineNs - monotonicNs();
        if (leftNs <= 0) {
            return false;
        }
        sub.waitForData(leftNs, WaitFor::kDeadlineMiss);
    }
    return true;
}

TEST(DdsPubSub, DeadlineMissRoundTripCarriesEveryField) {
    // Arrange
    const auto config = publisherConfig(kDomainDeadlineMiss);
    auto sut = makePublisher(config);
    auto sub = makeSubscriber(subscriberConfig(kDomainDeadlineMiss));
    ASSERT_TRUE(sut && sub);
    ASSERT_TRUE(waitUntil([&] { return deadlineMissMatched(*sut, *sub); }));
    DeadlineMissInfo miss;
    miss.captureRealtimeNs = realtimeNs() - 3 * kFramePeriodNs;
    miss.frameSequence = 1234;
    miss.stage = Stage::kDisparity;
    miss.latenessNs = 21 * kNsPerMs + 345 * kNsPerUs;
    miss.endToEndNs = 88 * kNsPerMs + 12 * kNsPerUs;  // whole microseconds: the wire unit
    miss.deadlineNs = 66 * kNsPerMs + 700 * kNsPerUs;
    for (int i = 0; i < kStageCount; ++i) {
        miss.stageNs[static_cast<size_t>(i)] = (i + 1) * kNsPerMs + i * kNsPerUs;
    }

    // Act
    const int64_t beforeNs = realtimeNs();
    ASSERT_TRUE(sut->publishDeadlineMiss(miss));
    ReceivedDeadlineMiss received;
    ASSERT_TRUE(receiveDeadlineMiss(*sub, received));

    // Assert
    EXPECT_EQ(received.header.stampRealtimeNs, miss.captureRealtimeNs);
    EXPECT_EQ(received.header.frameId, config.frameId);
    EXPECT_EQ(received.header.sensorId, kSensorA);
    EXPECT_EQ(received.header.sequence, 0u);
    EXPECT_GE(received.header.captureToPublishNs,
              (beforeNs - miss.captureRealtimeNs) / kNsPerUs * kNsPerUs);
    EXPECT_EQ(received.frameSequence, miss.frameSequence);
    EXPECT_EQ(received.stage, "disparity");
    EXPECT_EQ(received.latenessNs, miss.latenessNs);
    EXPECT_EQ(received.endToEndNs, miss.endToEndNs);
    EXPECT_EQ(received.deadlineNs, miss.deadlineNs);
    EXPECT_EQ(received.stageNs, miss.stageNs);
    EXPECT_GE(received.sourceTimestampNs, beforeNs);
    EXPECT_EQ(sut->stats().deadlineMissesWritten, 1u);
    EXPECT_FALSE(sub->takeMap(*std::make_unique<ReceivedMap>()));  // nothing on the map topic
}

TEST(DdsPubSub, DeadlineMissHistoryKeepsTheLast32OfABurst) {
    // Arrange
    constexpr uint64_t kBurst = 40;
    constexpr uint64_t kDepth = 32;
    auto sut = makePublisher(publisherConfig(kDomainDeadlineMissBurst));
    auto sub = makeSubscriber(subscriberConfig(kDomainDeadlineMissBurst));
    ASSERT_TRUE(sut && sub);
    ASSERT_TRUE(waitUntil([&] { return deadlineMissMatched(*sut, *sub); }));

    // Act: a burst the reader does not take until it is over.
    for (uint64_t i = 0; i < kBurst; ++i) {
        DeadlineMissInfo miss;
        miss.captureRealtimeNs = realtimeNs();
        miss.frameSequence = i;
        ASSERT_TRUE(sut->publishDeadlineMiss(miss));
    }
    ASSERT_TRUE(waitUntil([&] { return sub->waitForData(0, WaitFor::kDeadlineMiss); }));
    // In-process delivery is synchronous, so the whole burst is in the reader.
    std::vector<uint64_t> frames;
    ReceivedDeadlineMiss received;
    while (sub->takeDeadlineMiss(received)) {
        frames.push_back(received.frameSequence);
        EXPECT_EQ(received.stage, "end_to_end");
    }

    // Assert
    ASSERT_EQ(frames.size(), kDepth);
    for (uint64_t i = 0; i < kDepth; ++i) {
        EXPECT_EQ(frames[i], kBurst - kDepth + i);
    }
}

}  // namespace
}  // namespace canopy::dds
