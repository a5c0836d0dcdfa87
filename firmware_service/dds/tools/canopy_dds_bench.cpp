// canopy-dds-bench: publish-to-receive latency of every Canopy topic over
// real Cyclone DDS between two processes on this machine (loopback with
// deploy/cyclonedds-loopback.xml; with --shm over iceoryx shared memory
// where the topic qualifies, if iox-roudi runs). The process forks (before
// any DDS entity exists) into a subscriber child and the publisher parent;
// the parent publishes --samples frames at --rate-hz (per frame: the map,
// also as the ROS 2 OccupancyGrid, obstacles + ROS 2 MarkerArray, water
// bodies, the label image, and a health sample), the child takes them,
// checks the map's content and prints p50/p99/max of (take time - DDS
// source timestamp), both CLOCK_REALTIME of this host, with each message's
// serialised size. The parent then prints the dds_write times.
// Bounded: discovery <= 10 s, then samples / rate plus a 5 s margin.
//
// With --realtime PRIO both processes, and so every thread Cyclone creates
// in them (threads inherit the creator's policy), run SCHED_FIFO at PRIO:
// the setting of a planner and of canopyd's publish thread on the vehicle.
//
// The child also runs a wake probe: a thread per CPU that asks to wake every
// 1 ms and records how late it woke. Its lateness is the machine's own
// scheduling noise (on a virtual machine: the host descheduling the vCPUs),
// which delays every topic at once and which no DDS setting can remove; it
// is printed beside the latencies so that a tail can be told apart from it.
//
// Usage: canopy-dds-bench [--samples N] [--domain D] [--rate-hz F] [--shm]
//                         [--realtime PRIO] [--no-probe]
// Exit: 0 every topic received every sample intact; 1 DDS error, samples lost
//       or corrupt; 2 bad arguments.
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "canopy/common/clock.h"
#include "canopy/dds/publisher.h"
#include "canopy/dds/subscriber.h"
#include "canopy/tools/cli.h"

