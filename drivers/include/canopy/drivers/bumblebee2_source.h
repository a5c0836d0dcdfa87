// The Bumblebee2 frame source, over the Dc1394Bus wrapper: the same code
// drives the real camera (createDc1394Bus) and the simulated one (SimBus).
//
// Set-up (start(), supervisor thread): open by GUID or the first Point Grey
// Bumblebee found; read SENSOR_BOARD_INFO and the serial; Format7 mode 3
// RAW16 (MONO16 on mono boards) at ISO 400 with the packet size for the
// configured fps; write then read back 0x884 and 0x1048; read the Bayer
// tile; enable FRAME_INFO when present; gain and shutter; capture with N DMA
// buffers (a bandwidth allocation failure is retried after an iso release).
// Any mismatch is a start-up error naming the camera and register.
//
// Capture (read(), capture thread): poll() on the capture fd with the
// caller's timeout, dequeue (POLL policy), deinterlace into preallocated
// Bayer planes, debayer each half straight into the daemon's slot, enqueue.
// No allocation, no logging, no blocking beyond the timeout.
//
// Time: captureMonoNs is host CLOCK_MONOTONIC. With FRAME_INFO, the first
// frame after each (re)open anchors the camera's 1394 cycle timer (24.576
// MHz, wraps at 128 s) to the host time at dequeue minus one frame transfer
// time; later frames are anchor + cycle-time delta, so host scheduling
// jitter does not enter the stamps. When the anchored time leads the
// dequeue time or lags it by more than two periods, the anchor is reset.
// Without FRAME_INFO the stamp is the dequeue time minus one transfer time.
//
// Drops and corruption (Linux gives no frames_behind / corrupt flag): with
// FRAME_INFO, counter delta d > 1 counts d-1 skipped frames; d == 0 (stuck)
// or a timestamp spacing that disagrees with d by more than half a period is
// a corrupt frame: counted as a fault and not delivered. Short transfers
// are faults too. Without FRAME_INFO, gaps come from host time spacing.
//
// Recovery (recovery thread): no frame for lostAfterMs, a device error from
// dequeue (bus reset, unplug) or maxConsecutiveFaults bad frames in a row
// put the source in kLost; the recovery thread stops transmission and
// capture, releases iso resources, frees the camera and reopens it by GUID
// with exponential back-off (kRecovering). Past recoveryTimeoutMs it gives
// up: fatal() turns true, read() returns kSourceFault, and the daemon must
// exit non-zero so systemd restarts it.
#pragma once

#include <atomic>
#include <limits>
#include <memory>
#include <mutex>
#include <thread>

#include "canopy/common/wake_signal.h"
#include "canopy/drivers/bumblebee_raw.h"
#include "canopy/drivers/dc1394_api.h"
#include "canopy/drivers/frame_source.h"

namespace canopy::drivers {

struct FeatureSetting {
    FeatureMode mode = FeatureMode::kManual;
    float value = 0.0F;  // gain: dB; shutter: ms (manual mode, absolute control)
    int64_t raw = -1;    // raw register value, used when the camera lacks absolute control
};

struct ExposureSettings {
    FeatureSetting gain{FeatureMode::kManual, 0.0F};
    FeatureSetting shutter{FeatureMode::kManual, 10.0F};
};

// Driver-side auto-exposure: the camera's AE is off (it would meter both
// sides, one of them behind the 90 deg polarizer). The driver meters one
// side's region on the raw Bayer plane and steers shutter first, then gain.
struct AutoExposureConfig {
    bool enabled = false;
    bool meterReference = true;  // meter the 0 deg side (else the 90 deg side)
    // Metered region as fractions of the image (default: lower middle, the ground ahead).
    double regionX0 = 0.25;
    double regionY0 = 0.5;
    double regionX1 = 0.75;
    double regionY1 = 1.0;
    double targetLevel = 100.0;       // mean grey level wanted (0-255)
    double toleranceFraction = 0.05;  // no change within +-5 % of the target
    double damping = 0.7;             // exponent on the correction (1 = one-step)
    float minShutterMs = 0.1F;
    float maxShutterMs = 30.0F;  // longer blurs at driving speed
    float maxGainDb = 12.0F;
    int settleFrames = 2;  // frames between changes (the camera applies them late)
};

struct Bumblebee2Config {
    uint64_t guid = 0;  // 0: first Point Grey Bumblebee on the bus
    int widthPx = 640;
    int heightPx = 480;
    double fps = 15.0;
    int dmaBuffers = 4;
    bool polarizer0degLeft = true;  // which physical lens carries the 0 deg polarizer
    StereoOrder imageOrder = StereoOrder::kLeftFirst;  // programmed into 0x884
    uint32_t byteOrder = 0x80000001;                   // programmed into 0x1048
    bool frameInfo = true;                             // enable FRAME_INFO when the camera has it
    ExposureSettings exposure;
    AutoExposureConfig autoExposure;
    int64_t lostAfterMs = 1000;    // no frame this long: camera lost
    int maxConsecutiveFaults = 5;  // bad frames in a row: camera lost
    int bandwidthRetries = 3;      // capture set-up attempts after iso release
    int64_t backoffInitialMs = 20;
    int64_t backoffMaxMs = 1000;
    int64_t recoveryTimeoutMs = 10'000;  // longer: fatal
    SourceGeometry geometry;             // calibration-side facts (mount, focal...)
};

// Bytes per iso packet for `fps` (8000 packets/s), rounded up to 4 bytes.
uint32_t format7PacketBytes(int widthPx, int heightPx, double fps);

// Diagnostics beyond SourceCounters. Written by the capture/recovery threads.
struct Bumblebee2Stats {
    std::atomic<uint64_t> corrupt{0};  // bad FRAME_INFO (stuck counter, bad spacing, garbage)
    std::atomic<uint64_t> shortFrames{0};
    std::atomic<uint64_t> recoveries{0};
    std::atomic<int64_t> lastRecoveryNs{0};  // lost -> running, last recovery
    std::atomic<uint64_t> bandwidthRetries{0};
    std::atomic<uint64_t> exposureChanges{0};  // driver AE writes
    std::atomic<uint64_t> exposureErrors{0};   // driver AE writes that failed
};

class Bumblebee2Source final : public FrameSource {
  public:
    static Result<std::unique_ptr<Bumblebee2Source>> create(std::unique_ptr<Dc1394Bus> bus,
                                                            const Bumblebee2Config& config);
    ~Bumblebee2Source() override;

