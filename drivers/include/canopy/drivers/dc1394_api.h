// The one thin wrapper between Canopy and libdc1394 (IEEE-1394 IIDC cameras).
//
// Bumblebee2Source talks only to these two interfaces. Two back-ends
// implement them: the real one over libdc1394 (dc1394_bus.cpp, untested
// without a camera) and the simulated Bumblebee2 (sim_bumblebee.h). So all
// the logic above (set-up, conversion, feature control, recovery) runs the
// same on both. No dc1394 type leaves this wrapper.
//
// Errors: set-up calls return Status/Result whose message names the call,
// the camera GUID and libdc1394's error string. The frame-path calls
// (dequeue, enqueue) return a DeviceStatus code and never build strings.
//
// Threading: a Dc1394Camera is used by one thread at a time for capture
// (dequeue/enqueue); register and feature calls may come from another
// thread (libdc1394 serialises them in the kernel; the sim locks).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "canopy/common/result.h"
#include "canopy/drivers/camera_exposure.h"

namespace canopy::drivers {

inline constexpr uint32_t kPointGreyVendorId = 0x00B09D;  // IEEE OUI of Point Grey / FLIR

struct CameraInfo {
    uint64_t guid = 0;
    uint32_t vendorId = 0;
    uint32_t modelId = 0;
    std::string vendor;
    std::string model;
};

enum class ColorCoding { kRaw16, kMono16 };
enum class IsoSpeed { k400 };  // the Bumblebee2 is 1394a
enum class CameraFeature { kGain, kShutter };

// What a feature supports. Absolute units: gain in dB, shutter in seconds
// (IIDC absolute control units).
struct FeatureRange {
    bool present = false;
    bool absoluteCapable = false;
    uint32_t minRaw = 0;
    uint32_t maxRaw = 0;
    float minAbsolute = 0.0F;
    float maxAbsolute = 0.0F;
};

// What Format7 mode 3 allows at a given size and coding (IIDC
// PACKET_PARA_INQ): packets are a multiple of unitBytes, at most maxBytes.
// frameRateControl: the camera has the FRAME_RATE feature with absolute
// control, so the frame rate can be held below what the packet size allows.
struct Format7PacketLimits {
    uint32_t unitBytes = 0;
    uint32_t maxBytes = 0;
    bool frameRateControl = false;
};

// One frame owned by the capture ring between dequeue() and enqueue().
struct DequeuedFrame {
    const uint8_t* data = nullptr;
    size_t bytes = 0;  // image bytes actually received
    int widthPx = 0;   // per the video mode (RAW16: 2 bytes per pixel)
    int heightPx = 0;
    void* handle = nullptr;  // back-end's frame, returned by enqueue()
};

// Frame-path outcome of dequeue()/enqueue().
enum class DeviceStatus {
    kOk,
    kNoFrame,     // POLL policy: nothing queued yet
    kDeviceLost,  // unplugged, bus reset, capture torn down
    kError,       // any other libdc1394 error
};

class Dc1394Camera {
  public:
    // Frees the camera (dc1394_camera_free); stops nothing by itself.
    virtual ~Dc1394Camera() = default;

    virtual const CameraInfo& info() const = 0;

    // Control registers, offsets from the IIDC command register base (the
    // PGR registers 0x884, 0x1040, 0x1048, 0x12F8, 0x1F20, 0x1F28 live there).
    virtual Result<uint32_t> readRegister(uint64_t offset) = 0;
    virtual Status writeRegister(uint64_t offset, uint32_t value) = 0;

    // Format7 mode 3 at full size with the given coding and bytes per packet
    // (frame rate = packetBytes * 8000 / frameBytes), then switches to it.
    virtual Status setFormat7Mode3(ColorCoding coding, int widthPx, int heightPx,
                                   uint32_t packetBytes) = 0;
    virtual Status setIsoSpeed(IsoSpeed speed) = 0;
    // Selects Format7 mode 3 at this size and coding and reads its packet
    // limits (dc1394_format7_get_packet_parameters) and FRAME_RATE presence.
    virtual Result<Format7PacketLimits> format7PacketLimits(ColorCoding coding, int widthPx,
                                                            int heightPx) = 0;
    // FRAME_RATE feature, manual absolute (frames/s): holds the frame rate
    // when the packet size would allow a faster one.
    virtual Status setFrameRate(float fps) = 0;

    virtual Result<FeatureRange> featureRange(CameraFeature feature) = 0;
    virtual Status setFeatureMode(CameraFeature feature, FeatureMode mode) = 0;
    // Switches the feature to absolute control and sets it (dB / s).
    virtual Status setFeatureAbsolute(CameraFeature feature, float value) = 0;
    virtual Status setFeatureRaw(CameraFeature feature, uint32_t value) = 0;
    virtual Result<float> featureAbsolute(CameraFeature feature) = 0;

    virtual Status setTransmission(bool on) = 0;
    // Allocates iso bandwidth and channel and `dmaBuffers` DMA frames.
    virtual Status setupCapture(int dmaBuffers) = 0;
    virtual Status stopCapture() = 0;
    // Readable when a frame is queued; valid between setupCapture and stopCapture.
    virtual int captureFd() const = 0;

    // Frame path: POLL policy, never blocks.
    virtual DeviceStatus dequeue(DequeuedFrame& out) = 0;
    virtual DeviceStatus enqueue(DequeuedFrame& frame) = 0;

    // Recovery: frees every iso channel and bandwidth unit this camera holds
    // (also ones leaked by a crashed process), and resets the bus.
    virtual Status isoReleaseAll() = 0;
    virtual Status resetBus() = 0;
};

class Dc1394Bus {
  public:
    virtual ~Dc1394Bus() = default;
    virtual Result<std::vector<CameraInfo>> enumerate() = 0;
    virtual Result<std::unique_ptr<Dc1394Camera>> open(uint64_t guid) = 0;
};

// The real bus over libdc1394 (dc1394_new). Error names the library call.
Result<std::unique_ptr<Dc1394Bus>> createDc1394Bus();

const char* toString(CameraFeature feature);
const char* toString(FeatureMode mode);
std::string guidToString(uint64_t guid);  // "0x00b09d0100a1b2c3"

}  // namespace canopy::drivers