namespace {

using namespace canopy;
using namespace canopy::dds;

constexpr int kExitFailed = 1;
constexpr int64_t kDiscoveryTimeoutNs = 10 * kNsPerS;
constexpr int64_t kMarginNs = 5 * kNsPerS;
constexpr std::chrono::milliseconds kShmConnectTime{500};  // 5 RouDi discovery rounds
// After the warm-up frame, before the measured ones: a reliable reader gets in
// step with a new writer through the writer's heartbeats (every 100 ms while
// data is unacknowledged), and a KEEP_LAST 1 writer cannot resend a first
// sample that the next one has replaced. Measured without it: 4 of 189 runs
// lost the first sample of a topic although every reader and writer had
// matched.
constexpr std::chrono::milliseconds kReliableSyncTime{300};
constexpr int64_t kWaitSliceNs = 100 * kNsPerMs;
constexpr int64_t kQuietNs = 2 * kNsPerS;  // no new map for this long: the publisher is done
constexpr int64_t kProbePeriodNs = kNsPerMs;
constexpr int64_t kProbeStallNs = kNsPerMs / 5;  // a wake this late: the machine stalled
constexpr double kNsPerMsD = 1e6;
constexpr int kGridCells = 200;  // the default 200 x 200 map at 0.1 m
constexpr float kCellM = 0.1f;
constexpr int kCostLevels = 102;  // -1..100

constexpr int kLabelWidthPx = 640;  // a VGA label image, as the Bumblebee2 A/B gives
constexpr int kLabelHeightPx = 480;
constexpr int kClassCount = 5;

struct BenchOptions {
    int samples = 150;
    uint32_t domainId = 42;
    double rateHz = 15.0;
    bool sharedMemory = false;
    int realtimePriority = 0;  // 0: normal scheduling
    bool wakeProbe = true;
};

constexpr const char* kSynopsis =
    "usage: canopy-dds-bench [--samples N] [--domain D] [--rate-hz F] [--shm] [--realtime PRIO] "
    "[--no-probe]\n";

// Fills `options` from argv; nullopt to run, otherwise the exit code.
std::optional<int> parseArgs(int argc, char** argv, BenchOptions& options) {
    canopy::tools::CommandLine cli("canopy-dds-bench", kSynopsis,
                                   "Two-process publish-to-receive latency of every topic.");
    CLI::App& app = cli.app();
    app.add_option("--samples", options.samples, "samples per topic (default 150)")
        ->check(CLI::PositiveNumber);
    app.add_option("--domain", options.domainId, "DDS domain (default 42)")
        ->check(canopy::tools::kUnsigned);
    app.add_option("--rate-hz", options.rateHz, "publish rate (default 15)")
        ->check(CLI::PositiveNumber);
    app.add_flag("--shm", options.sharedMemory, "request iceoryx shared memory");
    app.add_option("--realtime", options.realtimePriority, "run both processes SCHED_FIFO PRIO")
        ->check(CLI::Range(sched_get_priority_min(SCHED_FIFO), sched_get_priority_max(SCHED_FIFO)));
    bool noProbe = false;
    app.add_flag("--no-probe", noProbe, "do not run the 1 ms wake-up probe");
    if (auto exit = cli.parse(argc, argv)) return exit;
    options.wakeProbe = !noProbe;
    return std::nullopt;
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
    return kEncapsulationBytes + kHeaderEnd + kGridInfo +
           kCellBytes * static_cast<size_t>(kMaxMapCells);
}
size_t healthBytes() {
    size_t at = kHeaderEnd + 4;                   // fps
    at = align(at, 8) + 6 * size_t{8};            // six counters
    at += static_cast<size_t>(kStageCount) * 28;  // name[16] + 3 x uint32
    at += 4 + 32 + 3 * size_t{4};                 // state, stalled_stage, camera floats
    return kEncapsulationBytes + at;
}
size_t rosGridBytes(size_t frameIdLength, size_t cells) {
    size_t at = 8 + 4 + frameIdLength + 1;  // stamp, string length + chars + NUL
    at = align(at, 4) + 8 + 4 + 4 + 4;      // map_load_time, resolution, width, height
    at = align(at, 8) + 7 * size_t{8};      // pose: 3 + 4 doubles
    at += 4 + cells;                        // sequence length + int8 data
    return kEncapsulationBytes + at;
}

// Trunk 8 floats, Obstacle 7 floats + uint32, WaterBody 3 floats + uint32 + 2 x 16 floats.
size_t obstaclesBytes() {
    return kEncapsulationBytes + kHeaderEnd + 4 + static_cast<size_t>(kMaxTrunks) * 32 + 4 + 4 +
           static_cast<size_t>(kMaxObstacles) * 32;
}
size_t waterBytes() {
    return kEncapsulationBytes + kHeaderEnd + 4 +
           static_cast<size_t>(kMaxWaterBodies) * (16 + 8 * static_cast<size_t>(kMaxWaterOutline));
}
size_t labelImageBytes() {
    return kEncapsulationBytes + kHeaderEnd + size_t{12} + kMaxLabelPixels;
}
size_t cdrString(size_t at, size_t length) {
    return align(at, 4) + 4 + length + 1;
}
// One visualization_msgs/Marker as Canopy fills it (empty strings and sequences).
size_t markerBytes(size_t at, size_t frameIdLength, size_t nsLength) {
    at = align(at, 4) + 8;                  // header.stamp
    at = cdrString(at, frameIdLength);      // header.frame_id
    at = cdrString(at, nsLength);           // ns
    at = align(at, 4) + size_t{12};         // id, type, action
    at = align(at, 8) + size_t{7 + 3} * 8;  // pose, scale
    at += size_t{16} + 8 + 1;               // color, lifetime, frame_locked
    at = align(at, 4) + size_t{8};          // points, colors (empty)
    at = cdrString(at, 0);                  // texture_resource
    at = align(at, 4) + 8;                  // texture.header.stamp
    at = cdrString(at, 0);                  // texture.header.frame_id
    at = cdrString(at, 0);                  // texture.format
    at = align(at, 4) + size_t{8};          // texture.data, uv_coordinates
    at = cdrString(cdrString(at, 0), 0);    // text, mesh_resource
    at = cdrString(at, 0);                  // mesh_file.filename
    return align(at, 4) + 4 + 1;            // mesh_file.data, mesh_use_embedded_materials
}
// DELETEALL + kTrunks cylinders + kObstacles cubes.
size_t markerArrayBytes(size_t frameIdLength, int trunks, int obstacles) {
    size_t at = markerBytes(4, frameIdLength, 0);
    for (int i = 0; i < trunks; ++i) {
        at = markerBytes(at, frameIdLength, std::string("trunks").size());
    }
    for (int i = 0; i < obstacles; ++i) {
        at = markerBytes(at, frameIdLength, std::string("obstacles").size());
    }
    return kEncapsulationBytes + at;
}

// The objects published with every map: a typical forest frame.
constexpr int kBenchTrunks = 8;
constexpr int kBenchObstacles = 16;
constexpr int kBenchWaterBodies = 2;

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
        const auto index =
            static_cast<size_t>(std::llround(fraction * static_cast<double>(ns.size() - 1)));
        return static_cast<double>(ns[index]) / kNsPerMsD;
    };
    return {at(0.5), at(0.99), static_cast<double>(ns.back()) / kNsPerMsD};
}

