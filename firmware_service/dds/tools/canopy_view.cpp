// canopy-view: the planner's view of a running canopyd. Subscribes to every
// topic (terrain_map, health, deadline_miss, obstacles, water_bodies,
// label_image, the ROS 2 grid and markers), prints rates, latencies and
// sequence gaps once per second and a one-line summary at the end, and
// optionally saves what it received (map PNGs with the obstacles and water
// outlines drawn in, label image PNGs, received.csv, obstacles.jsonl,
// water_bodies.jsonl, health.json).
//
// Usage: canopy-view [--domain N] [--prefix canopy] [--sensor-id N|any] [--fps F]
//                    [--duration-s S] [--max-maps N] [--output DIR] [--quiet]
//                    [--ros-grid canopy/costmap|none] [--ros-markers NAME|none]
//                    [--shm] [--no-deadline]
// Exit: 0 at the end of the duration, at --max-maps or on SIGINT/SIGTERM;
//       1 on a DDS or output error; 2 on bad arguments.
#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "canopy/common/clock.h"
#include "canopy/dds/subscriber.h"
#include "canopy/tools/cli.h"
#include "map_image.h"

namespace {

using namespace canopy;
using namespace canopy::dds;

constexpr int kExitDdsError = 1;
constexpr int64_t kWaitSliceNs = 100 * kNsPerMs;  // bounds the reaction to signals
constexpr int64_t kReportPeriodNs = kNsPerS;
constexpr int kPngCompression = 1;  // fast: a map a frame must keep up
constexpr double kNsPerMsD = 1e6;

// Set by the signal handler, read by the main loop (the only global: a
// signal handler cannot reach anything else).
volatile std::sig_atomic_t gStopRequested = 0;

void onSignal(int /*signal*/) {
    gStopRequested = 1;
}

struct ViewOptions {
    uint32_t domainId = 0;
    std::string prefix = "canopy";
    std::optional<uint32_t> sensorId;
    double fps = 15.0;  // the daemon's frame rate: our requested DEADLINE is 2 periods
    double durationS = std::numeric_limits<double>::infinity();
    uint64_t maxMaps = 0;  // 0: no limit
    std::string outputDir;
    std::string rosGridTopic = DdsConfig{}.rosGridTopic;          // "" (--ros-grid none): not read
    std::string rosObstacleTopic = DdsConfig{}.rosObstacleTopic;  // "" (--ros-markers none)
    bool quiet = false;
    bool sharedMemory = false;  // --shm: iceoryx if iox-roudi runs
    bool deadline = true;       // --no-deadline: match a daemon on shared memory
};

constexpr const char* kSynopsis =
    "usage: canopy-view [--domain N] [--prefix canopy] [--sensor-id N|any] [--fps F]\n"
    "                   [--duration-s S] [--max-maps N] [--output DIR] [--quiet]\n"
    "                   [--ros-grid canopy/costmap|none] [--ros-markers NAME|none]\n"
    "                   [--shm] [--no-deadline]\n";

constexpr const char* kDescription =
    "The planner's view of a running canopyd: rates, latencies and gaps of every topic.\n"
    "Set CYCLONEDDS_URI (e.g. file://.../deploy/cyclonedds-loopback.xml) to pick the network.";

// "none" turns an optional ROS topic off.
std::string topicOrNone(const std::string& name) {
    return name == "none" ? std::string() : name;
}

// Fills `options` from argv; nullopt to run, otherwise the exit code.
std::optional<int> parseArgs(int argc, char** argv, ViewOptions& options) {
    canopy::tools::CommandLine cli("canopy-view", kSynopsis, kDescription);
    CLI::App& app = cli.app();
    std::string sensorId = "any";
    app.add_option("--domain", options.domainId, "DDS domain (default 0)")
        ->check(canopy::tools::kUnsigned);
    app.add_option("--prefix", options.prefix, "topic prefix (default canopy)")
        ->check(canopy::tools::kNonEmpty);
    app.add_option("--sensor-id", sensorId, "read only this sensor (default any)")
        ->check(CLI::IsMember({"any"}) |
                (canopy::tools::kUnsigned & CLI::Range(0U, std::numeric_limits<uint32_t>::max())));
    app.add_option("--fps", options.fps,
                   "the daemon's frame rate (default 15); the map DEADLINE we request is 2 "
                   "periods, which must not be shorter than the daemon's")
        ->check(CLI::PositiveNumber);
    app.add_option("--duration-s", options.durationS, "stop after S seconds (default: never)")
        ->check(CLI::PositiveNumber);
    app.add_option("--max-maps", options.maxMaps, "stop after N maps (default: no limit)")
        ->check(canopy::tools::kUnsigned);
    app.add_option("--output", options.outputDir, "save what is received under DIR")
        ->check(canopy::tools::kNonEmpty);
    std::string rosGrid = options.rosGridTopic;
    std::string rosMarkers = options.rosObstacleTopic;
    app.add_option("--ros-grid", rosGrid, "also read the ROS 2 OccupancyGrid on rt/<name>")
        ->check(canopy::tools::kNonEmpty);
    app.add_option("--ros-markers", rosMarkers,
                   "also read the ROS 2 MarkerArray (default canopy/obstacle_markers)")
        ->check(canopy::tools::kNonEmpty);
    app.add_flag("--quiet", options.quiet, "print only the summary at the end");
    app.add_flag("--shm", options.sharedMemory,
                 "receive over iceoryx shared memory if iox-roudi runs");
    bool noDeadline = false;
    app.add_flag("--no-deadline", noDeadline,
                 "request no map DEADLINE (needed for a daemon with dds.shared_memory)");
    if (auto exit = cli.parse(argc, argv)) return exit;
    options.sensorId.reset();
    if (sensorId != "any") options.sensorId = static_cast<uint32_t>(std::stoul(sensorId));
    options.rosGridTopic = topicOrNone(rosGrid);
    options.rosObstacleTopic = topicOrNone(rosMarkers);
    options.deadline = !noDeadline;
    return std::nullopt;
}

using Json = nlohmann::ordered_json;  // keys in the order written here

// A number rounded to 6 significant digits (the wire's float precision), or
// null for NaN (unknown) and infinities.
template <typename Real>
Json jsonNumber(Real value) {
    const auto wide = static_cast<double>(value);
    if (!std::isfinite(wide)) {
        return nullptr;
    }
    char text[32];
    std::snprintf(text, sizeof(text), "%.6g", wide);
    return std::strtod(text, nullptr);
}

Json headerJson(const SampleHeader& header) {
    return Json{{"sensor_id", header.sensorId},
                {"sequence", header.sequence},
                {"stamp_ns", header.stampRealtimeNs},
                {"frame_id", header.frameId},
                {"capture_to_publish_us", header.captureToPublishNs / kNsPerUs}};
}

// health.json: indented, one key per line at the top level.
void writeHealthJson(std::ostream& out, const ReceivedHealth& received) {
    constexpr int kIndent = 2;
    const Health& h = received.health;
    Json stages = Json::object();
    for (size_t i = 0; i < h.stages.size(); ++i) {
        const auto& stage = h.stages[i];
        stages[kStages[i].name] = Json{{"p50_us", stage.p50Ns / kNsPerUs},
                                       {"p99_us", stage.p99Ns / kNsPerUs},
                                       {"max_us", stage.maxNs / kNsPerUs}};
    }
    const Json health{{"sensor_id", received.header.sensorId},
                      {"sequence", received.header.sequence},
                      {"stamp_ns", received.header.stampRealtimeNs},
                      {"receive_ns", received.receiveRealtimeNs},
                      {"frame_id", received.header.frameId},
                      {"fps", jsonNumber(h.fps)},
                      {"frames_captured", h.framesCaptured},
                      {"frames_processed", h.framesProcessed},
                      {"frames_published", h.framesPublished},
                      {"drops_ring_full", h.dropsRingFull()},
                      {"drops_no_frame_slot", h.dropsNoFrameSlot},
                      {"drops_no_map_slot", h.dropsNoMapSlot},
                      {"drops_stale", h.dropsStale},
                      {"duplicate_writers", h.duplicateWriters},
                      {"source_faults", h.sourceFaults},
                      {"deadline_misses", h.deadlineMisses},
                      {"stages", stages},
                      {"source_state", toString(h.sourceState)},
                      {"stalled_stage", h.stalledStage.data()},
                      {"camera_gain_db", jsonNumber(h.cameraGainDb)},
                      {"camera_shutter_ms", jsonNumber(h.cameraShutterMs)},
                      {"camera_temperature_c", jsonNumber(h.cameraTemperatureC)}};
    out << health.dump(kIndent) << '\n';
}

// One obstacles.jsonl line.
void writeObstaclesJson(std::ostream& out, const ReceivedObstacles& received) {
    const ObstacleListInfo& list = received.list;
    Json line = headerJson(received.header);
    line["receive_ns"] = received.receiveRealtimeNs;
    Json trunks = Json::array();
    for (int i = 0; i < list.trunkCount; ++i) {
        const TrunkInfo& t = list.trunks[static_cast<size_t>(i)];
        trunks.push_back(Json{{"x_m", jsonNumber(t.xM)},
                              {"y_m", jsonNumber(t.yM)},
                              {"diameter_m", jsonNumber(t.diameterM)},
                              {"range_m", jsonNumber(t.rangeM)},
                              {"range_sigma_m", jsonNumber(t.rangeSigmaM)},
                              {"bearing_deg", jsonNumber(t.bearingDeg)},
                              {"tilt_deg", jsonNumber(t.tiltDeg)},
                              {"confidence", jsonNumber(t.confidence)}});
    }
    line["trunks"] = std::move(trunks);
    line["obstacles_dropped"] = list.obstaclesDropped;
    Json obstacles = Json::array();
    for (int i = 0; i < list.obstacleCount; ++i) {
        const ObstacleInfo& o = list.obstacles[static_cast<size_t>(i)];
        obstacles.push_back(Json{{"x_m", jsonNumber(o.xM)},
                                 {"y_m", jsonNumber(o.yM)},
                                 {"min_x_m", jsonNumber(o.minXM)},
                                 {"max_x_m", jsonNumber(o.maxXM)},
                                 {"min_y_m", jsonNumber(o.minYM)},
                                 {"max_y_m", jsonNumber(o.maxYM)},
                                 {"max_height_m", jsonNumber(o.maxHeightM)},
                                 {"cell_count", o.cellCount}});
    }
    line["obstacles"] = std::move(obstacles);
    out << line.dump() << '\n';
}

// One water_bodies.jsonl line.
void writeWaterJson(std::ostream& out, const ReceivedWaterBodies& received) {
    const WaterBodiesInfo& water = received.water;
    Json line = headerJson(received.header);
    Json bodies = Json::array();
    for (int i = 0; i < water.bodyCount; ++i) {
        const WaterBodyInfo& b = water.bodies[static_cast<size_t>(i)];
        Json outline = Json::array();
        for (int v = 0; v < b.outlineCount; ++v) {
            outline.push_back(Json::array({jsonNumber(b.outlineXM[static_cast<size_t>(v)]),
                                           jsonNumber(b.outlineYM[static_cast<size_t>(v)])}));
        }
        bodies.push_back(Json{{"nearest_range_m", jsonNumber(b.nearestRangeM)},
                              {"area_m2", jsonNumber(b.areaM2)},
                              {"confidence", jsonNumber(b.confidence)},
                              {"outline", std::move(outline)}});
    }
    line["bodies"] = std::move(bodies);
    out << line.dump() << '\n';
}

// Saves what arrives under --output: maps/NNNNNN.png (receive order, with
// the frame's obstacles and water outlines drawn in, a colour key, scale bar
// and caption beside and below), labels/NNNNNN.png,
// received.csv (one line per map), obstacles.jsonl and water_bodies.jsonl
// (one line per sample) and health.json (the newest health).
class Recorder {
  public:
    bool open(const std::string& dir) {
        dir_ = dir;
        std::error_code error;
        std::filesystem::create_directories(dir_ / "maps", error);
        std::filesystem::create_directories(dir_ / "labels", error);
        csv_.open(dir_ / "received.csv");
        obstacles_.open(dir_ / "obstacles.jsonl");
        water_.open(dir_ / "water_bodies.jsonl");
        if (error || !csv_ || !obstacles_ || !water_) {
            std::fprintf(stderr, "canopy-view: cannot write to %s\n", dir.c_str());
            return false;
        }
        csv_ << "index,sensor_id,sequence,stamp_ns,receive_ns,capture_to_receive_us,capture_to_"
                "publish_us,"
                "publish_to_receive_us,width,height\n";
        return true;
    }

