// TOML config reader. Each [table] is read by a TableReader that knows its
// keys; whatever it did not consume is reported as unknown, with its line.
#include "canopy/service/config.h"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "canopy/common/regular_file.h"

namespace canopy::service {
namespace {

class ErrorList {
  public:
    explicit ErrorList(std::string file) : file_(std::move(file)) {}
    void add(const toml::source_region& where, const std::string& key, const std::string& what) {
        std::ostringstream os;
        os << file_ << ':' << where.begin.line << ':' << where.begin.column << ": key '" << key
           << "': " << what;
        lines_.push_back(os.str());
    }
    void addPlain(const std::string& what) { lines_.push_back(file_ + ": " + what); }
    bool empty() const { return lines_.empty(); }
    std::string joined() const {
        std::string out;
        for (const auto& l : lines_) out += (out.empty() ? "" : "\n") + l;
        return out;
    }
    const std::string& file() const { return file_; }

  private:
    std::string file_;
    std::vector<std::string> lines_;
};

class TableReader {
  public:
    TableReader(const toml::table* table, std::string path, ErrorList& errors)
        : table_(table), path_(std::move(path)), errors_(errors) {}

    ~TableReader() { reportUnknown(); }
    TableReader(const TableReader&) = delete;
    TableReader& operator=(const TableReader&) = delete;

    TableReader sub(const char* key) {
        used_.insert(key);
        const toml::node* n = table_ ? table_->get(key) : nullptr;
        if (n && !n->is_table()) {
            errors_.add(n->source(), qualified(key), "must be a table");
            n = nullptr;
        }
        return TableReader(n ? n->as_table() : nullptr, qualified(key), errors_);
    }

    template <typename T>
    void number(const char* key, T& out, T min, T max) {
        const toml::node* n = find(key);
        if (!n) return;
        double v = 0.0;
        if (n->is_integer()) {
            v = static_cast<double>(n->as_integer()->get());
        } else if (n->is_floating_point() && !std::is_integral_v<T>) {
            v = n->as_floating_point()->get();
        } else {
            errors_.add(n->source(), qualified(key),
                        std::is_integral_v<T> ? "must be an integer" : "must be a number");
            return;
        }
        if (!(v >= static_cast<double>(min) && v <= static_cast<double>(max))) {
            std::ostringstream os;
            os << "value " << v << " out of range [" << min << ", " << max << "]";
            errors_.add(n->source(), qualified(key), os.str());
            return;
        }
        out = static_cast<T>(v);
    }

    void boolean(const char* key, bool& out) {
        const toml::node* n = find(key);
        if (!n) return;
        if (!n->is_boolean()) {
            errors_.add(n->source(), qualified(key), "must be true or false");
            return;
        }
        out = n->as_boolean()->get();
    }

    void string(const char* key, std::string& out) {
        const toml::node* n = find(key);
        if (!n) return;
        if (!n->is_string()) {
            errors_.add(n->source(), qualified(key), "must be a string");
            return;
        }
        out = n->as_string()->get();
    }

    template <typename E>
    void choice(const char* key, E& out, std::initializer_list<std::pair<const char*, E>> options) {
        const toml::node* n = find(key);
        if (!n) return;
        std::string names;
        for (const auto& [name, value] : options) {
            names += (names.empty() ? "" : ", ") + std::string("\"") + name + "\"";
            if (n->is_string() && n->as_string()->get() == name) {
                out = value;
                return;
            }
        }
        errors_.add(n->source(), qualified(key), "must be one of " + names);
    }

    // Marks a key as handled elsewhere (not reported as unknown).
    void skip(const char* key) { used_.insert(key); }
    ErrorList& errors() { return errors_; }
    const toml::node* node(const char* key) const { return table_ ? table_->get(key) : nullptr; }
    std::string qualified(const std::string& key) const {
        return path_.empty() ? key : path_ + "." + key;
    }

