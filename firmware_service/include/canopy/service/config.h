// canopyd's configuration: one TOML file, read with toml++.
//
// Every key is one entry of a descriptor table (config.cpp) and one line of
// docs/config.md (checked by test_config_docs). Unknown keys, wrong types
// and out-of-range values are errors naming the file, line and key; all
// errors of a file are reported at once.
// Start-up / reload code only (allocates, not real-time).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "canopy/algo/pipeline.h"
#include "canopy/common/result.h"
#include "canopy/drivers/bumblebee2_source.h"
#include "canopy/drivers/replay_source.h"
#include "canopy/drivers/sim_bumblebee.h"
#include "canopy/service/thread_table.h"

namespace canopy::service {

enum class SourceKind { kReplay, kSim, kDc1394 };

// service.deadline_ms by default: one frame period at the camera's 15 fps,
// which the camera path at 640x480 meets with a full-speed Format7 transfer.
// The frame rate itself comes from the source (camera fps or sequence fps).
inline constexpr double kDefaultDeadlineMs = 66.7;

// [source.camera]: the Bumblebee2, real ("dc1394") or simulated ("sim").
struct CameraSourceSettings {
    drivers::Bumblebee2Config bumblebee;  // size from [camera], geometry from sim/calibration
    std::filesystem::path simPath;        // sim: a canopy-sim --raw sequence folder
    int simMaxFrames = 30;                // sim: raw frames loaded (and cycled)
    std::string simFaults;                // sim: fault schedule (drivers::parseSimFaults)
};

struct DdsSettings {
    uint32_t domainId = 0;
    std::string topicPrefix = "canopy";
    std::string frameId = "base_link";
    std::string rosGridTopic = "canopy/costmap";  // "" = no ROS 2 OccupancyGrid
    bool rosGridTransientLocal = false;           // latched grid writer (nav2 static layer, rviz)
    std::string rosObstacleTopic = "canopy/obstacle_markers";  // "" = no ROS 2 MarkerArray
    bool publishLabelImage = false;  // <prefix>/label_image (~300 KB a frame)
    bool sharedMemory = false;       // iceoryx if iox-roudi runs, else loopback + warning
    // Another writer with our sensor_id on the domain at start: exit 1
    // instead of running beside it (it is always logged and reported).
    bool refuseDuplicateSensor = false;
};

// Test-only switches (integration tests of the supervision).
struct TestSwitches {
    int64_t stallFrame = -1;  // perception busy-waits at this frame number (-1: never)
    int64_t stallMs = 0;      // for this long
};

struct ServiceConfig {
    // [service]
    uint32_t sensorId = 0;
    std::string stateDir;                    // "" = $STATE_DIRECTORY, else /var/lib/canopy
    double deadlineMs = kDefaultDeadlineMs;  // exposure end -> dds_write returned
    int poolFrames = 4;                      // stereo frame slots
    int poolResults = 3;                     // output map slots
    bool lockMemory = true;                  // mlockall + pre-fault when permitted
    int statusIntervalMs = 1000;             // STATUS= and health cadence
    int captureTimeoutMs = 500;              // source read timeout
    int maxMissEvents = 1024;                // miss events kept for the report (ring)
    double runDurationS = 0.0;               // > 0: drain and exit after this long (demo, tests)

    // [camera]
    int imageWidthPx = 640;
    int imageHeightPx = 480;

    // [source]
    SourceKind sourceKind = SourceKind::kReplay;
    drivers::ReplayConfig replay;  // [source.replay]
    CameraSourceSettings camera;   // [source.camera]
    bool exitAtEnd = false;        // [source.replay] exit_at_end

    // [perception]
    std::string calibrationFile;    // OpenCV YAML; "" = input already rectified
    algo::PipelineConfig pipeline;  // camera model is filled from the source

    // [dds]
    DdsSettings dds;

    // [threads.<name>]
    ThreadTable threads = defaultThreadTable();

    // [test]
    TestSwitches test;

    std::filesystem::path sourceFile;  // where this config came from
};

// How a config is read.
struct LoadOptions {
    // [test] keys inject faults (a perception stall); a production config
    // that holds them is refused unless the command line allows them
    // (canopyd --allow-test-keys, used by the tests and the soak).
    bool allowTestKeys = false;
};

// A config file must be a regular file of at most this size; it is opened
// without blocking, so a FIFO or device in its place is refused, not waited on.
inline constexpr int64_t kMaxConfigFileBytes = 1 << 20;

// Parses and validates a config file.
Result<ServiceConfig> loadConfig(const std::filesystem::path& file,
                                 const LoadOptions& options = {});
// Parses a config from text; `name` is used in messages.
Result<ServiceConfig> parseConfig(const std::string& text, const std::string& name,
                                  const LoadOptions& options = {});

// Empty when `next` may replace `current` at run time (SIGHUP); otherwise
// the qualified names of the restart-only keys that differ, from the tables.
std::string keysNeedingRestart(const ServiceConfig& current, const ServiceConfig& next);

// One key of the descriptor tables, for the docs check and tools.
struct ConfigKeyInfo {
    std::string name;      // qualified: "perception.water.window_px"
    std::string unit;      // as docs/config.md's unit column says it ("-": none)
    bool restart = false;  // a reload changing it is refused
    bool retired = false;  // refused with a pointer to its replacement
};
// Every key of every table, in reading order.
std::vector<ConfigKeyInfo> configKeys();

// True when a reload changes [source.camera] gain/shutter keys or the driver
// AE keys: these are applied to the running camera (no restart).
bool cameraExposureChanged(const ServiceConfig& current, const ServiceConfig& next);
drivers::CameraExposure cameraExposure(const ServiceConfig& config);

// State directory after defaults: config, then $STATE_DIRECTORY, then /var/lib/canopy.
std::filesystem::path resolveStateDir(const ServiceConfig& config);

}  // namespace canopy::service
