// The opt-in shared-memory path (Cyclone over iceoryx): with iox-roudi
// running, the benchmark's two processes exchange every topic over shared
// memory and the grid arrives intact; without RouDi the publisher, the
// benchmark and canopyd itself fall back to the network at once (creating
// a shared-memory participant would otherwise block) and say so.
//
// Every participant that uses shared memory lives in a child process:
// RouDi signals its registered processes when it stops, and must never
// signal this test. The tests start and stop RouDi themselves (or use one
// that already runs, and then skip the "RouDi absent" cases).
// Domain ids 200..209. ctest runs these one at a time (RESOURCE_LOCK iceoryx).
#include <gtest/gtest.h>

#include <sched.h>
#include <signal.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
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
using test::waitUntil;

constexpr uint32_t kDomainBenchShm = canopy::test::domain::kShmBench;
constexpr uint32_t kDomainPublisherFallback = canopy::test::domain::kShmPublisherFallback;
constexpr uint32_t kDomainBenchFallback = canopy::test::domain::kShmBenchFallback;
constexpr uint32_t kDomainDaemonFallback = canopy::test::domain::kShmDaemonFallback;

constexpr const char* kRoudiPath = "/usr/bin/iox-roudi";
constexpr int64_t kRoudiStartNs = 15 * kNsPerS * test::kTimingScale;
constexpr int64_t kRoudiStopNs = 10 * kNsPerS;
// Participant creation must not wait for a missing RouDi: well under a
// second normally; this bound only catches a blocking create().
constexpr int64_t kFallbackCreateBoundNs = 3 * kNsPerS * test::kTimingScale;
constexpr int64_t kBenchTimeoutNs = 60 * kNsPerS * test::kTimingScale;
constexpr int64_t kDaemonMapsTimeoutNs = 30 * kNsPerS * test::kTimingScale;
constexpr const char* kBenchSamples = "5";
constexpr const char* kFallbackWarning = "iox-roudi is not running";