    bool writeMap(uint64_t index, const ReceivedMap& map, const ObstacleListInfo* obstacles,
                  const WaterBodiesInfo* water) {
        cv::Mat image = renderMap(map.grid);
        drawObjects(map.grid, obstacles, water, image);
        const bool saved = cv::imwrite((dir_ / "maps" / pngName(index)).string(),
                                       annotateMap(image, map.grid, map.header),
                                       {cv::IMWRITE_PNG_COMPRESSION, kPngCompression});
        csv_ << index << ',' << map.header.sensorId << ',' << map.header.sequence << ','
             << map.header.stampRealtimeNs << ',' << map.receiveRealtimeNs << ','
             << (map.receiveRealtimeNs - map.header.stampRealtimeNs) / kNsPerUs << ','
             << map.header.captureToPublishNs / kNsPerUs << ','
             << (map.receiveRealtimeNs - map.sourceTimestampNs) / kNsPerUs << ','
             << map.grid.widthCells << ',' << map.grid.heightCells << '\n';
        csv_.flush();
        return saved && csv_.good();
    }

    bool writeLabels(uint64_t index, const ReceivedLabelImage& labels) {
        return cv::imwrite((dir_ / "labels" / pngName(index)).string(), renderLabels(labels),
                           {cv::IMWRITE_PNG_COMPRESSION, kPngCompression});
    }

