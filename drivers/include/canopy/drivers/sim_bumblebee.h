// A simulated Bumblebee2 on a simulated IEEE-1394 bus, behind the same
// Dc1394Bus / Dc1394Camera wrapper as the real camera.
//
// It models what the driver depends on: the PGR register file (0x884 image
// order, 0x1048 byte order, 0x1040 Bayer tile, 0x1F20 serial, 0x1F28 board
// info, 0x12F8 FRAME_INFO), gain and shutter (manual / auto / one-push,
// absolute and raw), Format7 mode 3 RAW16 with its packet limits (unit,
// max), the FRAME_RATE feature (without it the frame rate follows the packet
// size), iso bandwidth (a budget per cycle), a DMA ring of N buffers that overflows when
// the host is late, and a capture fd (eventfd) readable when a frame is
// queued. Frames are the sensor images of a SimScene (from a folder written
// by `canopy-sim --raw`, or handed in by a test), interleaved at dequeue
// according to the registers, scaled by the exposure (shutter x gain
// relative to the scene's reference exposure) and stamped with FRAME_INFO.
//
// Faults are injected on command from any thread (SimBumblebee methods).
//
// Timing (paced mode): frame k's exposure starts at k periods after
// transmission starts; it is queued (the fd turns readable) after its
// shutter time (at most one period) plus its transfer time, frame bytes /
// (packet bytes * 8000 packets/s). The period is 1 / FRAME_RATE when set
// (never shorter than the transfer), else the transfer time itself.
//
// Threads: in paced mode a ticker thread queues one frame per period while
// transmitting; in stepped mode (paced = false) only emitFrames() does, so
// tests are deterministic. One mutex guards the device; this is a test and
// demo back-end, not a real-time one.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/drivers/bumblebee_raw.h"
#include "canopy/drivers/dc1394_api.h"
#include "canopy/drivers/pgr_registers.h"

namespace canopy::drivers {

// What the two sensors see, frame by frame (cycled): CV_8UC1 Bayer images.
struct SimScene {
    std::vector<cv::Mat> leftBayer;
    std::vector<cv::Mat> rightBayer;
    BayerPattern pattern = BayerPattern::kRggb;
    float referenceGainDb = 0.0F;  // exposure at which the images were rendered
    float referenceShutterMs = 10.0F;
};

// Reads SEQ/raw/raw.yaml and SEQ/raw/NNNNNN.raw (canopy-sim --raw). At most
// maxFrames frames (0 = all). Errors name the file.
Result<SimScene> loadSimScene(const std::filesystem::path& sequenceDir, int maxFrames);

// A fault at a time after the camera first started transmitting (paced mode):
// "bus-reset@1.5,unplug@3,replug@3.8,stall:20@5,corrupt:2@6,short:2@6.5,
// stuck:8@7,bandwidth:2@8" (count after ':' where the fault takes one).
struct SimFaultEvent {
    enum class Kind { kBusReset, kUnplug, kReplug, kStall, kCorrupt, kShort, kStuck, kBandwidth };
    Kind kind = Kind::kBusReset;
    int count = 1;
    double atS = 0.0;
};
Result<std::vector<SimFaultEvent>> parseSimFaults(const std::string& text);

struct SimBumblebeeConfig {
    uint64_t guid = 0x00B09D0100C0FFEEULL;
    uint32_t serialNumber = 7340123;
    bool mono = false;  // BB2 mono model: MONO16, tile "YYYY"
    bool frameInfoPresent = true;
    bool paced = true;  // false: frames only on emitFrames()
    std::string model = "Bumblebee2 BB2-08S2C";
    int64_t cycleEpochUs = 0;                  // device clock at the first frame
    bool imageOrderWritable = true;            // false: 0x884 ignores writes (a firmware fault)
    std::vector<SimFaultEvent> faultSchedule;  // paced mode: run by the ticker thread
    // Format7 mode 3 packet limits (PACKET_PARA_INQ) and FRAME_RATE presence.
    uint32_t packetUnitBytes = 4;
    uint32_t maxPacketBytes = pgr::kS400MaxIsoBytesPerCycle;
    bool frameRateControl = true;
    // Iso bytes per cycle left for this camera on the bus: setupCapture()
    // with a larger packet fails for lack of bandwidth.
    uint32_t isoFreeBytesPerCycle = pgr::kS400MaxIsoBytesPerCycle;
};

// The last frame queued (host CLOCK_MONOTONIC): its exposure start and when
// it became readable (exposure + transfer later).
struct SimFrameTiming {
    int64_t exposureStartNs = 0;
    int64_t queuedNs = 0;
    uint64_t frames = 0;  // frames queued so far
};

// The device. Shared by the bus, the open camera and the test that injects faults.
class SimBumblebee {
  public:
    static Result<std::shared_ptr<SimBumblebee>> create(const SimBumblebeeConfig& config,
                                                        SimScene scene);
    ~SimBumblebee();
    SimBumblebee(const SimBumblebee&) = delete;
    SimBumblebee& operator=(const SimBumblebee&) = delete;