// ---- the machine's scheduling noise

// A span of CLOCK_REALTIME of this host: one sample's trip from dds_write
// (its source timestamp) to the take, or one stall the probe saw.
struct Span {
    int64_t beginNs = 0;
    int64_t endNs = 0;
};

// One thread per CPU, pinned to it, that sleeps to absolute 1 ms deadlines
// and records how late each wake came: a vCPU the host deschedules stalls
// whatever runs on it, so every CPU needs its own probe. Under --realtime
// the probes run one SCHED_FIFO level above the DDS threads, so that their
// work cannot delay them and the lateness is the machine's alone (without
// --realtime the bench's own threads can delay them too). After a stall
// longer than a period a probe restarts from the wake instead of catching
// up, so one stall is one late wake.
class WakeProbe {
  public:
    WakeProbe(int64_t durationNs, int realtimePriority) {
        const unsigned cpus = std::max(1u, std::thread::hardware_concurrency());
        const auto wakes = static_cast<size_t>(durationNs / kProbePeriodNs) + 1;
        for (unsigned cpu = 0; cpu < cpus; ++cpu) {
            auto& probe = probes_.emplace_back(std::make_unique<Probe>());
            probe->lateNs.reserve(wakes);
            probe->stalls.reserve(wakes);
            probe->thread = std::thread([this, p = probe.get()] { run(*p); });
            cpu_set_t set;
            CPU_ZERO(&set);
            CPU_SET(cpu, &set);
            pthread_setaffinity_np(probe->thread.native_handle(), sizeof(set), &set);
            if (realtimePriority > 0) {
                const sched_param above{
                    std::min(realtimePriority + 1, sched_get_priority_max(SCHED_FIFO))};
                pthread_setschedparam(probe->thread.native_handle(), SCHED_FIFO, &above);
            }
        }
    }
    WakeProbe(const WakeProbe&) = delete;
    WakeProbe& operator=(const WakeProbe&) = delete;
    ~WakeProbe() { stop(); }

    // Joins the probes and gathers what they saw.
    void stop() {
        stop_.store(true, std::memory_order_relaxed);
        for (auto& probe : probes_) {
            if (probe->thread.joinable()) {
                probe->thread.join();
                lateNs_.insert(lateNs_.end(), probe->lateNs.begin(), probe->lateNs.end());
                stalls_.insert(stalls_.end(), probe->stalls.begin(), probe->stalls.end());
            }
        }
    }
    // Valid after stop(): every wake's lateness, and the wakes later than
    // kProbeStallNs as spans of the realtime clock.
    size_t cpus() const { return probes_.size(); }
    const std::vector<int64_t>& lateNs() const { return lateNs_; }
    const std::vector<Span>& stalls() const { return stalls_; }

  private:
    struct Probe {
        std::vector<int64_t> lateNs;
        std::vector<Span> stalls;
        std::thread thread;
    };

    void run(Probe& probe) const {
        int64_t deadlineNs = monotonicNs();
        while (!stop_.load(std::memory_order_relaxed) &&
               probe.lateNs.size() < probe.lateNs.capacity()) {
            deadlineNs += kProbePeriodNs;
            sleepUntilMonotonicNs(deadlineNs);
            const int64_t wokeNs = monotonicNs();
            const int64_t lateNs = wokeNs - deadlineNs;
            probe.lateNs.push_back(lateNs);
            if (lateNs > kProbeStallNs) {
                const int64_t wokeRealtimeNs = realtimeNs();
                probe.stalls.push_back({wokeRealtimeNs - lateNs, wokeRealtimeNs});
            }
            deadlineNs = std::max(deadlineNs, wokeNs - kProbePeriodNs);
        }
    }

