// Gain, shutter and driver-side auto-exposure settings of a camera source:
// what the config names and what a SIGHUP reload hands to a running camera
// (FrameSource::requestExposure). Plain copyable data, no heap, so it can
// travel through a lock-free mailbox to the capture thread.
#pragma once

#include <cstdint>

namespace canopy::drivers {

// IIDC feature modes (libdc1394 DC1394_FEATURE_MODE_*).
enum class FeatureMode { kManual, kAuto, kOnePush };

struct FeatureSetting {
    FeatureMode mode = FeatureMode::kManual;
    float value = 0.0F;  // gain: dB; shutter: ms (manual mode, absolute control)
    int64_t raw = -1;    // raw register value, used when the camera lacks absolute control

    bool operator==(const FeatureSetting&) const = default;
};

struct ExposureSettings {
    FeatureSetting gain{FeatureMode::kManual, 0.0F};
    FeatureSetting shutter{FeatureMode::kManual, 10.0F};

    bool operator==(const ExposureSettings&) const = default;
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

    bool operator==(const AutoExposureConfig&) const = default;
};

// Everything a reload may change on a running camera without reopening it.
struct CameraExposure {
    ExposureSettings exposure;
    AutoExposureConfig autoExposure;

    bool operator==(const CameraExposure&) const = default;
};

}  // namespace canopy::drivers