    bool writeObstacles(const ReceivedObstacles& received) {
        writeObstaclesJson(obstacles_, received);
        obstacles_.flush();
        return obstacles_.good();
    }

    bool writeWater(const ReceivedWaterBodies& received) {
        writeWaterJson(water_, received);
        water_.flush();
        return water_.good();
    }

    bool writeHealth(const ReceivedHealth& health) {
        const auto tmp = dir_ / "health.json.tmp";
        {
            std::ofstream out(tmp);
            writeHealthJson(out, health);
            if (!out) {
                return false;
            }
        }
        std::error_code error;
        std::filesystem::rename(tmp, dir_ / "health.json", error);
        return !error;
    }

  private:
    static std::string pngName(uint64_t index) {
        char name[32];
        std::snprintf(name, sizeof(name), "%06llu.png", static_cast<unsigned long long>(index));
        return name;
    }

    std::filesystem::path dir_;
    std::ofstream csv_;
    std::ofstream obstacles_;
    std::ofstream water_;
};

// Maps of one sensor_id from more than one writer, taking turns: two
// daemons with one sensor_id. A restart changes the writer once and never
// back; interleaved streams return to a writer seen before.
class InterleaveDetector {
  public:
    // True if this map's writer is one this sensor had before another one.
    bool note(uint32_t sensorId, uint64_t writer) {
        Writers& w = sensors_[sensorId];
        if (w.last == writer) return false;
        const bool returning = std::find(w.seen.begin(), w.seen.end(), writer) != w.seen.end();
        if (!returning) w.seen.push_back(writer);
        w.last = writer;
        return returning;
    }

