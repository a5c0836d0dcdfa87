// DDS Security on loopback, one process per participant: canopyd (secured
// with the canopyd identity) on replay data, a permitted planner, and
// participants without a valid identity (no security at all, or an identity
// from another CA) that try to read the maps or inject fake ones; and a
// loopback sniffer that looks for plaintext on the wire. Credentials come
// from deploy/security/make-security.sh, run by the CTest fixture
// (security_credentials). Domain ids 200-209 are this test's (206: the bench).
//
// The binary doubles as the non-daemon participants:
//   test_security --child planner DOMAIN WANT_MAPS TIMEOUT_MS
//   test_security --child publisher DOMAIN FRAME_ID SEQUENCE_BASE
// planner exits 0 once it has WANT_MAPS genuine maps plus health and a ROS
// grid (WANT_MAPS 0: runs until SIGTERM), 1 on timeout, 3 if it may not join;
// publisher writes maps and health at 15 Hz until SIGTERM, exits 3 if denied.
// Both print a "key=value" summary line at the end.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>

#include "canopy/common/clock.h"
#include "canopy/dds/publisher.h"
#include "canopy/dds/subscriber.h"
#include "canopy/test/dds_domains.h"
#include "security_harness.h"

namespace canopy::security_test {
namespace {

constexpr int kExitOk = 0;
constexpr int kExitTimeout = 1;
constexpr int kExitUsage = 2;
constexpr int kExitDenied = 3;

constexpr uint32_t kDomainPermitted = canopy::test::domain::kSecurityPermitted;
constexpr uint32_t kDomainNoIdentityReaders = canopy::test::domain::kSecurityNoIdentityReaders;
constexpr uint32_t kDomainInjection = canopy::test::domain::kSecurityInjection;
constexpr uint32_t kDomainPlannerPublishes = canopy::test::domain::kSecurityPlannerPublishes;
constexpr uint32_t kDomainPlainControl = canopy::test::domain::kSecurityPlainControl;
constexpr uint32_t kDomainForeignControl = canopy::test::domain::kSecurityForeignControl;
constexpr uint32_t kDomainSniffSecure = canopy::test::domain::kSecuritySniffSecure;
constexpr uint32_t kDomainSniffPlain = canopy::test::domain::kSecuritySniffPlain;
constexpr uint32_t kDomainOutsideRange =
    canopy::test::domain::kSecurityOutsideRange;  // the fixture's credentials cover 200-208

constexpr uint32_t kSensorId = 4;  // canopyd's and the impersonating intruder's
constexpr const char* kGenuineFrame = "base_link";
constexpr const char* kFakeFrame = "intruder";
constexpr uint64_t kFakeSequenceBase = 1'000'000;
constexpr int kWantMaps = 15;  // one second of canopyd at 15 Hz
constexpr int kForeignWantMaps = 5;
constexpr int64_t kPublishPeriodNs = kNsPerS / 15;
constexpr int64_t kChildRunLimitNs = 60 * kNsPerS;  // a child never outlives a stuck test
constexpr int64_t kPlannerTimeoutMs = 30'000;       // canopyd start-up + secure discovery
constexpr int64_t kPlannerExitNs = 40 * kNsPerS;
constexpr int64_t kReadyNs = 20 * kNsPerS;
constexpr int64_t kStopNs = 15 * kNsPerS;
constexpr int64_t kWaitSliceNs = 100 * kNsPerMs;
constexpr int8_t kLethal = 100;
constexpr uint8_t kObstacleClass = 4;
constexpr uint8_t kCertain = 255;
// What an eavesdropper looks for on the wire: the frame id in every sample
// header, the topic name announced by discovery, and a run of the cost
// layer (all cells lethal: 40000 bytes of 100).
constexpr const char* kProbeFrame = "plaintext-probe";
constexpr const char* kTopicName = "canopy/terrain_map";
constexpr size_t kCostRunBytes = 64;
constexpr int kSniffMaps = 10;
constexpr int kSniffSliceMs = 20;
constexpr int64_t kMapBytes = 280'000;

// --- Children -----------------------------------------------------------------

std::atomic<bool> gStop{false};
void onStopSignal(int /*signal*/) {
    gStop = true;
}
void installStopHandler() {
    struct sigaction action {};
    action.sa_handler = onStopSignal;
    sigaction(SIGTERM, &action, nullptr);
    sigaction(SIGINT, &action, nullptr);
}

bool isFake(const std::string& frameId, uint64_t sequence) {
    return frameId == kFakeFrame || sequence >= kFakeSequenceBase;
}

struct PlannerCounts {
    long long maps = 0;
    long long genuine = 0;
    long long fake = 0;
    long long health = 0;
    long long fakeHealth = 0;
    long long rosGrids = 0;
    long long fakeRosGrids = 0;
    long long gaps = 0;  // canopyd numbers frames: a frame it dropped under load is a gap
    long long outOfOrder = 0;
    long long maxMatchedMapWriters = 0;
    long long maxMatchedHealthWriters = 0;
    long long firstMapMs = -1;
    long long firstSequence = -1;
    long long lastSequence = -1;
};

void takeAll(dds::Subscriber& sub, PlannerCounts& counts, int64_t startNs,
             std::optional<uint64_t>& lastGenuine) {
    static dds::ReceivedMap map;  // ~280 KB of layers: keep off the stack, reuse
    dds::ReceivedHealth health;
    dds::ReceivedRosGrid grid;
    while (sub.takeMap(map)) {
        ++counts.maps;
        if (counts.firstMapMs < 0) counts.firstMapMs = (monotonicNs() - startNs) / kNsPerMs;
        if (isFake(map.header.frameId, map.header.sequence)) {
            ++counts.fake;
            continue;
        }
        ++counts.genuine;
        if (lastGenuine && map.header.sequence <= *lastGenuine) ++counts.outOfOrder;
        if (lastGenuine && map.header.sequence > *lastGenuine + 1) {
            counts.gaps += static_cast<long long>(map.header.sequence - *lastGenuine - 1);
        }
        lastGenuine = map.header.sequence;
        if (counts.firstSequence < 0) counts.firstSequence = static_cast<long long>(*lastGenuine);
        counts.lastSequence = static_cast<long long>(*lastGenuine);
    }
    while (sub.takeHealth(health)) {
        ++(isFake(health.header.frameId, health.header.sequence) ? counts.fakeHealth
                                                                 : counts.health);
    }
    while (sub.takeRosGrid(grid)) {
        ++(grid.frameId == kFakeFrame ? counts.fakeRosGrids : counts.rosGrids);
    }
    const dds::SubscriberEvents events = sub.events();
    counts.maxMatchedMapWriters =
        std::max<long long>(counts.maxMatchedMapWriters, events.matchedMapWriters);
    counts.maxMatchedHealthWriters =
        std::max<long long>(counts.maxMatchedHealthWriters, events.matchedHealthWriters);
}

int runPlanner(uint32_t domainId, int wantMaps, int64_t timeoutMs) {
    const int64_t startNs = monotonicNs();
    dds::SubscriberConfig config;
    config.domainId = domainId;
    config.rosGridTopic = "canopy/costmap";
    auto sub = dds::Subscriber::create(config);
    if (!sub.ok()) {
        std::printf("planner: cannot join domain %u: %s\n", domainId, sub.error().message.c_str());
        return kExitDenied;
    }
    std::printf("planner: joined domain %u\n", domainId);
    std::fflush(stdout);
    PlannerCounts counts;
    std::optional<uint64_t> lastGenuine;
    const int64_t deadlineNs = startNs + timeoutMs * kNsPerMs;
    bool done = false;
    while (!gStop && !done && monotonicNs() < deadlineNs) {
        (*sub)->waitForData(kWaitSliceNs);
        takeAll(**sub, counts, startNs, lastGenuine);
        done =
            wantMaps > 0 && counts.genuine >= wantMaps && counts.health > 0 && counts.rosGrids > 0;
    }
    std::printf(
        "planner: maps=%lld genuine=%lld fake=%lld health=%lld fake_health=%lld ros_grids=%lld "
        "fake_ros_grids=%lld gaps=%lld out_of_order=%lld matched_map_writers=%lld "
        "matched_health_writers=%lld "
        "first_map_ms=%lld first_sequence=%lld last_sequence=%lld\n",
        counts.maps, counts.genuine, counts.fake, counts.health, counts.fakeHealth, counts.rosGrids,
        counts.fakeRosGrids, counts.gaps, counts.outOfOrder, counts.maxMatchedMapWriters,
        counts.maxMatchedHealthWriters, counts.firstMapMs, counts.firstSequence,
        counts.lastSequence);
    return wantMaps == 0 || done ? kExitOk : kExitTimeout;
}

// A full map that says "wall ahead": what an attacker would inject (the
// control publishers send it too; they are told apart by frame id).
algo::TerrainGrid makeWallGrid() {
    algo::TerrainGrid grid;
    constexpr int kCells = 200;
    constexpr float kCellM = 0.1f;
    grid.allocate(kCells, kCells);
    grid.cellM = kCellM;
    grid.originXM = 0.0f;
    grid.originYM = -static_cast<float>(kCells) * kCellM / 2.0f;
    std::fill(grid.classId.begin(), grid.classId.end(), kObstacleClass);
    std::fill(grid.confidence.begin(), grid.confidence.end(), kCertain);
    std::fill(grid.cost.begin(), grid.cost.end(), kLethal);
    return grid;
}

int runPublisher(uint32_t domainId, const std::string& frameId, uint64_t sequenceBase) {
    dds::DdsConfig config;
    config.domainId = domainId;
    config.sensorId = kSensorId;
    config.frameId = frameId;
    auto pub = dds::Publisher::create(config);
    if (!pub.ok()) {
        std::printf("publisher: denied on domain %u: %s\n", domainId, pub.error().message.c_str());
        return kExitDenied;
    }
    std::printf("publisher: ready on domain %u\n", domainId);
    std::fflush(stdout);
    const algo::TerrainGrid grid = makeWallGrid();
    dds::Health health;
    health.sourceState = dds::SourceState::kRunning;
    long long maxMapSubscribers = 0;
    const int64_t endNs = monotonicNs() + kChildRunLimitNs;
    for (uint64_t i = 0; !gStop && monotonicNs() < endNs; ++i) {
        dds::MapHeaderInfo info;
        info.captureRealtimeNs = realtimeNs();
        info.sequence = sequenceBase + i;
        (*pub)->publishMap(info, grid);
        (*pub)->publishHealth(health);
        maxMapSubscribers = std::max<long long>(maxMapSubscribers, (*pub)->stats().mapSubscribers);
        std::this_thread::sleep_for(std::chrono::nanoseconds(kPublishPeriodNs));
    }
    const dds::PublisherStats stats = (*pub)->stats();
    std::printf("publisher: maps_written=%llu maps_failed=%llu matched_map_readers=%lld\n",
                static_cast<unsigned long long>(stats.mapsWritten),
                static_cast<unsigned long long>(stats.mapsFailed), maxMapSubscribers);
    return kExitOk;
}

int childMain(int argc, char** argv) {
    installStopHandler();
    const std::string role = argc > 2 ? argv[2] : "";
    if (role == "planner" && argc == 6) {
        return runPlanner(static_cast<uint32_t>(std::stoul(argv[3])), std::stoi(argv[4]),
                          std::stoll(argv[5]));
    }
    if (role == "publisher" && argc == 6) {
        return runPublisher(static_cast<uint32_t>(std::stoul(argv[3])), argv[4],
                            std::stoull(argv[5]));
    }
    std::fprintf(stderr,
                 "usage: test_security --child planner DOMAIN WANT_MAPS TIMEOUT_MS\n"
                 "       test_security --child publisher DOMAIN FRAME_ID SEQUENCE_BASE\n");
    return kExitUsage;
}

// --- The tests ------------------------------------------------------------------

std::string selfPath() {
    return std::filesystem::read_symlink("/proc/self/exe").string();
}

std::string plainUri() {
    return std::string("file://") + CANOPY_LOOPBACK_XML;
}

// The network configuration followed by the identity's <Security> section.
std::string secureUri(const std::string& credentialsDir, const std::string& identity) {
    return plainUri() + ",file://" + credentialsDir + "/" + identity + "/cyclonedds-security.xml";
}
std::string ourUri(const std::string& identity) {
    return secureUri(CANOPY_CREDENTIALS, identity);
}
std::string foreignUri(const std::string& identity) {
    return secureUri(CANOPY_FOREIGN_CREDENTIALS, identity);
}

class SecurityTest : public ::testing::Test {
  protected:
    void SetUp() override { ASSERT_FALSE(dir_.path().empty()); }

