// The Bumblebee2 frame source, over the Dc1394Bus wrapper: the same code
// drives the real camera (createDc1394Bus) and the simulated one (SimBus).
//
// Set-up (start(), supervisor thread): enumerate, open by GUID or the first
// Point Grey Bumblebee found; read SENSOR_BOARD_INFO and the serial; Format7
// mode 3 RAW16 (MONO16 on mono boards) at ISO 400; write then read back
// 0x884 and 0x1048; read the Bayer tile; enable FRAME_INFO when present;
// gain and shutter; capture with N DMA buffers; FRAME_RATE = fps.
// Any mismatch is a start-up error naming the camera and register.
//
// Packet size (planFormat7Packets): the largest the camera's Format7 mode
// and the S400 cycle (4096 B) allow, so a frame crosses the bus in the
// shortest time (640x480 RAW16: 18.75 ms, not a whole 66.7 ms period) while
// FRAME_RATE holds the configured rate. A bandwidth allocation failure is
// retried after an iso release with a smaller packet, stepping down to the
// frame-period packet (format7PacketBytes) on the last of bandwidthRetries.
// Without FRAME_RATE the period packet is the only one that keeps the rate.
// The packet used and its transfer time are in counters().
//
// No camera at start(): start() succeeds in kLost, stateDetail() says "no
// camera attached", and the recovery thread re-enumerates with its back-off
// until one appears. The recovery timeout counts only once a camera has been
// opened (or found), so waiting for a first camera is never fatal.
//
// Capture (read(), capture thread): poll() on the capture fd with the
// caller's timeout, dequeue (POLL policy), deinterlace into preallocated
// Bayer planes, debayer each half straight into the daemon's slot, enqueue.
// No allocation, no logging, no blocking beyond the timeout.
//
// Exposure at run time (requestExposure(), supervisor thread -> capture
// thread): new gain/shutter modes and values and AE limits/region/side are
// validated on the caller's thread, then posted through a lock-free
// mailbox; read() takes them between two frames and writes the features
// through the wrapper. No reopen, no capture restart, no lock or allocation
// on the capture thread.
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
#include <vector>

#include "canopy/common/latest_value_mailbox.h"
#include "canopy/common/wake_signal.h"
#include "canopy/drivers/bumblebee_raw.h"
#include "canopy/drivers/camera_exposure.h"
#include "canopy/drivers/dc1394_api.h"
#include "canopy/drivers/frame_source.h"

namespace canopy::drivers {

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

// Bytes per iso packet for `fps` (8000 packets/s), rounded up to 4 bytes:
// the packet whose transfer spans a whole frame period.
uint32_t format7PacketBytes(int widthPx, int heightPx, double fps);

// The packet sizes one open may use, largest (shortest transfer) first.
struct Format7PacketPlan {
    uint32_t unitBytes = 0;
    uint32_t maxBytes = 0;  // min(camera's Format7 max, S400 cycle budget), in units
    uint32_t minBytes = 0;  // one frame per period: the least bandwidth that keeps fps
    bool frameRateControl = false;
};
Result<Format7PacketPlan> planFormat7Packets(const Format7PacketLimits& limits, int widthPx,
                                             int heightPx, double fps);
// Packet for bandwidth retry `retry` (1..retries): max stepping down to min.
uint32_t fallbackPacketBytes(const Format7PacketPlan& plan, int retry, int retries);
// One frame on the bus at `packetBytes` per 125 us cycle.
int64_t format7TransferNs(int widthPx, int heightPx, uint32_t packetBytes);

// Diagnostics beyond SourceCounters. Written by the capture/recovery threads.
struct Bumblebee2Stats {
    std::atomic<uint64_t> corrupt{0};  // bad FRAME_INFO (stuck counter, bad spacing, garbage)
    std::atomic<uint64_t> shortFrames{0};
    std::atomic<uint64_t> recoveries{0};
    std::atomic<int64_t> lastRecoveryNs{0};  // lost -> running, last recovery
    std::atomic<uint64_t> bandwidthRetries{0};
    std::atomic<uint64_t> exposureChanges{0};  // driver AE writes
    std::atomic<uint64_t> exposureErrors{0};   // AE or live-update writes that failed
    std::atomic<uint64_t> exposureUpdates{0};  // requestExposure() settings applied live
};

class Bumblebee2Source final : public FrameSource {
  public:
    static Result<std::unique_ptr<Bumblebee2Source>> create(std::unique_ptr<Dc1394Bus> bus,
                                                            const Bumblebee2Config& config);
    // The checks create() runs on `config`, without a bus or camera
    // (canopyd --check-config).
    static Status validate(const Bumblebee2Config& config);
    ~Bumblebee2Source() override;