    const SourceGeometry& geometry() const override { return geometry_; }
    Status start() override;
    FrameStatus read(StereoFrame& out, int64_t timeoutNs) override;
    void stop() override;
    SourceState state() const override { return state_.load(std::memory_order_acquire); }
    const SourceCounters& counters() const override { return counters_; }
    const char* kind() const override { return kind_; }
    bool fatal() const override { return fatal_.load(std::memory_order_acquire); }

    // Any thread: applies at once to the open camera (no capture restart) and
    // again after every reopen.
    Status setExposure(const ExposureSettings& settings);
    ExposureSettings exposure() const;

    const Bumblebee2Stats& stats() const { return stats_; }
    uint32_t serialNumber() const { return serial_.load(std::memory_order_relaxed); }
    uint64_t guid() const { return guid_.load(std::memory_order_relaxed); }
    BayerPattern bayerPattern() const { return pattern_; }
    void setKind(const char* kind) { kind_ = kind; }  // "dc1394" or "sim"

  private:
    Bumblebee2Source(std::unique_ptr<Dc1394Bus> bus, const Bumblebee2Config& config);
    Status openAndConfigure();
    Status findCamera();
    Status checkBoard();
    Status programRegisters();
    Status applyExposureLocked(const ExposureSettings& settings);
    Status startCapture();
    void teardown();
    void recoveryLoop();
    bool waitBackoff(int64_t backoffNs);
    void declareLost();
    FrameStatus convertFrame(const DequeuedFrame& frame, StereoFrame& out);
    void meterAndSteer(StereoFrame& out);
    bool checkFrameInfo(const uint8_t* data, size_t bytes, int64_t hostNs, int64_t& captureNs);

    std::unique_ptr<Dc1394Bus> bus_;
    Bumblebee2Config config_;
    SourceGeometry geometry_;
    const char* kind_ = "dc1394";

    // Camera handle: owned by the capture thread while kRunning, by the
    // recovery thread otherwise; cameraMutex_ serialises set-up and
    // setExposure() (never taken by read()).
    mutable std::mutex cameraMutex_;
    std::unique_ptr<Dc1394Camera> camera_;
    ExposureSettings exposure_;  // cameraMutex_
    int fd_ = -1;
    bool frameInfoOn_ = false;
    StereoOrder effectiveOrder_ = StereoOrder::kLeftFirst;
    BayerPattern pattern_ = BayerPattern::kRggb;
    bool mono_ = false;
    std::atomic<uint32_t> serial_{0};
    std::atomic<uint64_t> guid_{0};
    int64_t periodNs_ = 0;
    int64_t transferNs_ = 0;
    std::atomic<float> gainDbNow_{std::numeric_limits<float>::quiet_NaN()};
    std::atomic<float> shutterMsNow_{std::numeric_limits<float>::quiet_NaN()};

    // Capture thread only.
    cv::Mat leftBayer_;
    cv::Mat rightBayer_;
    bool haveLast_ = false;
    uint32_t lastCounter_ = 0;
    uint32_t lastCycleTime_ = 0;
    int64_t lastHostNs_ = 0;
    int64_t anchorHostNs_ = 0;
    int64_t anchorCycleNs_ = 0;  // cycle-time-derived ns accumulated since the anchor
    uint64_t sequence_ = 0;
    int64_t lastFrameNs_ = 0;
    int consecutiveFaults_ = 0;
    cv::Rect meterRoi_;
    float aeShutterMs_ = 0.0F;
    float aeGainDb_ = 0.0F;
    int aeFramesSinceChange_ = 0;

    std::atomic<SourceState> state_{SourceState::kStarting};
    std::atomic<bool> fatal_{false};
    std::atomic<bool> stopping_{false};
    std::atomic<int64_t> lostAtNs_{0};
    WakeSignal lostSignal_;       // capture -> recovery
    WakeSignal recoveredSignal_;  // recovery -> capture
    WakeSignal stopSignal_;       // stop() -> recovery
    std::thread recovery_;
    SourceCounters counters_;
    Bumblebee2Stats stats_;
};

}  // namespace canopy::drivers