    std::unique_ptr<Child> startCanopyd(uint32_t domainId, const std::string& uri) {
        const auto config = dir_.path() / "canopyd.toml";
        std::ofstream(config) << "[service]\nsensor_id = " << kSensorId << "\nstate_dir = \""
                              << (dir_.path() / "state").string()
                              << "\"\nlock_memory = false\n"
                                 "[camera]\nimage_width = 320\nimage_height = 240\n"
                                 "[source.replay]\npath = \""
                              << CANOPY_TEST_SEQ
                              << "\"\nloop = true\npace = \"realtime\"\n"
                                 "[dds]\ndomain_id = "
                              << domainId
                              << "\n[threads.capture]\npolicy = \"other\"\n"
                                 "[threads.perception]\npolicy = \"other\"\n";
        return std::make_unique<Child>(
            std::vector<std::string>{CANOPYD_PATH, "--config", config.string()},
            std::map<std::string, std::string>{{"CYCLONEDDS_URI", uri}},
            dir_.path() / "canopyd.log");
    }

    std::unique_ptr<Child> startPlanner(const std::string& name, uint32_t domainId,
                                        const std::string& uri, int wantMaps) {
        return std::make_unique<Child>(
            std::vector<std::string>{selfPath(), "--child", "planner", std::to_string(domainId),
                                     std::to_string(wantMaps), std::to_string(kPlannerTimeoutMs)},
            std::map<std::string, std::string>{{"CYCLONEDDS_URI", uri}},
            dir_.path() / (name + ".log"));
    }

