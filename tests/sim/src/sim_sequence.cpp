// Writes canopy-sim output as terrain-sequence/1 (+ optional raw frames).
#include "canopy/sim/sim_sequence.h"

#include <cstdio>
#include <fstream>
#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

namespace canopy::sim {
namespace fs = std::filesystem;

namespace {

constexpr const char* kRawFolder = "raw";
constexpr const char* kPosesFile = "poses.txt";
constexpr const char* kSceneFile = "scene.json";
constexpr const char* kSceneFormat = "terrain-scene/1";
constexpr const char* kRawInfoFile = "raw.yaml";
constexpr const char* kRawFormat = "bumblebee2-format7-mode3-raw16";

Status writePng(const fs::path& path, const cv::Mat& image) {
    try {
        if (!cv::imwrite(path.string(), image)) return Error{path.string() + ": write failed"};
    } catch (const cv::Exception& e) {
        return Error{path.string() + ": write failed: " + e.what()};
    }
    return {};
}

Status writeRawInfo(const fs::path& sequenceDir, const drivers::SequenceInfo& info,
                    const RawOutputOptions& raw) {
    const fs::path file = sequenceDir / kRawFolder / kRawInfoFile;
    try {
        cv::FileStorage out(file.string(), cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
        if (!out.isOpened()) return Error{file.string() + ": cannot open for writing"};
        out << "format" << kRawFormat;
        out << "width" << info.imageWidthPx << "height" << info.imageHeightPx;
        out << "bytes_per_frame"
            << static_cast<int>(
                   drivers::rawStereoFrameBytes(info.imageWidthPx, info.imageHeightPx));
        out << "bayer_pattern" << drivers::toString(raw.pattern);
        out << "image_order" << drivers::toString(raw.order);
        out << "frame_info" << (raw.frameInfo ? 1 : 0);
        out << "frame_info_layout"
            << "bytes 0-3 cycle time (BE u32: 7b sec, 13b cycle, 12b offset); bytes 4-7 frame "
               "counter (BE u32)";
    } catch (const cv::Exception& e) {
        return Error{file.string() + ": write failed: " + e.what()};
    }
    return {};
}

// Mosaics and interleaves one rendered pair into a raw frame file.
class RawWriter {
  public:
    RawWriter(const fs::path& dir, const RawOutputOptions& options)
        : dir_(dir), options_(options) {}

    Status write(const RenderedFrame& frame) {
        drivers::mosaic(frame.left, options_.pattern, leftBayer_);
        drivers::mosaic(frame.right, options_.pattern, rightBayer_);
        drivers::interleaveStereo(leftBayer_, rightBayer_, options_.order, raw_);
        const size_t bytes = raw_.total() * raw_.elemSize();
        if (options_.frameInfo) {
            const drivers::EmbeddedFrameInfo info{drivers::cycleTimeFromUs(frame.captureUs),
                                                  static_cast<uint32_t>(frame.frameIndex)};
            drivers::embedFrameInfo(info, raw_.ptr<uint8_t>(0), bytes);
        }
        const fs::path path = rawFramePath(dir_, frame.frameIndex);
        std::ofstream out(path, std::ios::binary);
        out.write(reinterpret_cast<const char*>(raw_.ptr<uint8_t>(0)),
                  static_cast<std::streamsize>(bytes));
        if (!out) return Error{path.string() + ": write failed"};
        return {};
    }

  private:
    fs::path dir_;
    RawOutputOptions options_;
    cv::Mat leftBayer_, rightBayer_, raw_;
};

const char* toString(WaterKind kind) {
    switch (kind) {
        case WaterKind::kNone:
            return "none";
        case WaterKind::kStanding:
            return "standing";
        case WaterKind::kRunning:
            return "running";
    }
    return "none";
}

// Every field of the scene description (for --preset random: the draw).
nlohmann::ordered_json sceneParameters(const ScenePreset& p) {
    nlohmann::ordered_json j;
    j["name"] = p.name;
    j["ground"] = toString(p.ground);
    j["bump_amplitude_m"] = p.bumpAmplitudeM;
    j["bump_wavelength_m"] = p.bumpWavelengthM;
    j["slope_along"] = p.slopeAlong;
    j["slope_lateral"] = p.slopeLateral;
    j["crest_distance_m"] = p.crestDistanceM;
    j["downhill_slope"] = p.downhillSlope;
    j["trunk_density_per_100m2"] = p.trunkDensity;
    j["max_trunk_tilt_deg"] = p.maxTrunkTiltDeg;
    j["lane_trunks"] = p.laneTrunks;
    j["rock_density_per_100m2"] = p.rockDensity;
    j["bush_density_per_100m2"] = p.bushDensity;
    j["water"] = toString(p.water);
    j["canopy_height_m"] = p.canopyHeightM;
    j["canopy_gap_fraction"] = p.canopyGapFraction;
    j["sun_elevation_deg"] = p.sunElevationDeg;
    j["sun_azimuth_deg"] = p.sunAzimuthDeg;
    j["sun_radiance"] = p.sunRadiance;
    j["ambient_radiance"] = p.ambientRadiance;
    j["sky_radiance"] = p.skyRadiance;
    j["glare_strength"] = p.glareStrength;
    j["exposure"] = p.exposure;
    j["jitter_pitch_deg"] = p.jitterPitchDeg;
    j["jitter_roll_deg"] = p.jitterRollDeg;
    j["jitter_height_m"] = p.jitterHeightM;
    j["random_objects"] = p.randomObjects;
    j["light"] = p.light;
    j["drawn_mount"] = p.drawnMount;
    j["true_mount_height_m"] = p.drawnMount ? p.mountHeightM : 0.0;
    j["true_mount_pitch_deg"] = p.drawnMount ? p.mountPitchDeg : 0.0;
    j["nominal_mount_height_m"] = p.drawnMount ? p.nominalMountHeightM : 0.0;
    j["nominal_mount_pitch_deg"] = p.drawnMount ? p.nominalMountPitchDeg : 0.0;
    j["mud_fraction"] = p.mudFraction;
    j["cover_fraction"] = p.coverFraction;
    j["noise_scale"] = p.noiseScale;
    j["step_rule_labels"] = p.stepRuleLabels;
    j["bush_clump_density_per_100m2"] = p.bushClumpDensity;
    j["trunk_base_bush_chance"] = p.trunkBaseBushChance;
    j["big_rock_density_per_100m2"] = p.bigRockDensity;
    j["rock_field_density_per_100m2"] = p.rockFieldDensity;
    j["log_density_per_100m2"] = p.logDensity;
    j["propped_log_share"] = p.proppedLogShare;
    j["driven_motion"] = p.drivenMotion;
    j["cruise_mps"] = p.cruiseMps;
    j["stop_share"] = p.stopShare;
    j["max_yaw_rate_deg_s"] = p.maxYawRateDegS;
    j["max_heading_deg"] = p.maxHeadingDeg;
    j["buttress_chance"] = p.buttressChance;
    j["varied_bark"] = p.variedBark;
    j["sapling_density_per_100m2"] = p.saplingDensity;
    nlohmann::ordered_json cuts = nlohmann::ordered_json::array();
    for (const NegativeObstacle& n : p.negativeObstacles) {
        cuts.push_back({{"kind", toString(n.kind)},
                        {"x_m_renderer_frame", n.xM},
                        {"y_m_renderer_frame", n.yM},
                        {"yaw_deg", n.yawDeg},
                        {"width_m", n.widthM},
                        {"length_m", n.lengthM},
                        {"depth_m", n.depthM},
                        {"wall_m", n.wallM},
                        {"ramp_m", n.rampM}});
    }
    j["negative_obstacles"] = cuts;
    return j;
}

nlohmann::ordered_json rigParameters(const SimConfig& c) {
    nlohmann::ordered_json j;
    j["seed"] = c.seed;
    j["width_px"] = c.widthPx;
    j["height_px"] = c.heightPx;
    j["focal_px"] = c.effectiveFocalPx();
    j["baseline_m"] = c.baselineM;
    j["fps"] = c.fps;
    j["speed_mps"] = c.speedMps;
    j["mount_height_m"] = c.mountHeightM;
    j["mount_pitch_deg"] = c.mountPitchDeg;
    j["polarizer_left_deg"] = c.polarizerLeftDeg;
    j["polarizer_right_deg"] = c.polarizerRightDeg;
    return j;
}

nlohmann::ordered_json sceneJson(const Renderer& renderer, int frameCount) {
    const SceneTruth truth = renderer.sceneTruth(frameCount);
    nlohmann::ordered_json j;
    j["format"] = kSceneFormat;
    j["generator"] = {{"name", kGeneratorName}, {"version", kGeneratorVersion}};
    j["preset"] = renderer.config().preset;
    j["seed"] = renderer.config().seed;
    j["rig"] = rigParameters(renderer.config());
    j["scene"] = sceneParameters(renderer.scene());
    nlohmann::ordered_json drawn = nlohmann::ordered_json::object();
    for (const DrawnValue& d : truth.drawn) drawn[d.name] = d.value;
    j["drawn"] = drawn;
    j["generator_frame_origin_m"] = {truth.originM[0], truth.originM[1], truth.originM[2]};
    nlohmann::ordered_json trunks = nlohmann::ordered_json::array();
    for (const TrunkTruth& t : truth.trunks) {
        trunks.push_back({{"x", t.xM},
                          {"y", t.yM},
                          {"z", t.zM},
                          {"diameter_m", t.diameterM},
                          {"height_m", t.heightM},
                          {"tilt_deg", t.tiltDeg},
                          {"tilt_dir_deg", t.tiltDirDeg}});
    }
    j["trunks"] = trunks;
    nlohmann::ordered_json obstacles = nlohmann::ordered_json::array();
    for (const ObstacleTruth& o : truth.obstacles) {
        obstacles.push_back({{"kind", o.kind},
                             {"x", o.xM},
                             {"y", o.yM},
                             {"z", o.zM},
                             {"size_x_m", o.sizeXM},
                             {"size_y_m", o.sizeYM},
                             {"size_z_m", o.sizeZM},
                             {"yaw_deg", o.yawDeg}});
    }
    j["obstacles"] = obstacles;
    return j;
}

Status writeSceneJson(const Renderer& renderer, int frameCount, const fs::path& sequenceDir) {
    const fs::path file = sequenceDir / kSceneFile;
    std::ofstream out(file);
    out << sceneJson(renderer, frameCount).dump(1) << "\n";
    if (!out) return Error{file.string() + ": write failed"};
    return {};
}

Status writePoses(const Renderer& renderer, int frameCount, const fs::path& sequenceDir) {
    const fs::path file = sequenceDir / kPosesFile;
    std::FILE* out = std::fopen(file.string().c_str(), "w");
    if (out == nullptr) return Error{file.string() + ": cannot open for writing"};
    bool ok = true;
    for (int i = 0; i < frameCount; ++i) {
        const SequencePose p = renderer.sequencePose(i);
        ok = std::fprintf(out, "%d %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n", i, p.positionM[0],
                          p.positionM[1], p.positionM[2], p.quaternion[0], p.quaternion[1],
                          p.quaternion[2], p.quaternion[3]) > 0 &&
             ok;
    }
    ok = std::fclose(out) == 0 && ok;
    if (!ok) return Error{file.string() + ": write failed"};
    return {};
}

}  // namespace

fs::path rawFramePath(const fs::path& sequenceDir, int frameIndex) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.raw", frameIndex);
    return sequenceDir / kRawFolder / name;
}

Status writeSimSequence(Renderer& renderer, int frameCount, const fs::path& sequenceDir,
                        const RawOutputOptions& raw, const FramesWritten& onFrameWritten) {
    if (frameCount < 1) return Error{"frames: must be >= 1"};
    const drivers::SequenceInfo info = renderer.sequenceInfo(frameCount);
    if (Status s = drivers::writeSequenceInfo(sequenceDir, info); !s) return s;
    if (raw.enabled) {
        std::error_code ec;
        fs::create_directories(sequenceDir / kRawFolder, ec);
        if (ec) return Error{(sequenceDir / kRawFolder).string() + ": " + ec.message()};
        if (Status s = writeRawInfo(sequenceDir, info, raw); !s) return s;
    }
    RawWriter rawWriter(sequenceDir, raw);
    RenderedFrame frame;
    cv::Mat disparity16;
    std::vector<drivers::FrameTimestamp> stamps;
    stamps.reserve(static_cast<size_t>(frameCount));
    using drivers::SequenceStream;
    for (int i = 0; i < frameCount; ++i) {
        renderer.render(i, frame);
        drivers::encodeDisparityPng(frame.disparityPx, disparity16);
        const std::pair<SequenceStream, const cv::Mat*> outputs[] = {
            {SequenceStream::kLeft, &frame.left},
            {SequenceStream::kRight, &frame.right},
            {SequenceStream::kLabels, &frame.labels},
            {SequenceStream::kDisparity, &disparity16}};
        for (const auto& [stream, image] : outputs) {
            if (Status s = writePng(drivers::framePath(sequenceDir, stream, i), *image); !s) {
                return s;
            }
        }
        if (raw.enabled) {
            if (Status s = rawWriter.write(frame); !s) return s;
        }
        stamps.push_back({i, frame.captureUs});
        if (onFrameWritten) onFrameWritten(i + 1);
    }
    if (Status s = drivers::writeTimestamps(sequenceDir, stamps); !s) return s;
    if (Status s = writePoses(renderer, frameCount, sequenceDir); !s) return s;
    return writeSceneJson(renderer, frameCount, sequenceDir);
}

}  // namespace canopy::sim
