// canopy-dds-bench: publish-to-receive latency of every Canopy topic over
// real Cyclone DDS between two processes on this machine (loopback with
// deploy/cyclonedds-loopback.xml). The process forks (before any DDS
// entity exists) into a subscriber child and the publisher parent; the
// parent publishes --samples maps (each also as the ROS 2 OccupancyGrid)
// and health samples at --rate-hz, the child takes them and prints
// p50/p99/max of (take time - DDS source timestamp), both CLOCK_REALTIME of
// this host. The parent then prints the dds_write times and wire sizes.
// Bounded: discovery <= 10 s, then samples / rate plus a 5 s margin.
//
// Usage: canopy-dds-bench [--samples N] [--domain D] [--rate-hz F]
// Exit: 0 every topic received every sample; 1 DDS error or samples lost; 2 bad arguments.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "canopy/common/clock.h"
#include "canopy/dds/publisher.h"
#include "canopy/dds/subscriber.h"

namespace {

using namespace canopy;
using namespace canopy::dds;

constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;
constexpr int64_t kDiscoveryTimeoutNs = 10 * kNsPerS;
constexpr int64_t kMarginNs = 5 * kNsPerS;
constexpr int64_t kWaitSliceNs = 100 * kNsPerMs;
constexpr double kNsPerMsD = 1e6;
constexpr int kGridCells = 200;  // the default 200 x 200 map at 0.1 m
constexpr float kCellM = 0.1f;
constexpr int kCostLevels = 102;  // -1..100

struct BenchOptions {
    int samples = 150;
    uint32_t domainId = 42;
    double rateHz = 15.0;
};

bool parseArgs(int argc, char** argv, BenchOptions& options) {
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string flag = argv[i];
        const char* value = argv[i + 1];
        if (flag == "--samples") {
            options.samples = std::atoi(value);
        } else if (flag == "--domain") {
            options.domainId = static_cast<uint32_t>(std::strtoul(value, nullptr, 10));
        } else if (flag == "--rate-hz") {
            options.rateHz = std::strtod(value, nullptr);
        } else {
            return false;
        }
    }
    return argc % 2 == 1 && options.samples > 0 && options.rateHz > 0.0;
}

int64_t runBoundNs(const BenchOptions& options) {
    return kDiscoveryTimeoutNs + kMarginNs +
           static_cast<int64_t>(static_cast<double>(options.samples) / options.rateHz * 1e9);
}

// ---- wire sizes: XCDR1 (4-byte encapsulation header + payload, CDR
// alignment to the member size), computed from dds_idl/*.idl.
size_t align(size_t offset, size_t to) {
    return (offset + to - 1) / to * to;
}
constexpr size_t kEncapsulationBytes = 4;
// Header: Time 8, frame_id char[32], sensor_id 4, (pad 4), sequence 8, capture_to_publish 4.
constexpr size_t kHeaderEnd = 60;
size_t terrainMapBytes() {
    constexpr size_t kGridInfo = 20;
    constexpr size_t kCellBytes = 1 + 1 + 4 + 1;  // class, confidence, height, cost
    return kEncapsulationBytes + kHeaderEnd + kGridInfo + kCellBytes * kMaxMapCells;
}
size_t healthBytes() {
    size_t at = kHeaderEnd + 4;                   // fps
    at = align(at, 8) + 6 * 8;                    // six counters
    at += static_cast<size_t>(kStageCount) * 28;  // name[16] + 3 x uint32
    at += 4 + 32 + 3 * 4;                         // state, stalled_stage, camera floats
    return kEncapsulationBytes + at;
}
size_t rosGridBytes(size_t frameIdLength, size_t cells) {
    size_t at = 8 + 4 + frameIdLength + 1;  // stamp, string length + chars + NUL
    at = align(at, 4) + 8 + 4 + 4 + 4;      // map_load_time, resolution, width, height
    at = align(at, 8) + 7 * 8;              // pose: 3 + 4 doubles
    at += 4 + cells;                        // sequence length + int8 data
    return kEncapsulationBytes + at;
}