    std::unique_ptr<Child> startPublisher(const std::string& name, uint32_t domainId,
                                          const std::string& uri, const std::string& frameId,
                                          uint64_t sequenceBase) {
        return std::make_unique<Child>(
            std::vector<std::string>{selfPath(), "--child", "publisher", std::to_string(domainId),
                                     frameId, std::to_string(sequenceBase)},
            std::map<std::string, std::string>{{"CYCLONEDDS_URI", uri}},
            dir_.path() / (name + ".log"));
    }

    // SIGTERM, then the child's summary fields (empty if it did not exit 0).
    static std::map<std::string, long long> stop(Child& child, const std::string& prefix) {
        child.signal(SIGTERM);
        const auto code = child.waitExit(kStopNs);
        EXPECT_EQ(code, std::optional<int>(kExitOk)) << child.log();
        return summaryFields(child.log(), prefix);
    }

    // Runs a permitted planner to completion: it must get kWantMaps genuine
    // maps, health and the ROS grid. Its summary fields.
    std::map<std::string, long long> runPermittedPlanner(uint32_t domainId, Child& publisher) {
        auto planner = startPlanner("planner", domainId, ourUri("planner"), kWantMaps);
        EXPECT_TRUE(planner->spawned());
        const auto code = planner->waitExit(kPlannerExitNs);
        EXPECT_EQ(code, std::optional<int>(kExitOk)) << planner->log() << "\n--- publisher ---\n"
                                                     << publisher.log();
        return summaryFields(planner->log(), "planner: maps=");
    }

