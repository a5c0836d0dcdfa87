// canopy-security-bench: the latency cost of DDS Security, measured the way
// Canopy runs: a publisher process with the canopyd identity and a planner
// process with the planner identity, over loopback, first with the plain
// configuration, then with the same plus each identity's <Security> section.
//
//   canopy-security-bench --loopback XML --credentials DIR
//                         [--samples N (150)] [--rate-hz F (15)] [--domain D (206)]
//
// Per configuration it prints the TerrainMap (280 KB), Health and ROS grid
// publish-to-receive latency (DDS source timestamp to take, same host clock)
// p50/p99/max, the writer's publishMap time (serialise, encrypt, send) and
// the time from start to the first map (discovery, and with security the
// handshake and key exchange). Maps before the first one received are not
// measured: with security the keys are still being exchanged then.
// Exit 0 when both runs delivered N maps, 1 otherwise, 2 on bad arguments.
//
// Internal roles (spawned by the above, one process each):
//   canopy-security-bench --role publisher DOMAIN RATE_HZ
//   canopy-security-bench --role planner DOMAIN SAMPLES
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "canopy/common/clock.h"
#include "canopy/dds/publisher.h"
#include "canopy/dds/subscriber.h"
#include "canopy/test/dds_domains.h"
#include "canopy/tools/cli.h"
#include "security_harness.h"

