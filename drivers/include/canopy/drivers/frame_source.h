// The one source interface the daemon uses, whatever delivers the frames:
// the replay of a recorded sequence, the simulated Bumblebee2 or the real
// camera over libdc1394.
//
// Threading: start() and stop() are called by the daemon's main/supervisor
// thread; read() only by the capture thread; state() and counters() by any
// thread (they read atomics).
#pragma once

#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "canopy/common/result.h"
#include "canopy/common/source_state.h"
#include "canopy/drivers/camera_exposure.h"

namespace canopy::drivers {

// One stereo pair in a preallocated daemon slot. "left"/"right" are the
// physical lenses seen from the camera looking out; the polarizer tag says
// which one is the 0 deg reference, so the stack never guesses.
struct StereoFrame {
    cv::Mat left;   // CV_8UC3 BGR
    cv::Mat right;  // CV_8UC3 BGR
    bool referenceIsLeft = true;
    uint64_t sequence = 0;      // source's running frame number (gaps = drops)
    int64_t sourceIndex = -1;   // frame index in the replayed sequence, -1 for live
    int64_t captureMonoNs = 0;  // CLOCK_MONOTONIC at exposure end
    int64_t captureRealtimeNs = 0;
    float gainDb = std::numeric_limits<float>::quiet_NaN();
    float shutterMs = std::numeric_limits<float>::quiet_NaN();
    // Mean left / mean right over the source's metering region (NaN if not
    // measured); the water cue compares it with its per-pixel ratio.
    float brightnessRatio = std::numeric_limits<float>::quiet_NaN();

    // Start-up: sizes both images. Later reads write in place.
    void allocate(int widthPx, int heightPx) {
        left.create(heightPx, widthPx, CV_8UC3);
        right.create(heightPx, widthPx, CV_8UC3);
        left.setTo(cv::Scalar::all(0));
        right.setTo(cv::Scalar::all(0));
    }
};

// Rectified camera geometry the source reports (from the sequence file or
// the calibration), used to configure the perception pipeline.
struct SourceGeometry {
    int widthPx = 0;
    int heightPx = 0;
    double fps = 0.0;
    double focalPx = 0.0;
    double cxPx = 0.0;
    double cyPx = 0.0;
    double baselineM = 0.0;
    double mountHeightM = 0.0;
    double mountPitchDeg = 0.0;
    bool referenceIsLeft = true;
    bool rectified = true;
    cv::Mat K1, D1, K2, D2, R, T;  // only when !rectified
};

// The source's state: the one enum of the bottom layer (canopy/common/source_state.h).
using canopy::SourceState;

// Monotonic counters, written by the source's threads, read by anyone.
struct SourceCounters {
    std::atomic<uint64_t> delivered{0};  // frames handed to read()
    std::atomic<uint64_t> faults{0};     // missing/corrupt/mis-sized frames, device errors
    std::atomic<uint64_t> timeouts{0};   // read() calls that timed out
    std::atomic<uint64_t> skipped{0};    // frames the source itself dropped
    // Camera sources: completed recoveries (lost -> running) and how long the
    // last one took, written before `recoveries` is bumped (read it first).
    std::atomic<uint64_t> recoveries{0};
    std::atomic<int64_t> lastRecoveryNs{0};
    // Camera sources: the iso packet size in use (bytes per 125 us cycle) and
    // the time one frame takes on the bus with it; 0 before the first open.
    std::atomic<uint32_t> packetBytes{0};
    std::atomic<int64_t> transferNs{0};
};

class FrameSource {
  public:
    virtual ~FrameSource() = default;

    virtual const SourceGeometry& geometry() const = 0;

    // Start-up: begins delivery. Errors name the device or file.
    virtual Status start() = 0;

    // Capture thread: waits at most timeoutNs for the next frame and writes
    // it into `out` (preallocated with geometry()'s size). No allocation,
    // no blocking beyond the timeout, no logging.
    virtual FrameStatus read(StereoFrame& out, int64_t timeoutNs) = 0;

    // Stops delivery and joins internal threads. Idempotent.
    virtual void stop() = 0;

    virtual SourceState state() const = 0;
    virtual const SourceCounters& counters() const = 0;
    virtual const char* kind() const = 0;

    // Any thread: true once the source has given up (e.g. a camera recovery
    // that took too long). The daemon then exits non-zero so systemd restarts it.
    virtual bool fatal() const { return false; }

    // Supervisor thread: one line saying why the source is not running (e.g.
    // "no camera attached: ..."), empty while it runs. For logs and STATUS.
    virtual std::string stateDetail() const { return {}; }

    // Supervisor thread: hands new gain/shutter/auto-exposure settings to a
    // running camera without restarting capture. Validates them (clear error
    // naming the value) and returns; the capture thread applies them before
    // its next frame. Sources without exposure control return an error.
    virtual Status requestExposure(const CameraExposure& /*settings*/) {
        return Error{std::string("source ") + kind() + ": no gain/shutter control"};
    }
    // Any thread: the gain (dB) and shutter (ms) in effect, NaN when unknown.
    virtual float gainDbNow() const { return std::numeric_limits<float>::quiet_NaN(); }
    virtual float shutterMsNow() const { return std::numeric_limits<float>::quiet_NaN(); }
};

}  // namespace canopy::drivers
