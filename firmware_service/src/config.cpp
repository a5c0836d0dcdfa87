// canopyd's config: one descriptor table per TOML table. Each key is one
// entry (config_schema.h): name, the member it fills, its range or allowed
// values, its unit (as docs/config.md says it) and live or restart-only.
// The reader, the range check, the restart diff (keysNeedingRestart) and the
// docs check (configKeys, tests/firmware_service/test_config_docs.cpp) all
// read these tables; what a table cannot say (rules between keys) follows
// them in checkCrossKeyRules.
#include "canopy/service/config.h"

#include <cstdlib>
#include <sstream>
#include <utility>

#include <toml++/toml.h>

#include "canopy/common/regular_file.h"
#include "config_schema.h"

namespace canopy::service {
namespace {

using namespace schema;  // the tables' vocabulary

constexpr int kMaxPool = 64;
constexpr int kMaxImageSidePx = 4096;
constexpr int kMaxIntervalMs = 60'000;
constexpr int64_t kMaxCount = INT64_MAX / 2;  // "no limit" for frame counts
constexpr float kMaxGainDb = 48.0F;
constexpr float kMaxShutterMs = 1000.0F;
constexpr int64_t kMaxCameraMs = 600'000;
constexpr int kMaxIterations = 100'000;

// --- Allowed values of the string-enum keys ---------------------------------

constexpr Choice kSourceKinds[] = {
    {"replay", SourceKind::kReplay}, {"sim", SourceKind::kSim}, {"dc1394", SourceKind::kDc1394}};
constexpr Choice kPacings[] = {{"realtime", drivers::ReplayPacing::kRealTime},
                               {"fast", drivers::ReplayPacing::kAsFastAsConsumed}};
constexpr Choice kPolarizerSides[] = {{"left", true}, {"right", false}};
constexpr Choice kImageOrders[] = {{"left-first", drivers::StereoOrder::kLeftFirst},
                                   {"right-first", drivers::StereoOrder::kRightFirst}};
constexpr Choice kByteOrders[] = {{"native", 0x80000001U}, {"swapped", 0x80000000U}};
constexpr Choice kFeatureModes[] = {{"manual", drivers::FeatureMode::kManual},
                                    {"auto", drivers::FeatureMode::kAuto},
                                    {"one-push", drivers::FeatureMode::kOnePush}};
constexpr Choice kMeterSides[] = {{"reference", true}, {"polarized", false}};
constexpr Choice kDisparityAlgorithms[] = {{"bm", algo::DisparityAlgorithm::kBlockMatching},
                                           {"sgbm", algo::DisparityAlgorithm::kSgbm},
                                           {"sgbm3way", algo::DisparityAlgorithm::kSgbm3Way},
                                           {"sgm", algo::DisparityAlgorithm::kSgm}};
constexpr Choice kGroundMethods[] = {{"ransac", algo::GroundMethod::kRansac},
                                     {"kmeans", algo::GroundMethod::kKmeans}};
constexpr Choice kSchedPolicies[] = {
    {"other", SchedPolicy::kOther}, {"fifo", SchedPolicy::kFifo}, {"rr", SchedPolicy::kRoundRobin}};

std::string simFaultsError(const std::string& text) {
    auto faults = drivers::parseSimFaults(text);
    return faults ? std::string() : faults.error().message;
}

// --- The tables -------------------------------------------------------------

using C = ServiceConfig;

// [service]
constexpr Key<C> kServiceKeys[] = {
    inRange("sensor_id", &C::sensorId, 0, UINT32_MAX, "-", kRestart),
    text("state_dir", &C::stateDir, "path", kRestart),
    inRange("deadline_ms", &C::deadlineMs, 1.0, 10'000.0, "ms", kRestart),
    retired<C>("frame_rate_hz",
               "replaced by service.deadline_ms (exposure to dds_write, ms); the frame rate "
               "comes from the source (source.camera.fps or the sequence's fps)"),
    inRange("pool_frames", &C::poolFrames, 2, kMaxPool, "slots", kRestart),
    inRange("pool_results", &C::poolResults, 2, kMaxPool, "slots", kRestart),
    flag("lock_memory", &C::lockMemory, kRestart),
    inRange("status_interval_ms", &C::statusIntervalMs, 50, kMaxIntervalMs, "ms", kLive),
    inRange("capture_timeout_ms", &C::captureTimeoutMs, 10, kMaxIntervalMs, "ms", kRestart),
    inRange("max_miss_events", &C::maxMissEvents, 1, 1'000'000, "events", kRestart),
    inRange("run_duration_s", &C::runDurationS, 0.0, 1e7, "s", kLive),
};

// [camera]
constexpr Key<C> kCameraKeys[] = {
    inRange("image_width", &C::imageWidthPx, 16, kMaxImageSidePx, "px", kRestart),
    inRange("image_height", &C::imageHeightPx, 16, kMaxImageSidePx, "px", kRestart),
};

// [source]
constexpr Key<C> kSourceKeys[] = {
    oneOf<&C::sourceKind>("kind", kSourceKinds, kRestart),
};

// [source.replay]
using Replay = drivers::ReplayConfig;
constexpr Key<Replay> kReplayKeys[] = {
    text("path", &Replay::sequenceDir, "path", kRestart),
    flag("loop", &Replay::loop, kRestart),
    oneOf<&Replay::pacing>("pace", kPacings, kRestart),
    inRange("prefetch_frames", &Replay::prefetchFrames, 1, kMaxPool, "frames", kRestart),
    inRange("max_frames", &Replay::maxFrames, 0, kMaxCount, "frames", kRestart),
};
constexpr Key<C> kReplayServiceKeys[] = {
    flag("exit_at_end", &C::exitAtEnd, kRestart),
};

// [source.camera]: the Bumblebee2 set-up and recovery need a reopen ...
using Bb2 = drivers::Bumblebee2Config;
constexpr Key<Bb2> kBumblebeeKeys[] = {
    hexGuid("guid", &Bb2::guid, kRestart),
    inRange("fps", &Bb2::fps, 1.0, 60.0, "Hz", kRestart),
    inRange("dma_buffers", &Bb2::dmaBuffers, 1, 64, "frames", kRestart),
    oneOf<&Bb2::polarizer0degLeft>("polarizer_0deg_side", kPolarizerSides, kRestart),
    oneOf<&Bb2::imageOrder>("image_order", kImageOrders, kRestart),
    oneOf<&Bb2::byteOrder>("byte_order", kByteOrders, kRestart),
    flag("frame_info", &Bb2::frameInfo, kRestart),
    inRange("lost_after_ms", &Bb2::lostAfterMs, 50, kMaxCameraMs, "ms", kRestart),
    inRange("max_consecutive_faults", &Bb2::maxConsecutiveFaults, 1, 1000, "frames", kRestart),
    inRange("bandwidth_retries", &Bb2::bandwidthRetries, 0, 100, "-", kRestart),
    inRange("backoff_initial_ms", &Bb2::backoffInitialMs, 1, kMaxCameraMs, "ms", kRestart),
    inRange("backoff_max_ms", &Bb2::backoffMaxMs, 1, kMaxCameraMs, "ms", kRestart),
    inRange("recovery_timeout_ms", &Bb2::recoveryTimeoutMs, 100, kMaxCameraMs, "ms", kRestart),
};
using Mount = drivers::SourceGeometry;
constexpr Key<Mount> kMountKeys[] = {
    inRange("mount_height_m", &Mount::mountHeightM, 0.0, 10.0, "m", kRestart),
    inRange("mount_pitch_deg", &Mount::mountPitchDeg, -90.0, 90.0, "deg", kRestart),
};
using Cam = CameraSourceSettings;
constexpr Key<Cam> kSimKeys[] = {
    text("sim_path", &Cam::simPath, "path", kRestart),
    inRange("sim_max_frames", &Cam::simMaxFrames, 0, 10'000, "frames", kRestart),
    checkedText("sim_faults", &Cam::simFaults, &simFaultsError, kRestart),
};
// ... while gain, shutter and the driver AE reach the running camera.
using Feature = drivers::FeatureSetting;
constexpr Key<Feature> kGainKeys[] = {
    oneOf<&Feature::mode>("gain_mode", kFeatureModes, kLive),
    inRange("gain_db", &Feature::value, 0.0F, kMaxGainDb, "dB", kLive),
    inRange("gain_raw", &Feature::raw, -1, UINT32_MAX, "-", kLive),
};
constexpr Key<Feature> kShutterKeys[] = {
    oneOf<&Feature::mode>("shutter_mode", kFeatureModes, kLive),
    inRange("shutter_ms", &Feature::value, 0.0F, kMaxShutterMs, "ms", kLive),
    inRange("shutter_raw", &Feature::raw, -1, UINT32_MAX, "-", kLive),
};
using Ae = drivers::AutoExposureConfig;
constexpr Key<Ae> kAutoExposureKeys[] = {
    flag("auto_exposure", &Ae::enabled, kLive),
    oneOf<&Ae::meterReference>("ae_meter_side", kMeterSides, kLive),
    inRange("ae_target_level", &Ae::targetLevel, 1.0, 254.0, "grey level", kLive),
    inRange("ae_min_shutter_ms", &Ae::minShutterMs, 0.001F, kMaxShutterMs, "ms", kLive),
    inRange("ae_max_shutter_ms", &Ae::maxShutterMs, 0.001F, kMaxShutterMs, "ms", kLive),
    inRange("ae_max_gain_db", &Ae::maxGainDb, 0.0F, kMaxGainDb, "dB", kLive),
    inRange("ae_region_x0", &Ae::regionX0, 0.0, 1.0, "fraction", kLive),
    inRange("ae_region_y0", &Ae::regionY0, 0.0, 1.0, "fraction", kLive),
    inRange("ae_region_x1", &Ae::regionX1, 0.0, 1.0, "fraction", kLive),
    inRange("ae_region_y1", &Ae::regionY1, 0.0, 1.0, "fraction", kLive),
};

// [perception]
constexpr Key<C> kPerceptionKeys[] = {
    text("calibration_file", &C::calibrationFile, "path", kRestart),
};

// [perception.disparity]
using Disp = algo::DisparityParams;
constexpr Key<Disp> kDisparityKeys[] = {
    oneOf<&Disp::algorithm>("algorithm", kDisparityAlgorithms, kLive),
    multipleOf16InRange("num_disparities", &Disp::numDisparities, 16, 256, "px", kRestart),
    // 5-31: the SAD matcher's supported window range
    oddInRange("block_size_px", &Disp::blockSizePx, 5, 31, "px", kLive),
    inRange("texture_threshold", &Disp::textureThreshold, 0, 10'000, "-", kLive),
    inRange("uniqueness_ratio_pct", &Disp::uniquenessRatioPct, 0, 100, "%", kLive),
    inRange("lr_max_diff_px", &Disp::lrMaxDiffPx, -1, 64, "px", kLive),
    inRange("speckle_window_px", &Disp::speckleWindowPx, 0, 10'000, "px", kLive),
    inRange("speckle_range_px", &Disp::speckleRangePx, 0, 64, "px", kLive),
    flag("match_left_band", &Disp::matchLeftBand, kLive),
};

// [perception.ground]
using G = algo::GroundParams;
constexpr Key<G> kGroundKeys[] = {
    inRange("max_height_above_ground_m", &G::maxHeightAboveGroundM, 0.0, 5.0, "m", kLive),
    inRange("below_ground_disparity_px", &G::belowGroundDisparityPx, 0.0, 5.0, "px", kLive),
    inRange("max_step_down_m", &G::maxStepDownM, 0.0, 5.0, "m", kLive),
    flag("cross_slope_enabled", &G::crossSlopeEnabled, kLive),
    inRange("max_slope_deviation", &G::maxSlopeDeviation, 0.0, 1.0, "fraction", kLive),
    inRange("ransac_iterations", &G::ransacIterations, 1, kMaxIterations, "-", kLive),
    inRange("ransac_inlier_px", &G::ransacInlierPx, 0.1, 50.0, "px", kLive),
    inRange("ransac_seed", &G::ransacSeed, 0, UINT32_MAX, "-", kLive),
    inRange("min_ground_points", &G::minGroundPoints, 2, 10'000'000, "points", kLive),
    inRange("max_obstacle_height_m", &G::maxObstacleHeightM, 0.0, 50.0, "m", kLive),
    inRange("min_inlier_disparities", &G::minInlierDisparities, 2, 256, "bins", kLive),
    inRange("smoothing_alpha", &G::smoothingAlpha, 0.0, 0.99, "-", kLive),
    oneOf<&G::method>("method", kGroundMethods, kLive),
    inRange("slope_tracking_alpha", &G::slopeTrackingAlpha, 0.0, 0.99, "-", kLive),
    inRange("track_hold_frames", &G::trackHoldFrames, 0, 1000, "frames", kLive),
    flag("profile_enabled", &G::profileEnabled, kLive),
    inRange("profile_search_px", &G::profileSearchPx, 0.1, 20.0, "px", kLive),
    oddInRange("profile_window_rows", &G::profileWindowRows, 1, 101, "rows", kLive),
    inRange("profile_min_row_support", &G::profileMinRowSupport, 1, 100'000, "pixels", kLive),
    inRange("foot_disparity_tol_px", &G::footDisparityTolPx, 0.0, 5.0, "px", kLive),
    flag("fill_enabled", &G::fillEnabled, kLive),
    inRange("fill_min_sides", &G::fillMinSides, 1, 4, "sides", kLive),
    inRange("fill_confidence", &G::fillConfidence, 0, 255, "0-255", kLive),
    inRange("fill_max_chroma_dist", &G::fillMaxChromaDist, 0.0, 255.0, "chromaticity (0-255)",
            kLive),
    inRange("kmeans_clusters", &G::kmeansClusters, 2, 16, "-", kLive),
    inRange("kmeans_iterations", &G::kmeansIterations, 1, 100, "-", kLive),
    inRange("kmeans_epsilon", &G::kmeansEpsilon, 0.0, 255.0, "feature units", kLive),
    inRange("kmeans_seed", &G::kmeansSeed, 0, UINT32_MAX, "-", kLive),
    inRange("kmeans_sample_step", &G::kmeansSampleStep, 1, 16, "px", kLive),
    inRange("udisp_obstacle_count", &G::uDispObstacleCount, 1, 100'000, "pixels", kLive),
};

// [perception.trunk]
using Trunk = algo::TrunkParams;
constexpr Key<Trunk> kTrunkKeys[] = {
    flag("enabled", &Trunk::enabled, kLive),
    inRange("min_height_m", &Trunk::minHeightM, 0.1, 50.0, "m", kLive),
    inRange("max_range_m", &Trunk::maxRangeM, 0.5, 100.0, "m", kLive),
    inRange("min_diameter_m", &Trunk::minDiameterM, 0.01, 5.0, "m", kLive),
    inRange("max_diameter_m", &Trunk::maxDiameterM, 0.02, 10.0, "m", kLive),
    inRange("max_tilt_deg", &Trunk::maxTiltDeg, 0.0, 60.0, "deg", kLive),
    inRange("join_step_fraction", &Trunk::joinStepFraction, 0.001, 1.0, "fraction", kLive),
    inRange("fill_tolerance_fraction", &Trunk::fillToleranceFraction, 0.001, 1.0, "fraction",
            kLive),
    flag("refine_edges", &Trunk::refineEdges, kLive),
    flag("open_to_image_sides", &Trunk::openToImageSides, kLive),
    inRange("max_carried_frames", &Trunk::maxCarriedFrames, 0, 1000, "frames", kLive),
};

// [perception.water]
using Water = algo::WaterParams;
constexpr Key<Water> kWaterKeys[] = {
    flag("enabled", &Water::enabled, kLive),
    inRange("min_polarization_ratio", &Water::minPolarizationRatio, 1.001, 10.0, "ratio", kLive),
    inRange("max_texture_std", &Water::maxTextureStdDev, 0.1, 255.0, "grey levels", kLive),
    inRange("persistence_alpha", &Water::persistenceAlpha, 0.0, 0.99, "-", kLive),
    inRange("min_body_pixels", &Water::minBodyPixels, 1, 10'000'000, "px", kLive),
    inRange("max_range_m", &Water::maxRangeM, 0.1, 100.0, "m", kLive),
    inRange("fill_gap_m", &Water::fillGapM, 0.0, 20.0, "m", kLive),
    inRange("min_reflection_depth_m", &Water::minReflectionDepthM, 0.01, 10.0, "m", kLive),
    oddInRange("window_px", &Water::windowPx, 3, 15, "px", kLive),
};

// [perception.grid]: max > min on both axes is checked in checkCrossKeyRules.
using Grid = algo::GridParams;
constexpr Key<Grid> kGridKeys[] = {
    inRange("x_min_m", &Grid::xMinM, -100.0, 100.0, "m", kRestart),
    inRange("x_max_m", &Grid::xMaxM, -100.0, 100.0, "m", kRestart),
    inRange("y_min_m", &Grid::yMinM, -100.0, 100.0, "m", kRestart),
    inRange("y_max_m", &Grid::yMaxM, -100.0, 100.0, "m", kRestart),
    inRange("cell_m", &Grid::cellM, 0.01, 10.0, "m", kRestart),
    inRange("min_obstacle_pixels", &Grid::minObstaclePixels, 1, 100'000, "px", kLive),
    inRange("min_obstacle_size_m", &Grid::minObstacleSizeM, 0.0, 10.0, "m", kLive),
    inRange("fill_gap_m", &Grid::fillGapM, 0.0, 20.0, "m", kLive),
};

// [dds]
using Dds = DdsSettings;
constexpr Key<Dds> kDdsKeys[] = {
    inRange("domain_id", &Dds::domainId, 0, 232, "-", kRestart),  // DDS-RTPS port mapping limit
    nonEmptyText("topic_prefix", &Dds::topicPrefix, kRestart),
    text("frame_id", &Dds::frameId, "-", kRestart),
    text("ros_grid_topic", &Dds::rosGridTopic, "-", kRestart),
    flag("ros_grid_transient_local", &Dds::rosGridTransientLocal, kRestart),
    text("ros_obstacle_topic", &Dds::rosObstacleTopic, "-", kRestart),
    flag("publish_label_image", &Dds::publishLabelImage, kRestart),
    flag("shared_memory", &Dds::sharedMemory, kRestart),
    flag("refuse_duplicate_sensor", &Dds::refuseDuplicateSensor, kRestart),
};

// [threads.<name>], one per thread of the thread table: 1-99 for fifo/rr is
// checked in checkCrossKeyRules.
constexpr Key<ThreadSpec> kThreadKeys[] = {
    oneOf<&ThreadSpec::policy>("policy", kSchedPolicies, kRestart),
    inRange("priority", &ThreadSpec::priority, 0, 99, "-", kRestart),
    inRange("cpu", &ThreadSpec::cpu, -1, 1023, "-", kRestart),
};

// [test]: refused as a whole unless LoadOptions::allowTestKeys.
constexpr const char* kTestTable = "test";
constexpr Key<TestSwitches> kTestKeys[] = {
    inRange("stall_frame", &TestSwitches::stallFrame, -1, kMaxCount, "frame", kLive),
    inRange("stall_ms", &TestSwitches::stallMs, 0, 600'000, "ms", kLive),
};

// --- Where each table's struct sits in a ServiceConfig ----------------------

template <size_t I>
struct ThreadAt {
    auto& operator()(auto& c) const { return c.threads[I]; }
};

template <size_t... I>
void appendThreadSections(std::vector<Section>& out, std::index_sequence<I...> /*threads*/) {
    const ThreadTable names = defaultThreadTable();
    (out.push_back(section<kThreadKeys>(std::string("threads.") + names[I].name, ThreadAt<I>{})),
     ...);
}

// Picks a table's struct out of a config, const or not.
constexpr auto kWhole = [](auto& c) -> auto& {
    return c;
};
constexpr auto kBumblebee = [](auto& c) -> auto& {
    return c.camera.bumblebee;
};
constexpr auto kPipeline = [](auto& c) -> auto& {
    return c.pipeline;
};

// In reading order; a TOML table may fill several structs.
const std::vector<Section>& sections() {
    static const std::vector<Section> all = [] {
        std::vector<Section> s = {
            section<kServiceKeys>("service", kWhole),
            section<kCameraKeys>("camera", kWhole),
            section<kSourceKeys>("source", kWhole),
            section<kBumblebeeKeys>("source.camera", kBumblebee),
            section<kGainKeys>(
                "source.camera", [](auto& c) -> auto& { return kBumblebee(c).exposure.gain; }),
            section<kShutterKeys>(
                "source.camera", [](auto& c) -> auto& { return kBumblebee(c).exposure.shutter; }),
            section<kAutoExposureKeys>(
                "source.camera", [](auto& c) -> auto& { return kBumblebee(c).autoExposure; }),
            section<kMountKeys>(
                "source.camera", [](auto& c) -> auto& { return kBumblebee(c).geometry; }),
            section<kSimKeys>(
                "source.camera", [](auto& c) -> auto& { return c.camera; }),
            section<kReplayKeys>(
                "source.replay", [](auto& c) -> auto& { return c.replay; }),
            section<kReplayServiceKeys>("source.replay", kWhole),
            section<kPerceptionKeys>("perception", kWhole),
            section<kDisparityKeys>(
                "perception.disparity", [](auto& c) -> auto& { return kPipeline(c).disparity; }),
            section<kGroundKeys>(
                "perception.ground", [](auto& c) -> auto& { return kPipeline(c).ground; }),
            section<kTrunkKeys>(
                "perception.trunk", [](auto& c) -> auto& { return kPipeline(c).trunk; }),
            section<kWaterKeys>(
                "perception.water", [](auto& c) -> auto& { return kPipeline(c).water; }),
            section<kGridKeys>(
                "perception.grid", [](auto& c) -> auto& { return kPipeline(c).grid; }),
            section<kDdsKeys>(
                "dds", [](auto& c) -> auto& { return c.dds; }),
        };
        appendThreadSections(s, std::make_index_sequence<kThreadCount>{});
        s.push_back(section<kTestKeys>(
            kTestTable, [](auto& c) -> auto& { return c.test; }));
        return s;
    }();
    return all;
}

// --- What the tables cannot say: rules between keys -------------------------

void checkGridExtent(Document& doc, const algo::GridParams& g) {
    if (g.xMaxM > g.xMinM && g.yMaxM > g.yMinM) return;
    TableReader& m = doc.table("perception.grid");
    if (const auto* n = m.node("x_max_m") ? m.node("x_max_m") : m.node("y_max_m")) {
        m.error(*n, "x_max_m", "grid extent must have max > min on both axes");
    } else {
        m.errors().addPlain("perception.grid: extent must have max > min on both axes");
    }
}

// Priority 1-99 for fifo/rr; "other" runs at priority 0 whatever was given.
void checkThreadPriorities(Document& doc, ServiceConfig& c) {
    for (ThreadSpec& spec : c.threads) {
        if (spec.policy == SchedPolicy::kOther) spec.priority = 0;
        if (spec.policy == SchedPolicy::kOther || spec.priority >= 1) continue;
        TableReader& s = doc.table(std::string("threads.") + spec.name);
        const auto* n = s.node("priority") ? s.node("priority") : s.node("policy");
        if (n) s.error(*n, "priority", "must be 1-99 for fifo/rr");
    }
}

void checkCrossKeyRules(Document& doc, ServiceConfig& c) {
    checkGridExtent(doc, c.pipeline.grid);
    checkThreadPriorities(doc, c);
}

// [camera] sizes every stage; the sources and the pipeline take it from here.
void applyImageSize(ServiceConfig& c) {
    c.camera.bumblebee.widthPx = c.imageWidthPx;
    c.camera.bumblebee.heightPx = c.imageHeightPx;
    c.replay.expectedWidthPx = c.imageWidthPx;
    c.replay.expectedHeightPx = c.imageHeightPx;
    c.pipeline.camera.widthPx = c.imageWidthPx;
    c.pipeline.camera.heightPx = c.imageHeightPx;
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
    Document doc(root, errors);
    // [test] injects faults: refused as a whole table unless allowed.
    const toml::node* test = root.get(kTestTable);
    const bool refuseTest = test && !options.allowTestKeys;
    if (refuseTest) {
        errors.add(test->source(), kTestTable,
                   "[test] keys inject faults and are refused in a production config "
                   "(canopyd --allow-test-keys allows them, for tests and the soak)");
        doc.table("").skip(kTestTable);
    }
    for (const Section& s : sections()) {
        if (refuseTest && s.table == kTestTable) continue;
        s.read(doc.table(s.table), c);
    }
    checkCrossKeyRules(doc, c);
    doc.finish();
    if (!errors.empty()) return Error{errors.joined()};
    applyImageSize(c);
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

std::vector<ConfigKeyInfo> configKeys() {
    std::vector<ConfigKeyInfo> keys;
    for (const Section& s : sections()) s.list(s.table, keys);
    return keys;
}

std::string keysNeedingRestart(const ServiceConfig& a, const ServiceConfig& b) {
    std::vector<std::string> changed;
    for (const Section& s : sections()) s.diff(a, b, s.table, changed);
    std::string keys;
    for (const auto& k : changed) keys += (keys.empty() ? "" : ", ") + k;
    return keys;
}

bool cameraExposureChanged(const ServiceConfig& a, const ServiceConfig& b) {
    return cameraExposure(a) != cameraExposure(b);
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