    std::vector<std::unique_ptr<Probe>> probes_;
    std::vector<int64_t> lateNs_;
    std::vector<Span> stalls_;
    std::atomic<bool> stop_{false};
};

void printWakeProbe(const WakeProbe& probe) {
    const Summary s = summarise(probe.lateNs());
    std::printf(
        "canopy-dds-bench: machine wake lateness (1 ms timer on each of %zu CPUs, subscriber "
        "process) p50 %.3f  p99 %.3f  max %.3f ms; %zu of %zu wakes over %.1f ms late\n",
        probe.cpus(), s.p50Ms, s.p99Ms, s.maxMs, probe.stalls().size(), probe.lateNs().size(),
        static_cast<double>(kProbeStallNs) / kNsPerMsD);
}

// Whether a trip overlaps one of the stalls.
bool duringStall(const Span& trip, const std::vector<Span>& stalls) {
    return std::any_of(stalls.begin(), stalls.end(), [&](const Span& stall) {
        return stall.beginNs <= trip.endNs && trip.beginNs <= stall.endNs;
    });
}

// One line per topic: every trip's latency and, with a realtime probe, how
// many trips overlapped a machine stall and the latency of the others.
void printLatency(const char* topic, size_t bytes, const std::vector<Span>& trips, int expected,
                  const WakeProbe* probe) {
    std::vector<int64_t> all;
    std::vector<int64_t> clear;
    for (const Span& trip : trips) {
        all.push_back(trip.endNs - trip.beginNs);
        if (probe != nullptr && !duringStall(trip, probe->stalls())) {
            clear.push_back(all.back());
        }
    }
    const Summary s = summarise(all);
    std::printf(
        "canopy-dds-bench: %-26s %7zu B  received %3zu/%d  publish->receive p50 %.3f  p99 %.3f  "
        "max %.3f ms",
        topic, bytes, trips.size(), expected, s.p50Ms, s.p99Ms, s.maxMs);
    if (probe != nullptr) {
        std::printf("; %3zu during a machine stall, ", all.size() - clear.size());
        const Summary c = summarise(clear);
        if (clear.empty()) {
            std::printf("no others");
        } else {
            std::printf("the others p50 %.3f  p99 %.3f  max %.3f ms", c.p50Ms, c.p99Ms, c.maxMs);
        }
    }
    std::printf("\n");
}

// ---- the subscriber child
algo::TerrainGrid makeGrid();

struct Received {
    std::vector<Span> map;
    std::vector<Span> health;
    std::vector<Span> rosGrid;
    std::vector<Span> obstacles;
    std::vector<Span> water;
    std::vector<Span> labels;
    std::vector<Span> rosMarkers;
    uint64_t corrupt = 0;  // maps or object lists whose content differs from what was sent
    // Health is a state topic (KEEP_LAST 1 at the reader): a newer sample may
    // replace one not yet taken, so only the last one published must arrive.
    uint64_t healthFrames = 0;  // highest frames_published received, plus one
    // Samples the publisher wrote (DDS source timestamp, CLOCK_REALTIME) from
    // here on are measured; earlier ones are its warm-up frame.
    int64_t measuredFromNs = 0;

    bool complete(size_t want) const {
        for (const auto* topic : {&map, &rosGrid, &obstacles, &water, &labels, &rosMarkers}) {
            if (topic->size() < want) {
                return false;
            }
        }
        return healthFrames >= want;
    }
};

// The sample buffers of the subscriber child, reused across takes.
struct Samples {
    ReceivedMap map;
    ReceivedHealth health;
    ReceivedRosGrid grid;
    ReceivedObstacles obstacles;
    ReceivedWaterBodies water;
    ReceivedLabelImage labels;
    ReceivedRosMarkers markers;
    algo::TerrainGrid expected = makeGrid();
};

template <typename T>
Span trip(const T& sample) {
    return {sample.sourceTimestampNs, sample.receiveRealtimeNs};
}