namespace canopy::security_test {
namespace {

using canopy::tools::kExitOk;
using canopy::tools::kExitUsage;
constexpr int kExitFailed = canopy::tools::kExitData;
constexpr int kGridCells = 200;
constexpr float kCellM = 0.1f;
constexpr int kClassCount = 5;
constexpr int kCostLevels = 101;
constexpr int64_t kWaitSliceNs = 100 * kNsPerMs;
constexpr int64_t kFirstMapTimeoutNs = 30 * kNsPerS;  // secure discovery on a loaded machine
constexpr int64_t kStopNs = 15 * kNsPerS;
constexpr double kNsPerMsD = 1e6;
constexpr int kWarmupWrites = 10;  // writes before the planner can have matched

std::atomic<bool> gStop{false};
void onStopSignal(int /*signal*/) {
    gStop = true;
}

struct Percentiles {
    double p50Ms = 0.0;
    double p99Ms = 0.0;
    double maxMs = 0.0;
};

Percentiles percentiles(std::vector<int64_t> ns) {
    if (ns.empty()) return {};
    std::sort(ns.begin(), ns.end());
    const auto at = [&](double fraction) {
        const auto index =
            static_cast<size_t>(std::lround(fraction * static_cast<double>(ns.size() - 1)));
        return static_cast<double>(ns[index]) / kNsPerMsD;
    };
    return {at(0.5), at(0.99), static_cast<double>(ns.back()) / kNsPerMsD};
}

algo::TerrainGrid makeGrid() {
    algo::TerrainGrid grid;
    grid.allocate(kGridCells, kGridCells);
    grid.cellM = kCellM;
    grid.originYM = -static_cast<float>(kGridCells) * kCellM / 2.0f;
    for (size_t i = 0; i < grid.cellCount(); ++i) {
        grid.classId[i] = static_cast<uint8_t>(i % kClassCount);
        grid.confidence[i] = static_cast<uint8_t>(i);
        grid.heightM[i] = static_cast<float>(i % 1000) * 1e-3f;
        grid.cost[i] = static_cast<int8_t>(i % kCostLevels);
    }
    return grid;
}

// Publishes a map and a health sample per period until SIGTERM, then prints
// "publisher: publish_map_p50_ms=.. p99 max" (writes after the warm-up).
int runPublisher(uint32_t domainId, double rateHz) {
    dds::DdsConfig config;
    config.domainId = domainId;
    config.framePeriodS = 1.0 / rateHz;
    auto pub = dds::Publisher::create(config);
    if (!pub.ok()) {
        std::printf("publisher: %s\n", pub.error().message.c_str());
        return kExitFailed;
    }
    const algo::TerrainGrid grid = makeGrid();
    dds::Health health;
    std::vector<int64_t> writeNs;
    const auto periodNs = static_cast<int64_t>(static_cast<double>(kNsPerS) / rateHz);
    int64_t nextNs = monotonicNs();
    for (uint64_t i = 0; !gStop; ++i) {
        dds::MapHeaderInfo info;
        info.captureRealtimeNs = realtimeNs();
        info.sequence = i;
        const int64_t startNs = monotonicNs();
        (*pub)->publishMap(info, grid);
        if (i >= kWarmupWrites && (*pub)->stats().mapSubscribers > 0) {
            writeNs.push_back(monotonicNs() - startNs);
        }
        (*pub)->publishHealth(health);
        nextNs += periodNs;
        std::this_thread::sleep_for(
            std::chrono::nanoseconds(std::max<int64_t>(0, nextNs - monotonicNs())));
    }
    const Percentiles p = percentiles(writeNs);
    std::printf("publisher: writes=%zu publish_map_p50_ms=%.3f p99=%.3f max=%.3f failed=%llu\n",
                writeNs.size(), p.p50Ms, p.p99Ms, p.maxMs,
                static_cast<unsigned long long>((*pub)->stats().mapsFailed));
    return kExitOk;
}

void printLine(const char* what, size_t count, const std::vector<int64_t>& ns) {
    const Percentiles p = percentiles(ns);
    std::printf("planner: %-18s n=%zu p50_ms=%.3f p99_ms=%.3f max_ms=%.3f\n", what, count, p.p50Ms,
                p.p99Ms, p.maxMs);
}

// Takes SAMPLES maps after the first one and prints their latencies.
int runPlanner(uint32_t domainId, int samples) {
    const int64_t startNs = monotonicNs();
    dds::SubscriberConfig config;
    config.domainId = domainId;
    config.rosGridTopic = "canopy/costmap";
    auto sub = dds::Subscriber::create(config);
    if (!sub.ok()) {
        std::printf("planner: %s\n", sub.error().message.c_str());
        return kExitFailed;
    }
    static dds::ReceivedMap map;  // ~280 KB: off the stack
    dds::ReceivedHealth health;
    dds::ReceivedRosGrid grid;
    std::vector<int64_t> mapNs;
    std::vector<int64_t> healthNs;
    std::vector<int64_t> gridNs;
    int64_t firstMapNs = -1;
    uint64_t firstSequence = 0;
    uint64_t lastSequence = 0;
    while (!gStop && static_cast<int>(mapNs.size()) < samples) {
        if (firstMapNs < 0 && monotonicNs() - startNs > kFirstMapTimeoutNs) break;
        (*sub)->waitForData(kWaitSliceNs);
        while ((*sub)->takeMap(map)) {
            if (firstMapNs < 0) {
                firstMapNs = monotonicNs() - startNs;
                firstSequence = map.header.sequence;
                continue;  // keys may have been exchanged just now: not measured
            }
            mapNs.push_back(map.receiveRealtimeNs - map.sourceTimestampNs);
            lastSequence = map.header.sequence;
        }
        while ((*sub)->takeHealth(health)) {
            if (firstMapNs >= 0)
                healthNs.push_back(health.receiveRealtimeNs - health.sourceTimestampNs);
        }
        while ((*sub)->takeRosGrid(grid)) {
            if (firstMapNs >= 0) gridNs.push_back(grid.receiveRealtimeNs - grid.sourceTimestampNs);
        }
    }
    printLine("terrain_map", mapNs.size(), mapNs);
    printLine("health", healthNs.size(), healthNs);
    printLine("ros_costmap", gridNs.size(), gridNs);
    const uint64_t span = mapNs.empty() ? 0 : lastSequence - firstSequence;
    std::printf("planner: first_map_ms=%lld maps=%zu lost=%llu\n",
                static_cast<long long>(firstMapNs / kNsPerMs), mapNs.size(),
                static_cast<unsigned long long>(span - std::min<uint64_t>(span, mapNs.size())));
    return static_cast<int>(mapNs.size()) >= samples ? kExitOk : kExitFailed;
}

struct Options {
    std::string loopback;
    std::string credentials;
    int samples = 150;
    double rateHz = 15.0;
    uint32_t domainId = canopy::test::domain::kSecurityBench;
};

std::string selfPath() {
    return std::filesystem::read_symlink("/proc/self/exe").string();
}

// One configuration: publisher and planner processes with these URIs.
bool runConfiguration(const Options& options, const std::string& name, const std::string& pubUri,
                      const std::string& subUri, const ScratchDir& dir) {
    Child publisher({selfPath(), "--role", "publisher", std::to_string(options.domainId),
                     std::to_string(options.rateHz)},
                    {{"CYCLONEDDS_URI", pubUri}}, dir.path() / (name + "-publisher.log"));
    Child planner({selfPath(), "--role", "planner", std::to_string(options.domainId),
                   std::to_string(options.samples)},
                  {{"CYCLONEDDS_URI", subUri}}, dir.path() / (name + "-planner.log"));
    const auto runNs = static_cast<int64_t>(static_cast<double>(options.samples) / options.rateHz *
                                            static_cast<double>(kNsPerS));
    const auto plannerCode = planner.waitExit(kFirstMapTimeoutNs + 2 * runNs + kStopNs);
    publisher.signal(SIGTERM);
    const auto publisherCode = publisher.waitExit(kStopNs);
    std::printf("== %s (%d maps at %.1f Hz, domain %u)\n", name.c_str(), options.samples,
                options.rateHz, options.domainId);
    std::fputs(planner.log().c_str(), stdout);
    std::fputs(publisher.log().c_str(), stdout);
    return plannerCode == std::optional<int>(kExitOk) &&
           publisherCode == std::optional<int>(kExitOk);
}

constexpr const char* kSynopsis =
    "usage: canopy-security-bench --loopback XML --credentials DIR [--samples N] [--rate-hz F] "
    "[--domain D]\n";

// The child roles this binary runs itself as (runConfiguration).
int runRole(const std::vector<std::string>& role) {
    struct sigaction action {};
    action.sa_handler = onStopSignal;
    sigaction(SIGTERM, &action, nullptr);
    sigaction(SIGINT, &action, nullptr);
    const auto domainId = static_cast<uint32_t>(std::stoul(role[1]));
    if (role[0] == "publisher") return runPublisher(domainId, std::stod(role[2]));
    return runPlanner(domainId, std::stoi(role[2]));
}

int benchMain(int argc, char** argv) {
    Options options;
    canopy::tools::CommandLine cli("canopy-security-bench", kSynopsis,
                                   "Map latency over the loopback config, plain and with DDS "
                                   "Security (publisher and planner processes).");
    CLI::App& app = cli.app();
    app.add_option("--loopback", options.loopback, "Cyclone loopback XML");
    app.add_option("--credentials", options.credentials, "make-security.sh output");
    app.add_option("--samples", options.samples, "maps per configuration")
        ->check(CLI::PositiveNumber);
    app.add_option("--rate-hz", options.rateHz, "publish rate")->check(CLI::PositiveNumber);
    app.add_option("--domain", options.domainId, "DDS domain")->check(canopy::tools::kUnsigned);
    // Internal, not in --help: the child processes runConfiguration starts,
    // "--role publisher DOMAIN RATE_HZ" and "--role planner DOMAIN SAMPLES".
    std::vector<std::string> role;
    app.add_option("--role", role)->expected(3)->group("");
    if (auto exit = cli.parse(argc, argv)) return *exit;
    if (!role.empty()) {
        if (role[0] != "publisher" && role[0] != "planner") {
            return cli.usageError("--role: publisher or planner, got '" + role[0] + "'");
        }
        return runRole(role);
    }
    if (options.loopback.empty() || options.credentials.empty()) {
        return cli.usageError("--loopback and --credentials are required");
    }
    for (const std::string& path :
         {options.loopback, options.credentials + "/canopyd/cyclonedds-security.xml",
          options.credentials + "/planner/cyclonedds-security.xml"}) {
        if (!std::filesystem::exists(path)) {
            std::fprintf(stderr,
                         "canopy-security-bench: %s does not exist (run make-security.sh)\n",
                         path.c_str());
            return kExitUsage;
        }
    }
    ScratchDir dir("bench");
    const std::string plain = "file://" + options.loopback;
    const auto secure = [&](const char* identity) {
        return plain + ",file://" + options.credentials + "/" + identity +
               "/cyclonedds-security.xml";
    };
    const bool plainOk = runConfiguration(options, "plain", plain, plain, dir);
    const bool secureOk =
        runConfiguration(options, "secure", secure("canopyd"), secure("planner"), dir);
    return plainOk && secureOk ? kExitOk : kExitFailed;
}

}  // namespace
}  // namespace canopy::security_test

int main(int argc, char** argv) {
    return canopy::tools::runMain("canopy-security-bench",
                                  [&] { return canopy::security_test::benchMain(argc, argv); });
}