std::filesystem::path makeTempDir(const std::string& name) {
    const auto dir = std::filesystem::temp_directory_path() /
                     ("canopy_dds_" + name + "_" + std::to_string(getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

// iox-roudi started (and stopped) by a test, with Canopy's pools.
class Roudi {
  public:
    // Empty with a reason in `why` if RouDi cannot be had.
    static std::optional<Roudi> start(const std::filesystem::path& logDir, std::string& why) {
        if (!std::filesystem::exists(kRoudiPath)) {
            why = "iox-roudi not installed (Debian package iceoryx)";
            return std::nullopt;
        }
        if (sharedMemoryDaemonRunning()) {
            return Roudi(std::nullopt);  // someone else's: use it, leave it running
        }
        Roudi roudi(Child::spawn(
            {kRoudiPath, "--config-file", CANOPY_ROUDI_CONFIG, "--log-level", "warning"}, logDir));
        if (!roudi.child_ || !waitUntil(sharedMemoryDaemonRunning, kRoudiStartNs)) {
            why = "iox-roudi did not come up: " + (roudi.child_ ? roudi.child_->err() : "");
            return std::nullopt;
        }
        return roudi;
    }

    Roudi(Roudi&&) = default;
    Roudi& operator=(Roudi&&) = delete;
    Roudi(const Roudi&) = delete;
    Roudi& operator=(const Roudi&) = delete;
    // SIGTERM, bounded wait; Child's destructor SIGKILLs a RouDi that hangs.
    ~Roudi() {
        if (child_) {
            child_->signal(SIGTERM);
            child_->waitExit(kRoudiStopNs);
        }
    }

  private:
    explicit Roudi(std::optional<Child> child) : child_(std::move(child)) {}
    std::optional<Child> child_;
};

// Runs canopy-dds-bench to its end (bounded) and returns its output.
// Whether this process may use SCHED_FIFO (canopy-dds-bench --realtime).
bool mayRunRealtime() {
    const sched_param lowest{sched_get_priority_min(SCHED_FIFO)};
    if (sched_setscheduler(0, SCHED_FIFO, &lowest) != 0) {
        return false;
    }
    const sched_param normal{0};
    sched_setscheduler(0, SCHED_OTHER, &normal);
    return true;
}

std::string runBench(uint32_t domainId, const std::filesystem::path& dir, int& exitCode,
                     bool realtime = false) {
    std::vector<std::string> args{CANOPY_DDS_BENCH_PATH,    "--samples", kBenchSamples, "--domain",
                                  std::to_string(domainId), "--shm"};
    if (realtime) {
        args.insert(args.end(), {"--realtime", "1"});
    }
    auto bench = Child::spawn(args, dir);
    if (!bench) {
        exitCode = -1;
        return "spawn failed";
    }
    exitCode = bench->waitExit(kBenchTimeoutNs).value_or(-1);
    return bench->out() + bench->err();
}

// The benchmark's wake probes ran through the child's receive loop (at
// least the 5 frames at 15 Hz, at 1 kHz on every CPU) and printed ordered
// statistics; under --realtime each topic's line also splits its samples
// by machine stalls.
void expectWakeProbe(const std::string& out, bool realtime) {
    // (sscanf, not std::regex: GCC 12's <regex> trips -Wmaybe-uninitialized
    // in the sanitizer builds)
    const std::string probeKey = "machine wake lateness (1 ms timer on each of ";
    const size_t probe = out.find(probeKey);
    ASSERT_NE(probe, std::string::npos) << out;
    int cpus = 0;
    double p50 = 0.0, p99 = 0.0, max = 0.0;
    long stalls = 0, wakes = 0;
    int end = -1;  // set only if the whole line matched
    ASSERT_EQ(std::sscanf(out.c_str() + probe + probeKey.size(),
                          "%d CPUs, subscriber process) p50 %lf  p99 %lf  max %lf ms; "
                          "%ld of %ld wakes over 0.2 ms late%n",
                          &cpus, &p50, &p99, &max, &stalls, &wakes, &end),
              6)
        << out;
    ASSERT_GT(end, 0) << out;
    EXPECT_EQ(cpus, static_cast<int>(std::thread::hardware_concurrency())) << out;
    EXPECT_GE(wakes, 250L * cpus) << out;
    EXPECT_LE(stalls, wakes) << out;
    EXPECT_GE(p50, 0.0) << out;
    EXPECT_LE(p50, p99) << out;
    EXPECT_LE(p99, max) << out;
    // Each topic's line says how many of its samples met a stall.
    const size_t map = out.find("canopy/terrain_map          280084 B  received   5/5");
    ASSERT_NE(map, std::string::npos) << out;
    const std::string mapLine = out.substr(map, out.find('\n', map) - map);
    const size_t split = mapLine.find(" ms; ");
    EXPECT_EQ(split != std::string::npos, realtime) << mapLine;
    if (split != std::string::npos) {
        int during = -1, matched = -1;
        EXPECT_EQ(std::sscanf(mapLine.c_str() + split, " ms; %d during a machine stall, %n",
                              &during, &matched),
                  1)
            << mapLine;
        EXPECT_GT(matched, 0) << mapLine;
        EXPECT_GE(during, 0) << mapLine;
        EXPECT_LE(during, 5) << mapLine;
        EXPECT_TRUE(mapLine.find("the others p50 ") != std::string::npos ||
                    mapLine.find("no others") != std::string::npos)
            << mapLine;
    }
}

TEST(DdsSharedMemory, GridArrivesOverSharedMemoryWhenRoudiRuns) {
    // Arrange
    const auto dir = makeTempDir("shm_on");
    std::string why;
    auto roudi = Roudi::start(dir, why);
    if (!roudi) {
        GTEST_SKIP() << why;
    }
    const auto benchDir = dir / "bench";
    std::filesystem::create_directories(benchDir);

    // Act: publisher and subscriber processes, 5 frames of every topic
    int exitCode = 0;
    const std::string out = runBench(kDomainBenchShm, benchDir, exitCode);

    // Assert: both ends on iceoryx, the grid complete and intact
    EXPECT_EQ(exitCode, 0) << out;
    EXPECT_NE(out.find("publisher transport: shared memory (iceoryx)"), std::string::npos) << out;
    EXPECT_NE(out.find("subscriber transport: shared memory (iceoryx)"), std::string::npos) << out;
    EXPECT_NE(out.find("canopy/terrain_map          280084 B  received   5/5"), std::string::npos)
        << out;
    EXPECT_NE(out.find("samples with unexpected content: 0"), std::string::npos) << out;
    expectWakeProbe(out, false);
    std::filesystem::remove_all(dir);
}

TEST(DdsSharedMemory, PublisherFallsBackToTheNetworkWithoutRoudi) {
    if (sharedMemoryDaemonRunning()) {
        GTEST_SKIP() << "a RouDi is running on this machine";
    }
    // Arrange
    DdsConfig config;
    config.domainId = kDomainPublisherFallback;
    config.sharedMemory = true;
    const int64_t startNs = monotonicNs();

    // Act
    auto sut = Publisher::create(config);
    const int64_t createNs = monotonicNs() - startNs;

    // Assert: created at once, says why, and a network reader that asks for
    // the map DEADLINE (on again on this path) receives the map
    ASSERT_TRUE(sut.ok()) << sut.error().message;
    EXPECT_LT(createNs, kFallbackCreateBoundNs);
    EXPECT_FALSE((*sut)->sharedMemoryActive());
    EXPECT_NE((*sut)->transportNote().find(kFallbackWarning), std::string::npos)
        << (*sut)->transportNote();
    SubscriberConfig subConfig;
    subConfig.domainId = kDomainPublisherFallback;
    auto sub = Subscriber::create(subConfig);
    ASSERT_TRUE(sub.ok()) << sub.error().message;
    ASSERT_TRUE(waitUntil([&] { return (*sut)->stats().mapSubscribers >= 1; }));
    ASSERT_TRUE((*sut)->publishMap({realtimeNs(), 1, 0}, test::makeGrid()));
    ReceivedMap map;
    EXPECT_TRUE(test::receiveMap(**sub, map));
    EXPECT_EQ((*sub)->events().incompatibleQos, 0u);
}

TEST(DdsSharedMemory, BenchFallsBackToLoopbackWithoutRoudi) {
    if (sharedMemoryDaemonRunning()) {
        GTEST_SKIP() << "a RouDi is running on this machine";
    }
    // Arrange
    const auto dir = makeTempDir("shm_off");

    // Act
    int exitCode = 0;
    // (under SCHED_FIFO where allowed, to cover the bench's stall split)
    const bool realtime = mayRunRealtime();
    const std::string out = runBench(kDomainBenchFallback, dir, exitCode, realtime);

    // Assert
    EXPECT_EQ(exitCode, 0) << out;
    EXPECT_NE(out.find("publisher transport: network (loopback) - shared memory requested but "
                       "iox-roudi is not running"),
              std::string::npos)
        << out;
    EXPECT_NE(out.find("canopy/terrain_map          280084 B  received   5/5"), std::string::npos)
        << out;
    expectWakeProbe(out, realtime);
    std::filesystem::remove_all(dir);
}

// canopyd with dds.shared_memory = true and no RouDi: starts, logs the
// fallback, and a planner on the network gets maps and objects.
TEST(DdsSharedMemory, DaemonFallsBackCleanlyWithoutRoudi) {
    if (sharedMemoryDaemonRunning()) {
        GTEST_SKIP() << "a RouDi is running on this machine";
    }
    // Arrange
    const auto dir = makeTempDir("shm_daemon");
    const auto configPath = dir / "canopyd.toml";
    std::ofstream(configPath) << "[service]\nstate_dir = \"" << (dir / "state").string()
                              << "\"\nlock_memory = false\n"
                                 "[camera]\nimage_width = 320\nimage_height = 240\n"
                                 "[source.replay]\npath = \""
                              << CANOPY_TEST_SEQ
                              << "\"\nloop = true\npace = \"realtime\"\n"
                                 "[dds]\ndomain_id = "
                              << kDomainDaemonFallback
                              << "\nshared_memory = true\n"
                                 "[threads.capture]\npolicy = \"other\"\n"
                                 "[threads.perception]\npolicy = \"other\"\n";
    SubscriberConfig subConfig;
    subConfig.domainId = kDomainDaemonFallback;
    auto sub = Subscriber::create(subConfig);
    ASSERT_TRUE(sub.ok()) << sub.error().message;

    // Act
    auto daemon = Child::spawn({CANOPYD_PATH, "--config", configPath.string()}, dir);
    ASSERT_TRUE(daemon.has_value());
    ReceivedMap map;
    ReceivedObstacles obstacles;
    const bool gotMap = test::receiveMap(**sub, map, kDaemonMapsTimeoutNs);
    const bool gotObstacles = waitUntil([&] { return (*sub)->takeObstacles(obstacles); });
    daemon->signal(SIGTERM);
    const auto exit = daemon->waitExit(kDaemonMapsTimeoutNs);

    // Assert
    EXPECT_TRUE(gotMap) << daemon->err();
    EXPECT_TRUE(gotObstacles);
    EXPECT_EQ(obstacles.header.sensorId, map.header.sensorId);
    EXPECT_NE(daemon->err().find(kFallbackWarning), std::string::npos) << daemon->err();
    EXPECT_EQ(exit, std::optional<int>(0)) << daemon->err();
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace canopy::dds