// Takes everything; keeps the measured samples.
void drain(Subscriber& sub, Received& got, Samples& s) {
    const auto warmUp = [&](int64_t sourceNs) { return sourceNs < got.measuredFromNs; };
    while (sub.takeMap(s.map)) {
        if (warmUp(s.map.sourceTimestampNs)) continue;
        got.map.push_back(trip(s.map));
        got.corrupt +=
            s.map.grid.cost != s.expected.cost || s.map.grid.heightM != s.expected.heightM;
    }
    while (sub.takeHealth(s.health)) {
        if (warmUp(s.health.sourceTimestampNs)) continue;
        got.health.push_back(trip(s.health));
        got.healthFrames = std::max(got.healthFrames, s.health.health.framesPublished + 1);
    }
    while (sub.takeRosGrid(s.grid)) {
        if (warmUp(s.grid.sourceTimestampNs)) continue;
        got.rosGrid.push_back(trip(s.grid));
    }
    while (sub.takeObstacles(s.obstacles)) {
        if (warmUp(s.obstacles.sourceTimestampNs)) continue;
        got.obstacles.push_back(trip(s.obstacles));
        got.corrupt += s.obstacles.list.trunkCount != kBenchTrunks ||
                       s.obstacles.list.obstacleCount != kBenchObstacles;
    }
    while (sub.takeWaterBodies(s.water)) {
        if (warmUp(s.water.sourceTimestampNs)) continue;
        got.water.push_back(trip(s.water));
    }
    while (sub.takeLabelImage(s.labels)) {
        if (warmUp(s.labels.sourceTimestampNs)) continue;
        got.labels.push_back(trip(s.labels));
    }
    while (sub.takeRosMarkers(s.markers)) {
        if (warmUp(s.markers.sourceTimestampNs)) continue;
        got.rosMarkers.push_back(trip(s.markers));
    }
}

void printTransport(const char* side, bool active, const std::string& note) {
    std::printf("canopy-dds-bench: %s transport: %s%s%s\n", side,
                active ? "shared memory (iceoryx)" : "network (loopback)",
                note.empty() ? "" : " - ", note.c_str());
}

// Every reader of the subscriber has matched the publisher's writer. The
// writer's side matching first is not enough: a sample written before the
// reader has matched the writer is not delivered to it (seen with iceoryx,
// where every topic lost its first sample under load).
bool allMatched(const Subscriber& sub) {
    const SubscriberEvents e = sub.events();
    return e.matchedMapWriters >= 1 && e.matchedHealthWriters >= 1 &&
           e.matchedRosGridWriters >= 1 && e.matchedObstacleWriters >= 1 &&
           e.matchedWaterWriters >= 1 && e.matchedLabelImageWriters >= 1 &&
           e.matchedRosMarkerWriters >= 1;
}

// Every writer of the publisher has matched a reader of the subscriber.
bool allMatched(const Publisher& pub) {
    const PublisherStats s = pub.stats();
    return s.mapSubscribers >= 1 && s.healthSubscribers >= 1 && s.rosGridSubscribers >= 1 &&
           s.obstacleSubscribers >= 1 && s.waterSubscribers >= 1 && s.labelImageSubscribers >= 1 &&
           s.rosMarkerSubscribers >= 1;
}