    ScratchDir dir_{"test"};
};

TEST_F(SecurityTest, PermittedPlannerReceivesMapsHealthAndCostmapFromSecuredCanopyd) {
    auto canopyd = startCanopyd(kDomainPermitted, ourUri("canopyd"));
    ASSERT_TRUE(canopyd->spawned());

    auto got = runPermittedPlanner(kDomainPermitted, *canopyd);

    EXPECT_GE(got["genuine"], kWantMaps);
    EXPECT_EQ(got["out_of_order"], 0);
    EXPECT_GE(got["health"], 1);
    EXPECT_GE(got["ros_grids"], 1);
    EXPECT_EQ(got["fake"], 0);
    std::printf(
        "first map %lld ms after canopyd and the planner started (start-up, discovery, "
        "handshake, key exchange)\n",
        got["first_map_ms"]);
    canopyd->signal(SIGTERM);
    EXPECT_EQ(canopyd->waitExit(kStopNs), std::optional<int>(kExitOk)) << canopyd->log();
}

TEST_F(SecurityTest, ReadersWithoutValidIdentityReceiveNothing) {
    auto canopyd = startCanopyd(kDomainNoIdentityReaders, ourUri("canopyd"));
    auto unsecured = startPlanner("unsecured_reader", kDomainNoIdentityReaders, plainUri(), 0);
    auto foreign =
        startPlanner("foreign_reader", kDomainNoIdentityReaders, foreignUri("planner"), 0);
    ASSERT_TRUE(unsecured->waitForLog("planner: joined", kReadyNs)) << unsecured->log();
    ASSERT_TRUE(foreign->waitForLog("planner: joined", kReadyNs)) << foreign->log();

    // While both listen, a permitted planner gets maps: canopyd was publishing.
    auto permitted = runPermittedPlanner(kDomainNoIdentityReaders, *canopyd);
    ASSERT_GE(permitted["genuine"], kWantMaps);

    for (Child* reader : {unsecured.get(), foreign.get()}) {
        auto got = stop(*reader, "planner: maps=");
        ASSERT_FALSE(got.empty()) << reader->log();
        EXPECT_EQ(got["maps"], 0) << reader->log();
        EXPECT_EQ(got["health"], 0) << reader->log();
        EXPECT_EQ(got["ros_grids"], 0) << reader->log();
        EXPECT_EQ(got["matched_map_writers"], 0) << reader->log();
        EXPECT_EQ(got["matched_health_writers"], 0) << reader->log();
    }
}

TEST_F(SecurityTest, ParticipantsWithoutValidIdentityCannotInjectMaps) {
    auto canopyd = startCanopyd(kDomainInjection, ourUri("canopyd"));
    auto unsecured = startPublisher("unsecured_intruder", kDomainInjection, plainUri(), kFakeFrame,
                                    kFakeSequenceBase);
    auto foreign = startPublisher("foreign_intruder", kDomainInjection, foreignUri("canopyd"),
                                  kFakeFrame, kFakeSequenceBase);
    ASSERT_TRUE(unsecured->waitForLog("publisher: ready", kReadyNs)) << unsecured->log();
    ASSERT_TRUE(foreign->waitForLog("publisher: ready", kReadyNs)) << foreign->log();

    auto got = runPermittedPlanner(kDomainInjection, *canopyd);

    EXPECT_GE(got["genuine"], kWantMaps);
    EXPECT_EQ(got["fake"], 0);
    EXPECT_EQ(got["fake_health"], 0);
    EXPECT_EQ(got["fake_ros_grids"], 0);
    EXPECT_EQ(got["matched_map_writers"], 1);  // canopyd only
    for (Child* intruder : {unsecured.get(), foreign.get()}) {
        auto stats = stop(*intruder, "publisher: maps_written=");
        ASSERT_FALSE(stats.empty()) << intruder->log();
        EXPECT_GT(stats["maps_written"], 0) << intruder->log();  // it did try
        EXPECT_EQ(stats["matched_map_readers"], 0) << intruder->log();
    }
}

TEST_F(SecurityTest, PlannerMayNotPublishAndCanopydMayNotSubscribe) {
    auto plannerAsPublisher = startPublisher("planner_publishes", kDomainPlannerPublishes,
                                             ourUri("planner"), kFakeFrame, kFakeSequenceBase);
    auto canopydAsReader =
        startPlanner("canopyd_reads", kDomainPlannerPublishes, ourUri("canopyd"), kWantMaps);

    EXPECT_EQ(plannerAsPublisher->waitExit(kReadyNs), std::optional<int>(kExitDenied))
        << plannerAsPublisher->log();
    EXPECT_NE(plannerAsPublisher->log().find("Not Allowed By Security"), std::string::npos)
        << plannerAsPublisher->log();
    EXPECT_EQ(canopydAsReader->waitExit(kReadyNs), std::optional<int>(kExitDenied))
        << canopydAsReader->log();
    EXPECT_NE(canopydAsReader->log().find("dds_create_reader failed: Not Allowed By Security"),
              std::string::npos)
        << canopydAsReader->log();
}

TEST_F(SecurityTest, PlannerOutsideTheGovernedDomainRangeCannotJoin) {
    auto planner = startPlanner("planner", kDomainOutsideRange, ourUri("planner"), kWantMaps);

    EXPECT_EQ(planner->waitExit(kReadyNs), std::optional<int>(kExitDenied)) << planner->log();
    // Cyclone's own reason, on stderr: "Could not find domain 209 in governance".
    EXPECT_NE(planner->log().find("in governance"), std::string::npos) << planner->log();
}

struct SniffResult {
    bool open = false;
    long long udpBytes = 0;
    long long frameHits = 0;
    long long topicHits = 0;
    long long costHits = 0;
};

class SniffTest : public SecurityTest {
  protected:
    // Sniffs the domain's loopback traffic while a publisher with kProbeFrame
    // sends maps until a planner has kSniffMaps of them.
    SniffResult sniff(uint32_t domainId, const std::string& pubUri, const std::string& subUri) {
        LoopbackSniffer sniffer(domainId,
                                {kProbeFrame, kTopicName, std::string(kCostRunBytes, kLethal)});
        SniffResult result;
        result.open = sniffer.open();
        if (!result.open) return result;
        auto publisher =
            startPublisher("probe_" + std::to_string(domainId), domainId, pubUri, kProbeFrame, 0);
        auto planner =
            startPlanner("planner_" + std::to_string(domainId), domainId, subUri, kSniffMaps);
        const int64_t deadlineNs = monotonicNs() + kPlannerExitNs;
        while (!planner->poll() && monotonicNs() < deadlineNs) sniffer.pump(kSniffSliceMs);
        EXPECT_EQ(planner->waitExit(kStopNs), std::optional<int>(kExitOk)) << planner->log();
        stop(*publisher, "publisher:");
        sniffer.pump(0);
        result.udpBytes = sniffer.udpBytes();
        result.frameHits = sniffer.hits(0);
        result.topicHits = sniffer.hits(1);
        result.costHits = sniffer.hits(2);
        return result;
    }
};

TEST_F(SniffTest, SecuredTrafficOnTheWireCarriesNoPlaintext) {
    const SniffResult secure = sniff(kDomainSniffSecure, ourUri("canopyd"), ourUri("planner"));
    if (!secure.open) GTEST_SKIP() << "an AF_PACKET socket needs CAP_NET_RAW";
    const SniffResult plain = sniff(kDomainSniffPlain, plainUri(), plainUri());

    // The sniffer works: in the clear, frame id, topic name and map are visible.
    EXPECT_GT(plain.frameHits, 0);
    EXPECT_GT(plain.topicHits, 0);
    EXPECT_GT(plain.costHits, 0);
    // Secured: the maps crossed loopback, and none of it is readable.
    EXPECT_GE(secure.udpBytes, kSniffMaps * kMapBytes);
    EXPECT_EQ(secure.frameHits, 0);
    EXPECT_EQ(secure.topicHits, 0);
    EXPECT_EQ(secure.costHits, 0);
    std::printf(
        "sniffed: plain %lld B (frame id in %lld datagrams, topic name in %lld, map in "
        "%lld); secure %lld B, none\n",
        plain.udpBytes, plain.frameHits, plain.topicHits, plain.costHits, secure.udpBytes);
}

// Controls: the same readers and writers do work when nothing forbids them,
// so the zero counts above come from security, not from a broken child.
TEST_F(SecurityTest, ControlWithoutSecurityAnyoneReadsAndInjects) {
    auto genuine = startPublisher("genuine", kDomainPlainControl, plainUri(), kGenuineFrame, 0);
    auto intruder =
        startPublisher("intruder", kDomainPlainControl, plainUri(), kFakeFrame, kFakeSequenceBase);
    ASSERT_TRUE(intruder->waitForLog("publisher: ready", kReadyNs)) << intruder->log();
    auto planner = startPlanner("planner", kDomainPlainControl, plainUri(), kWantMaps);

    ASSERT_EQ(planner->waitExit(kPlannerExitNs), std::optional<int>(kExitOk)) << planner->log();
    auto got = summaryFields(planner->log(), "planner: maps=");

    EXPECT_GE(got["genuine"], kWantMaps);
    EXPECT_GT(got["fake"], 0);  // unprotected, the fake map is accepted
    EXPECT_GT(got["fake_health"], 0);
    stop(*genuine, "publisher:");
    stop(*intruder, "publisher:");
}

TEST_F(SecurityTest, ControlForeignCredentialsWorkAmongThemselves) {
    auto publisher = startPublisher("foreign_publisher", kDomainForeignControl,
                                    foreignUri("canopyd"), kGenuineFrame, 0);
    auto planner = startPlanner("foreign_planner", kDomainForeignControl, foreignUri("planner"),
                                kForeignWantMaps);

    ASSERT_EQ(planner->waitExit(kPlannerExitNs), std::optional<int>(kExitOk))
        << planner->log() << "\n--- publisher ---\n"
        << publisher->log();
    EXPECT_GE(summaryFields(planner->log(), "planner: maps=")["genuine"], kForeignWantMaps);
    stop(*publisher, "publisher:");
}

}  // namespace
}  // namespace canopy::security_test

int main(int argc, char** argv) {
    if (argc > 1 && std::strcmp(argv[1], "--child") == 0) {
        return canopy::security_test::childMain(argc, argv);
    }
    ::testing::InitGoogleTest(&argc, argv);
    return RUN_ALL_TESTS();
}