    const SourceGeometry& geometry() const override { return geometry_; }
    Status start() override;
    FrameStatus read(StereoFrame& out, int64_t timeoutNs) override;
    void stop() override;
    SourceState state() const override { return state_.load(std::memory_order_acquire); }
    const SourceCounters& counters() const override { return counters_; }
    const char* kind() const override { return kind_; }
    bool fatal() const override { return fatal_.load(std::memory_order_acquire); }
    std::string stateDetail() const override;

    // Supervisor (any one) thread: validates `settings` against the camera's
    // feature ranges and the AE limits, keeps them for every later reopen and
    // posts them to the capture thread through a lock-free mailbox; read()
    // writes them to the camera before its next frame. Capture is not
    // restarted: the frame counter runs on.
    Status requestExposure(const CameraExposure& settings) override;
    // Same, keeping the current auto-exposure configuration.
    Status setExposure(const ExposureSettings& settings);
    CameraExposure exposure() const;  // the settings last requested (or configured)
    float gainDbNow() const override { return gainDbNow_.load(std::memory_order_relaxed); }
    float shutterMsNow() const override { return shutterMsNow_.load(std::memory_order_relaxed); }

    // Start-up, before start(): keep a copy of each delivered raw frame
    // (canopy-record --keep-raw). The copy lives in a buffer allocated here.
    void keepRawFrames();
    // Capture thread (the read() caller), after a kOk read: the raw frame
    // exactly as the camera delivered it (FRAME_INFO included) and its format.
    const std::vector<uint8_t>& lastRawFrame() const { return rawCopy_; }
    RawFrameFormat rawFormat() const;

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
    Status readFeatureRanges();
    Status checkExposure(const CameraExposure& settings) const;
    Status writeFeature(CameraFeature feature, const FeatureSetting& setting);
    Status writeAbsolute(CameraFeature feature, float value);
    Status applyExposure(const CameraExposure& settings, bool continueAe);
    void applyPendingExposure();
    Status startCapture(ColorCoding coding, const Format7PacketPlan& plan);
    void usePacket(uint32_t packetBytes);
    void setDetail(std::string detail);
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
    // requestExposure() (never taken by read()).
    mutable std::mutex cameraMutex_;
    std::unique_ptr<Dc1394Camera> camera_;
    CameraExposure desired_;  // cameraMutex_: applied at every (re)open
    FeatureRange gainRange_;  // written at open (cameraMutex_), read by capture while running
    FeatureRange shutterRange_;
    LatestValueMailbox<CameraExposure> exposureMailbox_;  // requestExposure() -> read()
    int fd_ = -1;
    bool frameInfoOn_ = false;
    StereoOrder effectiveOrder_ = StereoOrder::kLeftFirst;
    BayerPattern pattern_ = BayerPattern::kRggb;
    bool mono_ = false;
    std::atomic<uint32_t> serial_{0};
    std::atomic<uint64_t> guid_{0};
    int64_t periodNs_ = 0;
    int64_t transferNs_ = 0;     // written at open, read by capture while running
    bool cameraAbsent_ = false;  // cameraMutex_: the last findCamera() found none
    bool everOpened_ = false;    // recovery thread / start(): a camera was opened once
    mutable std::mutex detailMutex_;
    std::string detail_;  // detailMutex_: stateDetail()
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
    CameraExposure live_;  // settings in effect (AE config, metered region)
    cv::Rect meterRoi_;
    std::vector<uint8_t> rawCopy_;  // keepRawFrames(): sized once, filled per frame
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