// Polls allMatched() for at most kDiscoveryTimeoutNs; its last answer.
template <typename Endpoint>
bool matchedWithinDiscovery(const Endpoint& endpoint) {
    const int64_t endNs = monotonicNs() + kDiscoveryTimeoutNs;
    while (!allMatched(endpoint) && monotonicNs() < endNs) {
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return allMatched(endpoint);
}

// Reads `size` bytes from the pipe within timeoutNs; false on timeout, on
// a closed pipe or a short read.
bool readWithin(int fd, void* data, size_t size, int64_t timeoutNs) {
    const int64_t endNs = monotonicNs() + timeoutNs;
    pollfd poller{fd, POLLIN, 0};
    while (monotonicNs() < endNs) {
        const int waitMs =
            static_cast<int>(std::max<int64_t>(1, (endNs - monotonicNs()) / kNsPerMs));
        const int n = poll(&poller, 1, waitMs);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return false;
        return read(fd, data, size) == static_cast<ssize_t>(size);
    }
    return false;
}

// readyFd: the pipe to the publisher, written once when every reader has
// matched (or discovery timed out), then closed. startFd: the pipe from the
// publisher, which sends the time its measured samples start from.
int runSubscriber(const BenchOptions& options, int readyFd, int startFd) {
    SubscriberConfig config;
    config.domainId = options.domainId;
    config.framePeriodS = 1.0 / options.rateHz;
    config.rosGridTopic = DdsConfig{}.rosGridTopic;
    config.rosObstacleTopic = DdsConfig{}.rosObstacleTopic;
    config.sharedMemory = options.sharedMemory;
    auto sub = Subscriber::create(config);
    if (!sub) {
        std::fprintf(stderr, "canopy-dds-bench (subscriber): %s\n", sub.error().message.c_str());
        return kExitFailed;
    }
    const char ready = matchedWithinDiscovery(**sub) ? 'r' : 'n';
    if (write(readyFd, &ready, 1) != 1) std::perror("canopy-dds-bench (subscriber): ready pipe");
    close(readyFd);
    std::optional<WakeProbe> probe;
    if (options.wakeProbe) {
        probe.emplace(runBoundNs(options), options.realtimePriority);
    }
    Received got;
    const bool started = readWithin(startFd, &got.measuredFromNs, sizeof(got.measuredFromNs),
                                    kDiscoveryTimeoutNs + kNsPerS);
    close(startFd);
    if (!started) {
        std::fprintf(stderr, "canopy-dds-bench (subscriber): the publisher never started\n");
        return kExitFailed;
    }
    auto samples = std::make_unique<Samples>();
    const auto want = static_cast<size_t>(options.samples);
    const int64_t endNs = monotonicNs() + runBoundNs(options);
    // Ends when everything came, at the bound, or once the publisher has
    // gone quiet (samples lost under KEEP_LAST 1 never come).
    int64_t lastSampleNs = monotonicNs();
    while (monotonicNs() < endNs && !got.complete(want) &&
           (got.map.empty() || monotonicNs() - lastSampleNs < kQuietNs)) {
        const size_t before = got.map.size() + got.labels.size();
        (*sub)->waitForData(kWaitSliceNs);
        drain(**sub, got, *samples);
        if (got.map.size() + got.labels.size() != before) {
            lastSampleNs = monotonicNs();
        }
    }
    if (probe) {
        probe->stop();
    }
    printTransport("subscriber", (*sub)->sharedMemoryActive(), (*sub)->transportNote());
    const size_t frameId = DdsConfig{}.frameId.size();
    // Without --realtime the bench's own threads delay the probes too, so
    // their stalls would not be the machine's: no split then.
    const WakeProbe* const probed = probe && options.realtimePriority > 0 ? &*probe : nullptr;
    printLatency("canopy/terrain_map", terrainMapBytes(), got.map, options.samples, probed);
    printLatency("canopy/obstacles", obstaclesBytes(), got.obstacles, options.samples, probed);
    printLatency("canopy/water_bodies", waterBytes(), got.water, options.samples, probed);
    printLatency("canopy/label_image", labelImageBytes(), got.labels, options.samples, probed);
    printLatency("canopy/health", healthBytes(), got.health, options.samples, probed);
    printLatency("rt/canopy/costmap (ROS 2)", rosGridBytes(frameId, kMaxMapCells), got.rosGrid,
                 options.samples, probed);
    printLatency("rt/canopy/obstacle_markers",
                 markerArrayBytes(frameId, kBenchTrunks, kBenchObstacles), got.rosMarkers,
                 options.samples, probed);
    std::printf("canopy-dds-bench: samples with unexpected content: %llu\n",
                static_cast<unsigned long long>(got.corrupt));
    if (probe) {
        printWakeProbe(*probe);
    }
    std::fflush(stdout);
    return got.complete(want) && got.corrupt == 0 ? EXIT_SUCCESS : kExitFailed;
}

// ---- the publisher parent
algo::TerrainGrid makeGrid() {
    algo::TerrainGrid grid;
    grid.allocate(kGridCells, kGridCells);
    grid.cellM = static_cast<double>(kCellM);
    for (size_t i = 0; i < grid.cellCount(); ++i) {
        grid.cost[i] = static_cast<int8_t>(static_cast<int>(i % kCostLevels) - 1);
        grid.heightM[i] = static_cast<float>(i % kCostLevels) * kCellM;
    }
    return grid;
}

ObstacleListInfo makeObstacles() {
    ObstacleListInfo list;
    list.trunkCount = kBenchTrunks;
    for (int i = 0; i < kBenchTrunks; ++i) {
        const auto f = static_cast<float>(i);
        list.trunks[static_cast<size_t>(i)] = {2.0f + f, f - 4.0f, 0.3f, 2.0f + f,
                                               0.1f,     5.0f * f, 1.0f, 0.9f};
    }
    list.obstacleCount = kBenchObstacles;
    for (int i = 0; i < kBenchObstacles; ++i) {
        const auto f = static_cast<float>(i);
        list.obstacles[static_cast<size_t>(i)] = {f,    1.0f, f - 0.2f, f + 0.2f,
                                                  0.8f, 1.2f, 0.5f,     16};
    }
    return list;
}

WaterBodiesInfo makeWater() {
    WaterBodiesInfo water;
    water.bodyCount = kBenchWaterBodies;
    for (int i = 0; i < kBenchWaterBodies; ++i) {
        WaterBodyInfo& body = water.bodies[static_cast<size_t>(i)];
        body.nearestRangeM = 5.0f + static_cast<float>(i);
        body.outlineCount = kMaxWaterOutline;
    }
    return water;
}

struct WriteTimes {
    std::vector<int64_t> map;      // publishMap: TerrainMap + ROS grid
    std::vector<int64_t> objects;  // obstacles + MarkerArray + water + label image
    std::vector<int64_t> health;
};

// One warm-up frame (not measured), kReliableSyncTime, the start time to the
// subscriber through startFd, then the measured frames.
void publishAll(Publisher& pub, const BenchOptions& options, int startFd, WriteTimes& times) {
    const algo::TerrainGrid grid = makeGrid();
    const ObstacleListInfo obstacles = makeObstacles();
    const WaterBodiesInfo water = makeWater();
    std::vector<uint8_t> labels(static_cast<size_t>(kLabelWidthPx) * kLabelHeightPx);
    for (size_t i = 0; i < labels.size(); ++i) {
        labels[i] = static_cast<uint8_t>(i % kClassCount);
    }
    const LabelImageView labelView{labels.data(), kLabelWidthPx, kLabelHeightPx, kLabelWidthPx};
    const auto period = std::chrono::nanoseconds(static_cast<int64_t>(1e9 / options.rateHz));
    Health health;
    health.sourceState = SourceState::kRunning;
    WriteTimes warmUpTimes;
    WriteTimes* frameTimes = &warmUpTimes;
    const auto publishFrame = [&](uint64_t sequence) {
        const int64_t startNs = monotonicNs();
        const MapHeaderInfo info{realtimeNs(), sequence, 0};
        pub.publishMap(info, grid);
        const int64_t mapDoneNs = monotonicNs();
        pub.publishObstacles(info, obstacles);
        pub.publishWaterBodies(info, water);
        pub.publishLabelImage(info, labelView);
        const int64_t objectsDoneNs = monotonicNs();
        health.framesPublished = sequence;
        pub.publishHealth(health);
        frameTimes->map.push_back(mapDoneNs - startNs);
        frameTimes->objects.push_back(objectsDoneNs - mapDoneNs);
        frameTimes->health.push_back(monotonicNs() - objectsDoneNs);
    };
    publishFrame(0);
    std::this_thread::sleep_for(kReliableSyncTime);
    const int64_t measuredFromNs = realtimeNs();
    if (write(startFd, &measuredFromNs, sizeof(measuredFromNs)) !=
        static_cast<ssize_t>(sizeof(measuredFromNs)))
        std::perror("canopy-dds-bench: start pipe");
    frameTimes = &times;
    auto next = std::chrono::steady_clock::now();
    for (int i = 0; i < options.samples; ++i) {
        publishFrame(static_cast<uint64_t>(i));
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

// True once the subscriber reports every reader matched; false when it
// reports a timeout, closes the pipe without a word, or timeoutNs passes.
int runPublisher(const BenchOptions& options, pid_t child, int readyFd, int startFd) {
    DdsConfig config;
    config.domainId = options.domainId;
    config.framePeriodS = 1.0 / options.rateHz;
    config.publishLabelImage = true;
    config.sharedMemory = options.sharedMemory;
    auto pub = Publisher::create(config);
    if (!pub) {
        std::fprintf(stderr, "canopy-dds-bench: %s\n", pub.error().message.c_str());
        kill(child, SIGKILL);
        waitpid(child, nullptr, 0);
        return kExitFailed;
    }
    printTransport("publisher", (*pub)->sharedMemoryActive(), (*pub)->transportNote());
    WriteTimes times;
    const bool matched = matchedWithinDiscovery(**pub);
    char readyByte = 0;
    const bool ready = readWithin(readyFd, &readyByte, 1, kDiscoveryTimeoutNs) && readyByte == 'r';
    close(readyFd);
    if (matched && ready) {
        // Over iceoryx, RouDi connects the publisher and subscriber ports in
        // its own discovery loop (every 100 ms by default), after DDS has
        // matched both sides; a sample written before is not delivered.
        if ((*pub)->sharedMemoryActive()) std::this_thread::sleep_for(kShmConnectTime);
        publishAll(**pub, options, startFd, times);
    } else {
        std::fprintf(stderr, "canopy-dds-bench: the subscriber process never matched (%s)\n",
                     matched ? "its readers did not match our writers"
                             : "our writers did not match its readers");
    }
    close(startFd);  // unsent: the subscriber's wait for the start ends
    const int childStatus = reap(child, kMarginNs + kDiscoveryTimeoutNs);
    const Summary map = summarise(times.map);
    const Summary objects = summarise(times.objects);
    const Summary health = summarise(times.health);
    const PublisherStats s = (*pub)->stats();
    std::printf(
        "canopy-dds-bench: write time publishMap (TerrainMap + ROS grid) p50 %.3f p99 %.3f max "
        "%.3f ms; objects (obstacles + markers + water + labels) p50 %.3f p99 %.3f max %.3f ms; "
        "publishHealth p50 %.3f p99 %.3f max %.3f ms\n",
        map.p50Ms, map.p99Ms, map.maxMs, objects.p50Ms, objects.p99Ms, objects.maxMs, health.p50Ms,
        health.p99Ms, health.maxMs);
    const uint64_t failed = s.mapsFailed + s.rosGridsFailed + s.healthFailed + s.obstaclesFailed +
                            s.waterFailed + s.labelImagesFailed + s.rosMarkersFailed;
    std::printf("canopy-dds-bench: failed writes %llu\n", static_cast<unsigned long long>(failed));
    const bool ok = childStatus == EXIT_SUCCESS && failed == 0;
    return ok ? EXIT_SUCCESS : kExitFailed;
}

int run(int argc, char** argv) {
    BenchOptions options;
    if (auto exit = parseArgs(argc, argv, options)) return *exit;
    if (options.realtimePriority > 0) {
        const sched_param param{options.realtimePriority};
        if (sched_setscheduler(0, SCHED_FIFO, &param) != 0) {
            std::fprintf(stderr, "canopy-dds-bench: --realtime %d: sched_setscheduler: %s\n",
                         options.realtimePriority, std::strerror(errno));
            return kExitFailed;
        }
    }
    std::printf(
        "canopy-dds-bench: %d samples per topic at %.1f Hz, domain %u, two processes, %s, %s\n",
        options.samples, options.rateHz, options.domainId,
        options.sharedMemory ? "shared memory requested" : "network",
        options.realtimePriority > 0
            ? ("SCHED_FIFO " + std::to_string(options.realtimePriority)).c_str()
            : "normal scheduling");
    std::fflush(stdout);
    int readyPipe[2] = {-1, -1};  // subscriber -> publisher: its readers matched
    int startPipe[2] = {-1, -1};  // publisher -> subscriber: measured samples start
    if (pipe(readyPipe) != 0 || pipe(startPipe) != 0) {
        std::perror("canopy-dds-bench: pipe");
        return kExitFailed;
    }
    const pid_t child = fork();  // before any DDS entity: Cyclone's threads do not survive fork
    if (child < 0) {
        std::perror("canopy-dds-bench: fork");
        return kExitFailed;
    }
    if (child == 0) {
        close(readyPipe[0]);
        close(startPipe[1]);
        std::_Exit(runSubscriber(options, readyPipe[1], startPipe[0]));
    }
    close(readyPipe[1]);
    close(startPipe[0]);
    return runPublisher(options, child, readyPipe[0], startPipe[1]);
}

}  // namespace

int main(int argc, char** argv) {
    return canopy::tools::runMain("canopy-dds-bench", [&] { return run(argc, argv); });
}