  private:
    struct Writers {
        uint64_t last = 0;
        std::vector<uint64_t> seen;
    };
    std::map<uint32_t, Writers> sensors_;
};

// Count, sequence gaps and publish->receive latency of one object topic.
struct TopicCounter {
    uint64_t total = 0;
    uint64_t window = 0;
    uint64_t gaps = 0;
    uint64_t outOfOrder = 0;
    std::map<uint32_t, uint64_t> lastSequence;  // per sensor
    std::vector<double> publishToReceiveMs;     // this report period

    void add(const SampleHeader& header, int64_t sourceNs, int64_t receiveNs) {
        const auto [it, first] = lastSequence.try_emplace(header.sensorId, header.sequence);
        if (!first && header.sequence <= it->second) {
            ++outOfOrder;
        } else if (!first) {
            gaps += header.sequence - it->second - 1;
            it->second = header.sequence;
        }
        publishToReceiveMs.push_back(static_cast<double>(receiveNs - sourceNs) / kNsPerMsD);
        ++total;
        ++window;
    }
};

// Latencies of one report period, milliseconds.
struct LatencyWindow {
    std::vector<double> captureToReceive;
    std::vector<double> captureToPublish;
    std::vector<double> publishToReceive;

    void clear() {
        captureToReceive.clear();
        captureToPublish.clear();
        publishToReceive.clear();
    }
};

double median(std::vector<double>& values) {
    if (values.empty()) {
        return std::nan("");
    }
    std::nth_element(values.begin(), values.begin() + static_cast<long>(values.size() / 2),
                     values.end());
    return values[values.size() / 2];
}

double maxOf(const std::vector<double>& values) {
    return values.empty() ? std::nan("") : *std::max_element(values.begin(), values.end());
}

class Viewer {
  public:
    Viewer(const ViewOptions& options, Subscriber& sub) : options_(options), sub_(sub) {}