// ---- statistics
struct Summary {
    double p50Ms = 0.0;
    double p99Ms = 0.0;
    double maxMs = 0.0;
};

Summary summarise(std::vector<int64_t> ns) {
    if (ns.empty()) {
        return {};
    }
    std::sort(ns.begin(), ns.end());
    const auto at = [&](double fraction) {
        const auto index = static_cast<size_t>(fraction * static_cast<double>(ns.size() - 1) + 0.5);
        return static_cast<double>(ns[index]) / kNsPerMsD;
    };
    return {at(0.5), at(0.99), static_cast<double>(ns.back()) / kNsPerMsD};
}

void printLatency(const char* topic, size_t bytes, const std::vector<int64_t>& ns, int expected) {
    const Summary s = summarise(ns);
    std::printf(
        "canopy-dds-bench: %-26s %7zu B  received %3zu/%d  publish->receive p50 %.3f  p99 %.3f  "
        "max %.3f ms\n",
        topic, bytes, ns.size(), expected, s.p50Ms, s.p99Ms, s.maxMs);
}

// ---- the subscriber child
struct Received {
    std::vector<int64_t> map;
    std::vector<int64_t> health;
    std::vector<int64_t> rosGrid;
};

void drain(Subscriber& sub, Received& got, ReceivedMap& map, ReceivedHealth& health,
           ReceivedRosGrid& grid) {
    while (sub.takeMap(map)) {
        got.map.push_back(map.receiveRealtimeNs - map.sourceTimestampNs);
    }
    while (sub.takeHealth(health)) {
        got.health.push_back(health.receiveRealtimeNs - health.sourceTimestampNs);
    }
    while (sub.takeRosGrid(grid)) {
        got.rosGrid.push_back(grid.receiveRealtimeNs - grid.sourceTimestampNs);
    }
}

int runSubscriber(const BenchOptions& options) {
    SubscriberConfig config;
    config.domainId = options.domainId;
    config.framePeriodS = 1.0 / options.rateHz;
    config.rosGridTopic = DdsConfig{}.rosGridTopic;
    auto sub = Subscriber::create(config);
    if (!sub) {
        std::fprintf(stderr, "canopy-dds-bench (subscriber): %s\n", sub.error().message.c_str());
        return kExitFailed;
    }
    Received got;
    ReceivedMap map;
    ReceivedHealth health;
    ReceivedRosGrid grid;
    const auto want = static_cast<size_t>(options.samples);
    const int64_t endNs = monotonicNs() + runBoundNs(options);
    while (monotonicNs() < endNs &&
           (got.map.size() < want || got.health.size() < want || got.rosGrid.size() < want)) {
        (*sub)->waitForData(kWaitSliceNs);
        drain(**sub, got, map, health, grid);
    }
    printLatency("canopy/terrain_map", terrainMapBytes(), got.map, options.samples);
    printLatency("canopy/health", healthBytes(), got.health, options.samples);
    printLatency("rt/canopy/costmap (ROS 2)",
                 rosGridBytes(DdsConfig{}.frameId.size(), kMaxMapCells), got.rosGrid,
                 options.samples);
    std::fflush(stdout);
    const bool complete =
        got.map.size() >= want && got.health.size() >= want && got.rosGrid.size() >= want;
    return complete ? EXIT_SUCCESS : kExitFailed;
}

// ---- the publisher parent
algo::TerrainGrid makeGrid() {
    algo::TerrainGrid grid;
    grid.allocate(kGridCells, kGridCells);
    grid.cellM = kCellM;
    for (size_t i = 0; i < grid.cellCount(); ++i) {
        grid.cost[i] = static_cast<int8_t>(static_cast<int>(i % kCostLevels) - 1);
    }
    return grid;
}

bool allMatched(const Publisher& pub) {
    const PublisherStats stats = pub.stats();
    return stats.mapSubscribers >= 1 && stats.healthSubscribers >= 1 &&
           stats.rosGridSubscribers >= 1;
}

struct WriteTimes {
    std::vector<int64_t> map;  // publishMap: TerrainMap + ROS grid
    std::vector<int64_t> health;
};

