// GroundGeometry: see the derivation in ground_geometry.h.
#include "canopy/algo/ground_geometry.h"

#include <numbers>

namespace canopy::algo {

namespace {
constexpr double kRadPerDeg = std::numbers::pi / 180.0;
}

GroundGeometry::GroundGeometry(const CameraModel& camera, double heightM, double pitchRad)
    : camera_(camera),
      heightM_(heightM),
      tiltRad_(-pitchRad),
      cosTilt_(std::cos(-pitchRad)),
      sinTilt_(std::sin(-pitchRad)) {}

GroundGeometry GroundGeometry::fromPrior(const CameraModel& camera) {
    return GroundGeometry(camera, camera.mountHeightM, camera.mountPitchDeg * kRadPerDeg);
}

GroundGeometry GroundGeometry::fromLine(const CameraModel& camera, const VDisparityLine& line) {
    const double tilt = std::atan((camera.cyPx - line.intercept) / camera.focalPx);
    const double height = line.slope * camera.baselineM * std::cos(tilt);
    return GroundGeometry(camera, height, -tilt);
}

VDisparityLine GroundGeometry::line() const {
    return VDisparityLine{heightM_ / (camera_.baselineM * cosTilt_), horizonRow()};
}

}  // namespace canopy::algo