  private:
    const toml::node* find(const char* key) {
        used_.insert(key);
        return table_ ? table_->get(key) : nullptr;
    }

    void reportUnknown() {
        if (!table_) return;
        for (auto&& [k, v] : *table_) {
            if (!used_.count(std::string(k.str()))) {
                errors_.add(k.source(), qualified(std::string(k.str())), "unknown key");
            }
        }
    }

    const toml::table* table_;
    std::string path_;
    ErrorList& errors_;
    std::set<std::string> used_;
};

constexpr int kMaxPool = 64;
constexpr int kMaxImageSidePx = 4096;
constexpr int kMaxPriority = 99;
constexpr int kMaxCpu = 1023;

void readService(TableReader t, ServiceConfig& c) {
    constexpr double kMinDeadlineMs = 1.0;
    constexpr double kMaxDeadlineMs = 10'000.0;
    constexpr int kMaxIntervalMs = 60'000;
    constexpr int kMaxEvents = 1'000'000;
    constexpr double kMaxRunS = 1e7;
    t.number<uint32_t>("sensor_id", c.sensorId, 0, UINT32_MAX);
    t.string("state_dir", c.stateDir);
    t.number("deadline_ms", c.deadlineMs, kMinDeadlineMs, kMaxDeadlineMs);
    if (const auto* n = t.node("frame_rate_hz")) {
        t.skip("frame_rate_hz");
        t.errors().add(n->source(), t.qualified("frame_rate_hz"),
                       "replaced by service.deadline_ms (exposure to dds_write, ms); the frame "
                       "rate comes from the source (source.camera.fps or the sequence's fps)");
    }
    t.number("pool_frames", c.poolFrames, 2, kMaxPool);
    t.number("pool_results", c.poolResults, 2, kMaxPool);
    t.boolean("lock_memory", c.lockMemory);
    t.number("status_interval_ms", c.statusIntervalMs, 50, kMaxIntervalMs);
    t.number("capture_timeout_ms", c.captureTimeoutMs, 10, kMaxIntervalMs);
    t.number("max_miss_events", c.maxMissEvents, 1, kMaxEvents);
    t.number("run_duration_s", c.runDurationS, 0.0, kMaxRunS);
}

// <name>_mode, <valueKey> (dB or ms) and <name>_raw of one camera feature.
void readFeature(TableReader& t, const std::string& name, const char* valueKey,
                 drivers::FeatureSetting& f, float maxValue) {
    t.choice<drivers::FeatureMode>((name + "_mode").c_str(), f.mode,
                                   {{"manual", drivers::FeatureMode::kManual},
                                    {"auto", drivers::FeatureMode::kAuto},
                                    {"one-push", drivers::FeatureMode::kOnePush}});
    t.number(valueKey, f.value, 0.0F, maxValue);
    t.number<int64_t>((name + "_raw").c_str(), f.raw, -1, UINT32_MAX);
}

// [source.camera]: Bumblebee2 set-up, exposure and recovery (docs/config.md).
void readSourceCamera(TableReader t, CameraSourceSettings& s) {
    constexpr double kMaxFps = 60.0;
    constexpr int kMaxDmaBuffers = 64;
    constexpr float kMaxGainDb = 48.0F;
    constexpr float kMaxShutterMs = 1000.0F;
    constexpr int64_t kMaxMs = 600'000;
    drivers::Bumblebee2Config& b = s.bumblebee;
    std::string guid;
    t.string("guid", guid);
    if (!guid.empty()) {
        try {
            size_t used = 0;
            b.guid = std::stoull(guid, &used, 0);
            if (used != guid.size()) throw std::invalid_argument(guid);
        } catch (const std::exception&) {
            t.errors().add(t.node("guid")->source(), t.qualified("guid"),
                           "must be a hex GUID like \"0x00b09d0100a1b2c3\" (or \"\" for the first "
                           "Bumblebee2)");
        }
    }
    t.number("fps", b.fps, 1.0, kMaxFps);
    t.number("dma_buffers", b.dmaBuffers, 1, kMaxDmaBuffers);
    bool zeroLeft = b.polarizer0degLeft;
    t.choice<bool>("polarizer_0deg_side", zeroLeft, {{"left", true}, {"right", false}});
    b.polarizer0degLeft = zeroLeft;
    t.choice<drivers::StereoOrder>("image_order", b.imageOrder,
                                   {{"left-first", drivers::StereoOrder::kLeftFirst},
                                    {"right-first", drivers::StereoOrder::kRightFirst}});
    t.choice<uint32_t>("byte_order", b.byteOrder,
                       {{"native", 0x80000001U}, {"swapped", 0x80000000U}});
    t.boolean("frame_info", b.frameInfo);
    readFeature(t, "gain", "gain_db", b.exposure.gain, kMaxGainDb);
    readFeature(t, "shutter", "shutter_ms", b.exposure.shutter, kMaxShutterMs);
    drivers::AutoExposureConfig& ae = b.autoExposure;
    t.boolean("auto_exposure", ae.enabled);
    t.choice<bool>("ae_meter_side", ae.meterReference, {{"reference", true}, {"polarized", false}});
    t.number("ae_target_level", ae.targetLevel, 1.0, 254.0);
    t.number("ae_min_shutter_ms", ae.minShutterMs, 0.001F, kMaxShutterMs);
    t.number("ae_max_shutter_ms", ae.maxShutterMs, 0.001F, kMaxShutterMs);
    t.number("ae_max_gain_db", ae.maxGainDb, 0.0F, kMaxGainDb);
    t.number("ae_region_x0", ae.regionX0, 0.0, 1.0);
    t.number("ae_region_y0", ae.regionY0, 0.0, 1.0);
    t.number("ae_region_x1", ae.regionX1, 0.0, 1.0);
    t.number("ae_region_y1", ae.regionY1, 0.0, 1.0);
    t.number<int64_t>("lost_after_ms", b.lostAfterMs, 50, kMaxMs);
    t.number("max_consecutive_faults", b.maxConsecutiveFaults, 1, 1000);
    t.number("bandwidth_retries", b.bandwidthRetries, 0, 100);
    t.number<int64_t>("backoff_initial_ms", b.backoffInitialMs, 1, kMaxMs);
    t.number<int64_t>("backoff_max_ms", b.backoffMaxMs, 1, kMaxMs);
    t.number<int64_t>("recovery_timeout_ms", b.recoveryTimeoutMs, 100, kMaxMs);
    t.number("mount_height_m", b.geometry.mountHeightM, 0.0, 10.0);
    t.number("mount_pitch_deg", b.geometry.mountPitchDeg, -90.0, 90.0);
    std::string simPath;
    t.string("sim_path", simPath);
    if (!simPath.empty()) s.simPath = simPath;
    t.number("sim_max_frames", s.simMaxFrames, 0, 10'000);
    t.string("sim_faults", s.simFaults);
    if (auto faults = drivers::parseSimFaults(s.simFaults); !faults) {
        t.errors().add(t.node("sim_faults")->source(), t.qualified("sim_faults"),
                       faults.error().message);
    }
}

void readSource(TableReader t, ServiceConfig& c) {
    t.choice<SourceKind>("kind", c.sourceKind,
                         {{"replay", SourceKind::kReplay},
                          {"sim", SourceKind::kSim},
                          {"dc1394", SourceKind::kDc1394}});
    readSourceCamera(t.sub("camera"), c.camera);
    TableReader r = t.sub("replay");
    std::string path;
    r.string("path", path);
    if (!path.empty()) c.replay.sequenceDir = path;
    r.boolean("loop", c.replay.loop);
    r.choice<drivers::ReplayPacing>("pace", c.replay.pacing,
                                    {{"realtime", drivers::ReplayPacing::kRealTime},
                                     {"fast", drivers::ReplayPacing::kAsFastAsConsumed}});
    r.number("prefetch_frames", c.replay.prefetchFrames, 1, kMaxPool);
    r.number<int64_t>("max_frames", c.replay.maxFrames, 0, INT64_MAX / 2);
    r.boolean("exit_at_end", c.exitAtEnd);
}

void readPerception(TableReader t, ServiceConfig& c) {
    constexpr int kMaxDisparities = 256;
    constexpr int kMinBlockPx = 5;  // the SAD matcher's supported window range
    constexpr int kMaxBlockPx = 31;
    constexpr int kMaxIterations = 100'000;
    algo::PipelineConfig& p = c.pipeline;
    t.string("calibration_file", c.calibrationFile);
    TableReader d = t.sub("disparity");
    d.choice<algo::DisparityAlgorithm>("algorithm", p.disparity.algorithm,
                                       {{"bm", algo::DisparityAlgorithm::kBlockMatching},
                                        {"sgbm", algo::DisparityAlgorithm::kSgbm},
                                        {"sgbm3way", algo::DisparityAlgorithm::kSgbm3Way}});
    d.number("num_disparities", p.disparity.numDisparities, 16, kMaxDisparities);
    d.number("block_size_px", p.disparity.blockSizePx, kMinBlockPx, kMaxBlockPx);
    d.number("texture_threshold", p.disparity.textureThreshold, 0, 10'000);
    d.number("uniqueness_ratio_pct", p.disparity.uniquenessRatioPct, 0, 100);
    d.number("lr_max_diff_px", p.disparity.lrMaxDiffPx, -1, 64);
    d.number("speckle_window_px", p.disparity.speckleWindowPx, 0, 10'000);
    d.number("speckle_range_px", p.disparity.speckleRangePx, 0, 64);
    d.boolean("match_left_band", p.disparity.matchLeftBand);
    if (p.disparity.numDisparities % 16 != 0) {
        if (const auto* n = d.node("num_disparities")) {
            d.errors().add(n->source(), d.qualified("num_disparities"), "must be a multiple of 16");
        }
    }
    if (p.disparity.blockSizePx % 2 == 0) {
        if (const auto* n = d.node("block_size_px")) {
            d.errors().add(n->source(), d.qualified("block_size_px"), "must be odd");
        }
    }
    TableReader g = t.sub("ground");
    g.number("max_height_above_ground_m", p.ground.maxHeightAboveGroundM, 0.0, 5.0);
    g.number("below_ground_disparity_px", p.ground.belowGroundDisparityPx, 0.0, 5.0);
    g.number("max_slope_deviation", p.ground.maxSlopeDeviation, 0.0, 1.0);
    g.number("ransac_iterations", p.ground.ransacIterations, 1, kMaxIterations);
    g.number("ransac_inlier_px", p.ground.ransacInlierPx, 0.1, 50.0);
    g.number<uint32_t>("ransac_seed", p.ground.ransacSeed, 0, UINT32_MAX);
    g.number("min_ground_points", p.ground.minGroundPoints, 2, 10'000'000);
    g.number("max_obstacle_height_m", p.ground.maxObstacleHeightM, 0.0, 50.0);
    g.number("min_inlier_disparities", p.ground.minInlierDisparities, 2, 256);
    g.number("smoothing_alpha", p.ground.smoothingAlpha, 0.0, 0.99);
    g.choice<algo::GroundMethod>(
        "method", p.ground.method,
        {{"ransac", algo::GroundMethod::kRansac}, {"kmeans", algo::GroundMethod::kKmeans}});
    g.number("slope_tracking_alpha", p.ground.slopeTrackingAlpha, 0.0, 0.99);
    g.number("track_hold_frames", p.ground.trackHoldFrames, 0, 1000);
    g.boolean("profile_enabled", p.ground.profileEnabled);
    g.number("profile_search_px", p.ground.profileSearchPx, 0.1, 20.0);
    g.number("profile_window_rows", p.ground.profileWindowRows, 1, 101);
    g.number("profile_min_row_support", p.ground.profileMinRowSupport, 1, 100'000);
    g.number("foot_disparity_tol_px", p.ground.footDisparityTolPx, 0.0, 5.0);
    g.boolean("fill_enabled", p.ground.fillEnabled);
    g.number("fill_min_sides", p.ground.fillMinSides, 1, 4);
    g.number("fill_confidence", p.ground.fillConfidence, 0, 255);
    g.number("fill_max_chroma_dist", p.ground.fillMaxChromaDist, 0.0, 255.0);
    g.number("kmeans_clusters", p.ground.kmeansClusters, 2, 16);
    g.number("kmeans_iterations", p.ground.kmeansIterations, 1, 100);
    g.number("kmeans_epsilon", p.ground.kmeansEpsilon, 0.0, 255.0);
    g.number<uint32_t>("kmeans_seed", p.ground.kmeansSeed, 0, UINT32_MAX);
    g.number("kmeans_sample_step", p.ground.kmeansSampleStep, 1, 16);
    g.number("udisp_obstacle_count", p.ground.uDispObstacleCount, 1, 100'000);
    TableReader tr = t.sub("trunk");
    tr.boolean("enabled", p.trunk.enabled);
    tr.number("min_height_m", p.trunk.minHeightM, 0.1, 50.0);
    tr.number("max_range_m", p.trunk.maxRangeM, 0.5, 100.0);
    tr.number("min_diameter_m", p.trunk.minDiameterM, 0.01, 5.0);
    tr.number("max_diameter_m", p.trunk.maxDiameterM, 0.02, 10.0);
    tr.number("max_tilt_deg", p.trunk.maxTiltDeg, 0.0, 60.0);
    tr.number("join_step_fraction", p.trunk.joinStepFraction, 0.001, 1.0);
    tr.number("fill_tolerance_fraction", p.trunk.fillToleranceFraction, 0.001, 1.0);
    tr.boolean("refine_edges", p.trunk.refineEdges);
    tr.boolean("open_to_image_sides", p.trunk.openToImageSides);
    tr.number("max_carried_frames", p.trunk.maxCarriedFrames, 0, 1000);
    TableReader wa = t.sub("water");
    wa.boolean("enabled", p.water.enabled);
    wa.number("min_polarization_ratio", p.water.minPolarizationRatio, 1.001, 10.0);
    wa.number("max_texture_std", p.water.maxTextureStdDev, 0.1, 255.0);
    wa.number("persistence_alpha", p.water.persistenceAlpha, 0.0, 0.99);
    wa.number("min_body_pixels", p.water.minBodyPixels, 1, 10'000'000);
    wa.number("max_range_m", p.water.maxRangeM, 0.1, 100.0);
    wa.number("fill_gap_m", p.water.fillGapM, 0.0, 20.0);
    wa.number("min_reflection_depth_m", p.water.minReflectionDepthM, 0.01, 10.0);
    wa.number("window_px", p.water.windowPx, 3, 15);
    if (p.water.windowPx % 2 == 0) {
        if (const auto* n = wa.node("window_px")) {
            wa.errors().add(n->source(), wa.qualified("window_px"), "must be odd");
        }
    }
    TableReader m = t.sub("grid");
    m.number("x_min_m", p.grid.xMinM, -100.0, 100.0);
    m.number("x_max_m", p.grid.xMaxM, -100.0, 100.0);
    m.number("y_min_m", p.grid.yMinM, -100.0, 100.0);
    m.number("y_max_m", p.grid.yMaxM, -100.0, 100.0);
    m.number("cell_m", p.grid.cellM, 0.01, 10.0);
    m.number("min_obstacle_pixels", p.grid.minObstaclePixels, 1, 100'000);
    m.number("fill_gap_m", p.grid.fillGapM, 0.0, 20.0);
    if (p.grid.xMaxM <= p.grid.xMinM || p.grid.yMaxM <= p.grid.yMinM) {
        if (const auto* n = m.node("x_max_m") ? m.node("x_max_m") : m.node("y_max_m")) {
            m.errors().add(n->source(), m.qualified("x_max_m"),
                           "grid extent must have max > min on both axes");
        } else {
            m.errors().addPlain("perception.grid: extent must have max > min on both axes");
        }
    }
}

void readDds(TableReader t, ServiceConfig& c) {
    constexpr uint32_t kMaxDomain = 232;  // DDS-RTPS port mapping limit
    t.number<uint32_t>("domain_id", c.dds.domainId, 0, kMaxDomain);
    t.string("topic_prefix", c.dds.topicPrefix);
    t.string("frame_id", c.dds.frameId);
    t.string("ros_grid_topic", c.dds.rosGridTopic);
    t.string("ros_obstacle_topic", c.dds.rosObstacleTopic);
    t.boolean("publish_label_image", c.dds.publishLabelImage);
    t.boolean("shared_memory", c.dds.sharedMemory);
    if (c.dds.topicPrefix.empty()) {
        if (const auto* n = t.node("topic_prefix")) {
            t.errors().add(n->source(), t.qualified("topic_prefix"), "must not be empty");
        }
    }
}

void readThreads(TableReader t, ServiceConfig& c) {
    for (auto& spec : c.threads) {
        TableReader s = t.sub(spec.name);
        s.choice<SchedPolicy>("policy", spec.policy,
                              {{"other", SchedPolicy::kOther},
                               {"fifo", SchedPolicy::kFifo},
                               {"rr", SchedPolicy::kRoundRobin}});
        s.number("priority", spec.priority, 0, kMaxPriority);
        s.number("cpu", spec.cpu, -1, kMaxCpu);
        if (spec.policy == SchedPolicy::kOther) spec.priority = 0;
        if (spec.policy != SchedPolicy::kOther && spec.priority < 1) {
            const auto* n = s.node("priority") ? s.node("priority") : s.node("policy");
            if (n) s.errors().add(n->source(), s.qualified("priority"), "must be 1-99 for fifo/rr");
        }
    }
}

void readTest(TableReader t, ServiceConfig& c) {
    t.number<int64_t>("stall_frame", c.test.stallFrame, -1, INT64_MAX / 2);
    t.number<int64_t>("stall_ms", c.test.stallMs, 0, 600'000);
}

void readCamera(TableReader t, ServiceConfig& c) {
    t.number("image_width", c.imageWidthPx, 16, kMaxImageSidePx);
    t.number("image_height", c.imageHeightPx, 16, kMaxImageSidePx);
}

}  // namespace

Result<ServiceConfig> parseConfig(const std::string& text, const std::string& name,
                                  const LoadOptions& options) {
    toml::table root;
    try {
        root = toml::parse(text, name);
    } catch (const toml::parse_error& e) {
        std::ostringstream os;
        os << name << ':' << e.source().begin.line << ':' << e.source().begin.column
           << ": TOML syntax error: " << e.description();
        return Error{os.str()};
    }
    ServiceConfig c;
    c.sourceFile = name;
    ErrorList errors(name);
    {
        TableReader top(&root, "", errors);
        readService(top.sub("service"), c);
        readCamera(top.sub("camera"), c);
        readSource(top.sub("source"), c);
        readPerception(top.sub("perception"), c);
        readDds(top.sub("dds"), c);
        readThreads(top.sub("threads"), c);
        // [test] injects faults: refused as a whole table unless allowed.
        if (const toml::node* test = root.get("test"); test && !options.allowTestKeys) {
            errors.add(test->source(), "test",
                       "[test] keys inject faults and are refused in a production config "
                       "(canopyd --allow-test-keys allows them, for tests and the soak)");
            top.skip("test");
        } else {
            readTest(top.sub("test"), c);
        }
    }
    if (!errors.empty()) return Error{errors.joined()};
    c.camera.bumblebee.widthPx = c.imageWidthPx;
    c.camera.bumblebee.heightPx = c.imageHeightPx;
    c.replay.expectedWidthPx = c.imageWidthPx;
    c.replay.expectedHeightPx = c.imageHeightPx;
    c.pipeline.camera.widthPx = c.imageWidthPx;
    c.pipeline.camera.heightPx = c.imageHeightPx;
    return c;
}

Result<ServiceConfig> loadConfig(const std::filesystem::path& file, const LoadOptions& options) {
    auto text = readRegularFile(file, kMaxConfigFileBytes);
    if (!text) return Error{text.error().message + " (config file)"};
    auto config = parseConfig(text.value(), file.string(), options);
    if (!config) return config;
    // Relative paths in the config are relative to the config file's folder.
    const auto base = file.parent_path();
    if (!config->replay.sequenceDir.empty() && config->replay.sequenceDir.is_relative()) {
        config->replay.sequenceDir = base / config->replay.sequenceDir;
    }
    if (!config->camera.simPath.empty() && config->camera.simPath.is_relative()) {
        config->camera.simPath = base / config->camera.simPath;
    }
    if (!config->calibrationFile.empty() &&
        std::filesystem::path(config->calibrationFile).is_relative()) {
        config->calibrationFile = (base / config->calibrationFile).string();
    }
    return config;
}

namespace {
bool sameFeature(const drivers::FeatureSetting& a, const drivers::FeatureSetting& b) {
    return a.mode == b.mode && a.value == b.value && a.raw == b.raw;
}

// Gain, shutter and the driver AE (modes, values, limits, region, side) are
// applied live on a reload (cameraExposureChanged); the rest needs a reopen.
bool sameExposure(const drivers::Bumblebee2Config& a, const drivers::Bumblebee2Config& b) {
    const auto& x = a.autoExposure;
    const auto& y = b.autoExposure;
    return sameFeature(a.exposure.gain, b.exposure.gain) &&
           sameFeature(a.exposure.shutter, b.exposure.shutter) && x.enabled == y.enabled &&
           x.meterReference == y.meterReference && x.targetLevel == y.targetLevel &&
           x.minShutterMs == y.minShutterMs && x.maxShutterMs == y.maxShutterMs &&
           x.maxGainDb == y.maxGainDb && x.regionX0 == y.regionX0 && x.regionY0 == y.regionY0 &&
           x.regionX1 == y.regionX1 && x.regionY1 == y.regionY1;
}

bool sameCamera(const CameraSourceSettings& x, const CameraSourceSettings& y) {
    const auto& a = x.bumblebee;
    const auto& b = y.bumblebee;
    return x.simPath == y.simPath && x.simMaxFrames == y.simMaxFrames &&
           x.simFaults == y.simFaults && a.guid == b.guid && a.fps == b.fps &&
           a.dmaBuffers == b.dmaBuffers && a.polarizer0degLeft == b.polarizer0degLeft &&
           a.imageOrder == b.imageOrder && a.byteOrder == b.byteOrder &&
           a.frameInfo == b.frameInfo && a.lostAfterMs == b.lostAfterMs &&
           a.maxConsecutiveFaults == b.maxConsecutiveFaults &&
           a.bandwidthRetries == b.bandwidthRetries && a.backoffInitialMs == b.backoffInitialMs &&
           a.backoffMaxMs == b.backoffMaxMs && a.recoveryTimeoutMs == b.recoveryTimeoutMs &&
           a.geometry.mountHeightM == b.geometry.mountHeightM &&
           a.geometry.mountPitchDeg == b.geometry.mountPitchDeg;
}
}  // namespace

std::string keysNeedingRestart(const ServiceConfig& a, const ServiceConfig& b) {
    std::string keys;
    auto check = [&keys](bool differs, const char* key) {
        if (differs) keys += (keys.empty() ? "" : ", ") + std::string(key);
    };
    check(a.sensorId != b.sensorId, "service.sensor_id");
    check(a.poolFrames != b.poolFrames, "service.pool_frames");
    check(a.poolResults != b.poolResults, "service.pool_results");
    check(a.stateDir != b.stateDir, "service.state_dir");
    check(a.imageWidthPx != b.imageWidthPx, "camera.image_width");
    check(a.imageHeightPx != b.imageHeightPx, "camera.image_height");
    check(a.sourceKind != b.sourceKind, "source.kind");
    check(a.replay.sequenceDir != b.replay.sequenceDir, "source.replay.path");
    check(a.replay.pacing != b.replay.pacing, "source.replay.pace");
    check(a.replay.loop != b.replay.loop, "source.replay.loop");
    check(a.replay.maxFrames != b.replay.maxFrames, "source.replay.max_frames");
    check(a.replay.prefetchFrames != b.replay.prefetchFrames, "source.replay.prefetch_frames");
    check(!sameCamera(a.camera, b.camera), "source.camera (other than gain/shutter/ae_*)");
    check(a.calibrationFile != b.calibrationFile, "perception.calibration_file");
    check(a.pipeline.disparity.numDisparities != b.pipeline.disparity.numDisparities,
          "perception.disparity.num_disparities");
    const auto& ga = a.pipeline.grid;
    const auto& gb = b.pipeline.grid;
    check(ga.xMinM != gb.xMinM || ga.xMaxM != gb.xMaxM || ga.yMinM != gb.yMinM ||
              ga.yMaxM != gb.yMaxM || ga.cellM != gb.cellM,
          "perception.grid");
    check(a.deadlineMs != b.deadlineMs, "service.deadline_ms");
    check(a.captureTimeoutMs != b.captureTimeoutMs, "service.capture_timeout_ms");
    check(a.maxMissEvents != b.maxMissEvents, "service.max_miss_events");
    check(a.lockMemory != b.lockMemory, "service.lock_memory");
    check(a.exitAtEnd != b.exitAtEnd, "source.replay.exit_at_end");
    check(a.dds.domainId != b.dds.domainId, "dds.domain_id");
    check(a.dds.topicPrefix != b.dds.topicPrefix, "dds.topic_prefix");
    check(a.dds.frameId != b.dds.frameId, "dds.frame_id");
    check(a.dds.rosGridTopic != b.dds.rosGridTopic, "dds.ros_grid_topic");
    check(a.dds.rosObstacleTopic != b.dds.rosObstacleTopic, "dds.ros_obstacle_topic");
    check(a.dds.publishLabelImage != b.dds.publishLabelImage, "dds.publish_label_image");
    check(a.dds.sharedMemory != b.dds.sharedMemory, "dds.shared_memory");
    for (int i = 0; i < kThreadCount; ++i) {
        const auto& x = a.threads[static_cast<size_t>(i)];
        const auto& y = b.threads[static_cast<size_t>(i)];
        check(x.policy != y.policy || x.priority != y.priority || x.cpu != y.cpu, x.name);
    }
    return keys;
}

bool cameraExposureChanged(const ServiceConfig& a, const ServiceConfig& b) {
    return !sameExposure(a.camera.bumblebee, b.camera.bumblebee);
}

drivers::CameraExposure cameraExposure(const ServiceConfig& config) {
    return {config.camera.bumblebee.exposure, config.camera.bumblebee.autoExposure};
}

std::filesystem::path resolveStateDir(const ServiceConfig& config) {
    if (!config.stateDir.empty()) return config.stateDir;
    if (const char* env = std::getenv("STATE_DIRECTORY"); env && *env) {
        std::string first(env);
        return first.substr(0, first.find(':'));  // systemd may pass several, ':'-separated
    }
    return "/var/lib/canopy";
}

}  // namespace canopy::service