    // ---- fault injection (any thread) ----
    void failBandwidthAllocations(int count);  // next `count` setupCapture() calls fail
    void stall(int frames);                    // camera sends nothing for `frames` periods
    void busReset();                           // open cameras lose capture; device stays
    void unplug();                             // device gone: capture lost, open() fails
    void replug();
    void corruptFrames(int count);       // garbage header + image bytes
    void shortFrames(int count);         // truncated transfers
    void stickCounter(int count);        // FRAME_INFO counter repeats
    void emitFrames(int count);          // stepped mode: queue frames now
    void setIllumination(float factor);  // scene light x factor (AE tests)

    // ---- inspection ----
    uint32_t registerValue(uint64_t offset) const;
    FeatureMode featureMode(CameraFeature feature) const;
    float featureAbsolute(CameraFeature feature) const;  // dB / s
    bool absoluteControl(CameraFeature feature) const;
    bool transmitting() const;
    int openCount() const;
    int isoReleaseCount() const;
    double framePeriodS() const;  // frame pacing: 1 / FRAME_RATE or the transfer time
    double transferS() const;     // one frame on the wire at the current packet size
    uint32_t packetBytes() const;
    float frameRateHz() const;  // 0: FRAME_RATE not set
    SimFrameTiming lastFrameTiming() const;
    const SimBumblebeeConfig& config() const { return config_; }

  private:
    friend class SimCamera;
    friend class SimBus;
    struct Queued {
        uint32_t counter;
        uint32_t cycleTime;
        uint64_t sceneIndex;
    };
    struct Feature {
        FeatureMode mode = FeatureMode::kManual;
        bool absolute = true;
        float value = 0.0F;  // absolute units
    };

    SimBumblebee(const SimBumblebeeConfig& config, SimScene scene);
    void tickerLoop();
    void tickLocked();
    double transferLockedS() const;
    double periodLockedS() const;
    double deliveryDelayLockedS() const;  // shutter (at most a period) + transfer
    void runScheduleLocked();
    void applyFaultLocked(const SimFaultEvent& fault);
    void loseCaptureLocked(bool unplug);
    void notifyFdLocked(uint64_t count);
    void updateLutLocked();
    bool sessionValidLocked(uint64_t session) const;
    Feature& featureLocked(CameraFeature feature);
    const Feature& featureLocked(CameraFeature feature) const;
    FeatureRange rangeOf(CameraFeature feature) const;
    float toAbsolute(CameraFeature feature, uint32_t raw) const;

    SimBumblebeeConfig config_;
    SimScene scene_;
    int widthPx_ = 0;
    int heightPx_ = 0;

    mutable std::mutex mutex_;
    std::condition_variable tickerWake_;
    std::thread ticker_;
    bool stopping_ = false;

    // Device state (mutex_).
    bool plugged_ = true;
    uint64_t session_ = 0;     // bumps on bus reset / unplug: old handles go stale
    uint32_t imageOrder_ = 0;  // 0x884
    uint32_t byteOrder_ = 0x80000001;
    uint32_t frameInfo_ = 0;  // 0x12F8 (enable bits)
    Feature gain_;
    Feature shutter_;
    uint32_t packetBytes_ = 0;
    float frameRateHz_ = 0.0F;  // FRAME_RATE feature, 0 = follow the packet size
    SimFrameTiming lastTiming_;
    bool format7Set_ = false;
    bool transmitting_ = false;
    bool captureSetUp_ = false;
    int dmaBuffers_ = 0;
    int eventFd_ = -1;
    std::deque<Queued> queued_;
    uint32_t counter_ = 0;
    uint64_t ticks_ = 0;
    int openCount_ = 0;
    int isoReleases_ = 0;

    // Pending faults (mutex_).
    int failBandwidth_ = 0;
    int stallFrames_ = 0;
    int corruptFrames_ = 0;
    int shortFrames_ = 0;
    int stuckFrames_ = 0;
    float illumination_ = 1.0F;
    bool scheduleStarted_ = false;
    std::chrono::steady_clock::time_point scheduleStart_;
    size_t nextFault_ = 0;

    // DMA buffers and conversion scratch, sized at setupCapture (mutex_).
    std::vector<std::vector<uint8_t>> dma_;
    size_t nextDma_ = 0;
    cv::Mat lut_;
    cv::Mat scaledLeft_;
    cv::Mat scaledRight_;
};

// The bus with one simulated camera on it (plugged or not). The first
// `absentEnumerations` enumerations find nothing (a camera plugged in after
// the daemon started); open() fails until the camera has been enumerated.
class SimBus final : public Dc1394Bus {
  public:
    explicit SimBus(std::shared_ptr<SimBumblebee> device, int absentEnumerations = 0)
        : device_(std::move(device)), absentEnumerations_(absentEnumerations) {}
    Result<std::vector<CameraInfo>> enumerate() override;
    Result<std::unique_ptr<Dc1394Camera>> open(uint64_t guid) override;
    int enumerations() const { return enumerations_.load(std::memory_order_relaxed); }

  private:
    std::shared_ptr<SimBumblebee> device_;
    int absentEnumerations_ = 0;
    std::atomic<int> enumerations_{0};
};

}  // namespace canopy::drivers