    int run();

  private:
    bool drain();
    void drainObjects();
    void onMap(const ReceivedMap& map);
    void flushPendingMap();
    void printObjectReport(double periodS);
    void onDeadlineMiss(const ReceivedDeadlineMiss& miss);
    void report(int64_t nowNs);
    void printSummary() const;
    void warnOnIncompatibleQos();
    bool finished(int64_t nowNs) const;

    const ViewOptions& options_;
    Subscriber& sub_;
    Recorder recorder_;
    bool recording_ = false;
    bool outputFailed_ = false;
    ReceivedMap map_;
    ReceivedHealth health_;
    ReceivedDeadlineMiss miss_;
    ReceivedRosGrid rosGrid_;
    uint64_t rosGrids_ = 0;                      // samples on rt/<--ros-grid>
    uint64_t deadlineMissEvents_ = 0;            // samples on <prefix>/deadline_miss
    std::map<uint32_t, uint64_t> lastSequence_;  // per sensor
    uint64_t maps_ = 0;
    uint64_t healthCount_ = 0;
    uint64_t gaps_ = 0;        // missing sequence numbers
    uint64_t outOfOrder_ = 0;  // sequence not above the previous one
    InterleaveDetector interleave_;
    uint64_t interleaved_ = 0;  // maps that returned to an earlier writer of their sensor_id
    uint64_t windowMaps_ = 0;
    uint64_t windowHealth_ = 0;
    LatencyWindow window_;
    int64_t startNs_ = 0;
    int64_t lastReportNs_ = 0;
    uint64_t incompatibleQosSeen_ = 0;
    // Objects: the map PNG of a frame waits for its obstacles and water.
    ReceivedObstacles obstacles_;
    ReceivedWaterBodies water_;
    ReceivedLabelImage labels_;
    ReceivedRosMarkers rosMarkers_;
    TopicCounter obstacleCount_;
    TopicCounter waterCount_;
    TopicCounter labelCount_;
    uint64_t rosMarkerArrays_ = 0;
    ReceivedMap pendingMap_;
    bool havePendingMap_ = false;
    uint64_t pendingIndex_ = 0;
    bool pendingHasObstacles_ = false;
    bool pendingHasWater_ = false;
};

// A writer whose QoS does not match ours is silently ignored by DDS: say so.
void Viewer::warnOnIncompatibleQos() {
    const uint64_t count = sub_.events().incompatibleQos;
    if (count > incompatibleQosSeen_) {
        std::fprintf(stderr,
                     "canopy-view: warning: a writer on these topics has incompatible QoS and is "
                     "ignored (its frame period is longer than --fps %.1f allows?)\n",
                     options_.fps);
        incompatibleQosSeen_ = count;
    }
}

bool sameFrame(const SampleHeader& a, const SampleHeader& b) {
    return a.sensorId == b.sensorId && a.sequence == b.sequence && a.stampRealtimeNs != 0;
}

void Viewer::onMap(const ReceivedMap& map) {
    if (interleave_.note(map.header.sensorId, map.writerHandle) && interleaved_++ == 0) {
        std::fprintf(stderr,
                     "canopy-view: warning: sensor_id %u: maps from two or more DDS writers "
                     "interleave (two daemons with one sensor_id?)\n",
                     map.header.sensorId);
    }
    const auto [it, first] = lastSequence_.try_emplace(map.header.sensorId, map.header.sequence);
    if (!first) {
        const uint64_t previous = it->second;
        if (map.header.sequence <= previous) {
            ++outOfOrder_;
        } else {
            gaps_ += map.header.sequence - previous - 1;
            it->second = map.header.sequence;
        }
    }
    window_.captureToReceive.push_back(
        static_cast<double>(map.receiveRealtimeNs - map.header.stampRealtimeNs) / kNsPerMsD);
    window_.captureToPublish.push_back(static_cast<double>(map.header.captureToPublishNs) /
                                       kNsPerMsD);
    window_.publishToReceive.push_back(
        static_cast<double>(map.receiveRealtimeNs - map.sourceTimestampNs) / kNsPerMsD);
    if (recording_) {
        flushPendingMap();
        pendingMap_ = map;
        pendingIndex_ = maps_;
        havePendingMap_ = true;
        pendingHasObstacles_ = sameFrame(obstacles_.header, map.header);
        pendingHasWater_ = sameFrame(water_.header, map.header);
    }
    ++maps_;
    ++windowMaps_;
}

// Writes the held-back map, with the objects of the same frame if they came.
void Viewer::flushPendingMap() {
    if (!havePendingMap_) {
        return;
    }
    havePendingMap_ = false;
    if (!recorder_.writeMap(pendingIndex_, pendingMap_,
                            pendingHasObstacles_ ? &obstacles_.list : nullptr,
                            pendingHasWater_ ? &water_.water : nullptr)) {
        outputFailed_ = true;
    }
}

void Viewer::drainObjects() {
    while (sub_.takeObstacles(obstacles_)) {
        obstacleCount_.add(obstacles_.header, obstacles_.sourceTimestampNs,
                           obstacles_.receiveRealtimeNs);
        pendingHasObstacles_ = havePendingMap_ && sameFrame(obstacles_.header, pendingMap_.header);
        if (recording_ && !recorder_.writeObstacles(obstacles_)) {
            outputFailed_ = true;
        }
    }
    while (sub_.takeWaterBodies(water_)) {
        waterCount_.add(water_.header, water_.sourceTimestampNs, water_.receiveRealtimeNs);
        pendingHasWater_ = havePendingMap_ && sameFrame(water_.header, pendingMap_.header);
        if (recording_ && !recorder_.writeWater(water_)) {
            outputFailed_ = true;
        }
    }
    if (pendingHasObstacles_ && pendingHasWater_) {
        flushPendingMap();
    }
    while (sub_.takeLabelImage(labels_)) {
        if (recording_ && !recorder_.writeLabels(labelCount_.total, labels_)) {
            outputFailed_ = true;
        }
        labelCount_.add(labels_.header, labels_.sourceTimestampNs, labels_.receiveRealtimeNs);
    }
    while (sub_.takeRosMarkers(rosMarkers_)) {
        ++rosMarkerArrays_;
    }
}

// The daemon's own report of a late frame (not a DDS deadline event).
void Viewer::onDeadlineMiss(const ReceivedDeadlineMiss& miss) {
    ++deadlineMissEvents_;
    if (!options_.quiet) {
        std::printf(
            "canopy-view: deadline miss sensor=%u frame=%llu stage=%s late=%.3f ms "
            "end_to_end=%.3f ms\n",
            miss.header.sensorId, static_cast<unsigned long long>(miss.frameSequence),
            miss.stage.c_str(), static_cast<double>(miss.latenessNs) / kNsPerMsD,
            static_cast<double>(miss.endToEndNs) / kNsPerMsD);
    }
}

// Takes everything available. False on a DDS error.
bool Viewer::drain() {
    while ((options_.maxMaps == 0 || maps_ < options_.maxMaps) && sub_.takeMap(map_)) {
        onMap(map_);
    }
    while (sub_.takeHealth(health_)) {
        ++healthCount_;
        ++windowHealth_;
        if (recording_ && !recorder_.writeHealth(health_)) {
            outputFailed_ = true;
        }
    }
    while (sub_.takeDeadlineMiss(miss_)) {
        onDeadlineMiss(miss_);
    }
    while (sub_.takeRosGrid(rosGrid_)) {
        ++rosGrids_;
    }
    drainObjects();
    return !sub_.lastError().has_value();
}

void Viewer::report(int64_t nowNs) {
    if (!options_.quiet) {
        const SubscriberEvents events = sub_.events();
        const double periodS =
            static_cast<double>(nowNs - lastReportNs_) / static_cast<double>(kNsPerS);
        std::printf(
            "canopy-view: t=%.1fs maps=%llu (%.1f/s) health=%llu | capture->receive p50 %.2f max "
            "%.2f ms"
            " | capture->publish p50 %.2f ms | publish->receive p50 %.3f max %.3f ms | gaps=%llu"
            " out_of_order=%llu deadline_missed=%llu writers=%d\n",
            static_cast<double>(nowNs - startNs_) / static_cast<double>(kNsPerS),
            static_cast<unsigned long long>(maps_), static_cast<double>(windowMaps_) / periodS,
            static_cast<unsigned long long>(healthCount_), median(window_.captureToReceive),
            maxOf(window_.captureToReceive), median(window_.captureToPublish),
            median(window_.publishToReceive), maxOf(window_.publishToReceive),
            static_cast<unsigned long long>(gaps_), static_cast<unsigned long long>(outOfOrder_),
            static_cast<unsigned long long>(events.deadlineMissed), events.aliveMapWriters);
        printObjectReport(periodS);
        std::fflush(stdout);
    }
    window_.clear();
    windowMaps_ = 0;
    windowHealth_ = 0;
    lastReportNs_ = nowNs;
}

// One line for the object topics: rate, publish->receive median and gaps.
void Viewer::printObjectReport(double periodS) {
    const auto line = [&](const char* name, TopicCounter& c) {
        std::printf(" %s=%llu (%.1f/s p50 %.3f ms gaps=%llu)", name,
                    static_cast<unsigned long long>(c.total),
                    static_cast<double>(c.window) / periodS, median(c.publishToReceiveMs),
                    static_cast<unsigned long long>(c.gaps));
        c.window = 0;
        c.publishToReceiveMs.clear();
    };
    std::printf("canopy-view:  ");
    line("obstacles", obstacleCount_);
    line("water", waterCount_);
    line("labels", labelCount_);
    std::printf(" ros_markers=%llu\n", static_cast<unsigned long long>(rosMarkerArrays_));
}

void Viewer::printSummary() const {
    const SubscriberEvents events = sub_.events();
    std::printf(
        "canopy-view: maps=%llu health=%llu gaps=%llu out_of_order=%llu deadline_missed=%llu "
        "liveliness_lost=%llu deadline_miss_events=%llu ros_grids=%llu obstacles=%llu water=%llu "
        "labels=%llu object_gaps=%llu ros_markers=%llu shm=%d interleaved=%llu\n",
        static_cast<unsigned long long>(maps_), static_cast<unsigned long long>(healthCount_),
        static_cast<unsigned long long>(gaps_), static_cast<unsigned long long>(outOfOrder_),
        static_cast<unsigned long long>(events.deadlineMissed),
        static_cast<unsigned long long>(events.livelinessLost),
        static_cast<unsigned long long>(deadlineMissEvents_),
        static_cast<unsigned long long>(rosGrids_),
        static_cast<unsigned long long>(obstacleCount_.total),
        static_cast<unsigned long long>(waterCount_.total),
        static_cast<unsigned long long>(labelCount_.total),
        static_cast<unsigned long long>(obstacleCount_.gaps) + waterCount_.gaps + labelCount_.gaps,
        static_cast<unsigned long long>(rosMarkerArrays_), sub_.sharedMemoryActive() ? 1 : 0,
        static_cast<unsigned long long>(interleaved_));
    std::fflush(stdout);
}

bool Viewer::finished(int64_t nowNs) const {
    const double elapsedS = static_cast<double>(nowNs - startNs_) / static_cast<double>(kNsPerS);
    return gStopRequested != 0 || elapsedS >= options_.durationS ||
           (options_.maxMaps != 0 && maps_ >= options_.maxMaps);
}

int Viewer::run() {
    if (!options_.outputDir.empty()) {
        recording_ = recorder_.open(options_.outputDir);
        if (!recording_) {
            return kExitDdsError;
        }
    }
    startNs_ = lastReportNs_ = monotonicNs();
    for (int64_t nowNs = startNs_; !finished(nowNs); nowNs = monotonicNs()) {
        const double leftS = options_.durationS -
                             static_cast<double>(nowNs - startNs_) / static_cast<double>(kNsPerS);
        const auto sliceNs =
            static_cast<int64_t>(std::min(static_cast<double>(kWaitSliceNs), leftS * 1e9));
        sub_.waitForData(std::max<int64_t>(sliceNs, 0));
        if (!drain()) {
            std::fprintf(stderr, "canopy-view: %s\n", sub_.lastError()->message.c_str());
            printSummary();
            return kExitDdsError;
        }
        warnOnIncompatibleQos();
        if (monotonicNs() - lastReportNs_ >= kReportPeriodNs) {
            report(monotonicNs());
        }
    }
    drainObjects();  // the objects of the last map may still be in flight
    if (recording_) {
        flushPendingMap();
    }
    printSummary();
    if (outputFailed_) {
        std::fprintf(stderr, "canopy-view: some outputs could not be written to %s\n",
                     options_.outputDir.c_str());
        return kExitDdsError;
    }
    return EXIT_SUCCESS;
}

void installSignalHandlers() {
    struct sigaction action = {};
    action.sa_handler = onSignal;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
}

int run(int argc, char** argv) {
    ViewOptions options;
    if (auto exit = parseArgs(argc, argv, options)) return *exit;
    installSignalHandlers();
    SubscriberConfig config;
    config.domainId = options.domainId;
    config.topicPrefix = options.prefix;
    config.sensorId = options.sensorId;
    config.framePeriodS = 1.0 / options.fps;
    config.rosGridTopic = options.rosGridTopic;
    config.rosObstacleTopic = options.rosObstacleTopic;
    config.sharedMemory = options.sharedMemory;
    config.deadline = options.deadline;
    auto sub = Subscriber::create(config);
    if (!sub) {
        std::fprintf(stderr, "canopy-view: %s\n", sub.error().message.c_str());
        return kExitDdsError;
    }
    if (!(*sub)->transportNote().empty()) {
        std::fprintf(stderr, "canopy-view: warning: %s\n", (*sub)->transportNote().c_str());
    }
    Viewer viewer(options, **sub);
    return viewer.run();
}

}  // namespace

int main(int argc, char** argv) {
    return canopy::tools::runMain("canopy-view", [&] { return run(argc, argv); });
}