void publishAll(Publisher& pub, const BenchOptions& options, WriteTimes& times) {
    const algo::TerrainGrid grid = makeGrid();
    const auto period = std::chrono::nanoseconds(static_cast<int64_t>(1e9 / options.rateHz));
    auto next = std::chrono::steady_clock::now();
    HealthInfo health;
    health.sourceState = SourceState::kRunning;
    for (int i = 0; i < options.samples; ++i) {
        const int64_t startNs = monotonicNs();
        pub.publishMap({realtimeNs(), static_cast<uint64_t>(i), 0}, grid);
        const int64_t mapDoneNs = monotonicNs();
        health.framesPublished = static_cast<uint64_t>(i);
        pub.publishHealth(health);
        times.map.push_back(mapDoneNs - startNs);
        times.health.push_back(monotonicNs() - mapDoneNs);
        std::this_thread::sleep_until(next += period);
    }
}

// Waits for the child at most timeoutNs, then kills it. Its exit status.
int reap(pid_t child, int64_t timeoutNs) {
    const int64_t endNs = monotonicNs() + timeoutNs;
    int status = 0;
    while (waitpid(child, &status, WNOHANG) == 0) {
        if (monotonicNs() >= endNs) {
            kill(child, SIGKILL);
            waitpid(child, &status, 0);
            return kExitFailed;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : kExitFailed;
}

int runPublisher(const BenchOptions& options, pid_t child) {
    DdsConfig config;
    config.domainId = options.domainId;
    config.framePeriodS = 1.0 / options.rateHz;
    auto pub = Publisher::create(config);
    if (!pub) {
        std::fprintf(stderr, "canopy-dds-bench: %s\n", pub.error().message.c_str());
        kill(child, SIGKILL);
        waitpid(child, nullptr, 0);
        return kExitFailed;
    }
    const int64_t discoveryEndNs = monotonicNs() + kDiscoveryTimeoutNs;
    while (!allMatched(**pub) && monotonicNs() < discoveryEndNs) {
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    WriteTimes times;
    if (allMatched(**pub)) {
        publishAll(**pub, options, times);
    } else {
        std::fprintf(stderr, "canopy-dds-bench: the subscriber process never matched\n");
    }
    const int childStatus = reap(child, kMarginNs + kDiscoveryTimeoutNs);
    const Summary map = summarise(times.map);
    const Summary health = summarise(times.health);
    const PublisherStats stats = (*pub)->stats();
    std::printf(
        "canopy-dds-bench: publishMap (TerrainMap + ROS grid) p50 %.3f p99 %.3f max %.3f ms; "
        "publishHealth p50 %.3f p99 %.3f max %.3f ms; failed writes: map %llu ros %llu health "
        "%llu\n",
        map.p50Ms, map.p99Ms, map.maxMs, health.p50Ms, health.p99Ms, health.maxMs,
        static_cast<unsigned long long>(stats.mapsFailed),
        static_cast<unsigned long long>(stats.rosGridsFailed),
        static_cast<unsigned long long>(stats.healthFailed));
    const bool ok = childStatus == EXIT_SUCCESS && stats.mapsFailed == 0 &&
                    stats.rosGridsFailed == 0 && stats.healthFailed == 0;
    return ok ? EXIT_SUCCESS : kExitFailed;
}

}  // namespace

int main(int argc, char** argv) {
    BenchOptions options;
    if (!parseArgs(argc, argv, options)) {
        std::fprintf(stderr, "usage: canopy-dds-bench [--samples N] [--domain D] [--rate-hz F]\n");
        return kExitUsage;
    }
    std::printf("canopy-dds-bench: %d samples per topic at %.1f Hz, domain %u, two processes\n",
                options.samples, options.rateHz, options.domainId);
    std::fflush(stdout);
    const pid_t child = fork();  // before any DDS entity: Cyclone's threads do not survive fork
    if (child < 0) {
        std::perror("canopy-dds-bench: fork");
        return kExitFailed;
    }
    if (child == 0) {
        std::_Exit(runSubscriber(options));
    }
    return runPublisher(options, child);
}
