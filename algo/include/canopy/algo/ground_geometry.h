// Flat-ground camera geometry: V-disparity line <-> camera height and pitch,
// and pixel + disparity -> vehicle-frame point and height above the ground.
//
// Frames. Camera (rectified left): x right, y down, z forward along the
// optical axis. World/vehicle: x forward (horizontal), y left, z up, origin
// on the ground below the camera. The camera is tilted down by
// tilt = -pitch (pitch negative = looking down), no roll.
//
// Derivation. A camera point (xc, yc, zc) has, in a level frame with Y down
// and Z forward horizontal,
//     Y = yc*cos(tilt) + zc*sin(tilt),   Z = -yc*sin(tilt) + zc*cos(tilt).
// A pixel (u, v) with disparity d has zc = f*B/d, yc = (v - cy)*B/d,
// xc = (u - cx)*B/d. The ground is Y = h, so for ground pixels
//     (v - cy)*cos(tilt) + f*sin(tilt) = h*d/B
//  => v = m*d + c  with  m = h / (B*cos(tilt))   [rows per px of disparity]
//                        c = cy - f*tan(tilt)     [row of the horizon, d = 0]
// Inverting:  tilt = atan((cy - c)/f),  pitch = -tilt = atan((c - cy)/f),
//             h = m*B*cos(tilt).
// Height above ground of any pixel: z = h - Y = h - (B/d)*((v-cy)*cos(tilt) + f*sin(tilt)).
// Forward distance: x = Z = (B/d)*(f*cos(tilt) - (v-cy)*sin(tilt)); lateral y = -xc.
#pragma once

#include <cmath>

#include "canopy/algo/pipeline.h"

namespace canopy::algo {

struct VDisparityLine {
    double slope = 0.0;      // m, rows per px of disparity
    double intercept = 0.0;  // c, rows (the horizon row)
};

class GroundGeometry {
  public:
    GroundGeometry() = default;
    GroundGeometry(const CameraModel& camera, double heightM, double pitchRad);

    static GroundGeometry fromPrior(const CameraModel& camera);
    static GroundGeometry fromLine(const CameraModel& camera, const VDisparityLine& line);

    VDisparityLine line() const;
    double heightM() const { return heightM_; }
    double pitchRad() const { return -tiltRad_; }
    double horizonRow() const { return camera_.cyPx - camera_.focalPx * std::tan(tiltRad_); }

    // Per-row factor k(v) = (v - cy)*cos(tilt) + f*sin(tilt): height above
    // ground is h - B*k/d. Precompute per row in hot loops.
    double rowHeightFactor(double vPx) const {
        return (vPx - camera_.cyPx) * cosTilt_ + camera_.focalPx * sinTilt_;
    }
    // Per-row factor g(v) = f*cos(tilt) - (v - cy)*sin(tilt): forward x = B*g/d.
    double rowForwardFactor(double vPx) const {
        return camera_.focalPx * cosTilt_ - (vPx - camera_.cyPx) * sinTilt_;
    }

    double heightAboveGroundM(double vPx, double dPx) const {
        return heightM_ - camera_.baselineM * rowHeightFactor(vPx) / dPx;
    }
    double forwardM(double vPx, double dPx) const {
        return camera_.baselineM * rowForwardFactor(vPx) / dPx;
    }
    double lateralM(double uPx, double dPx) const {
        return -(uPx - camera_.cxPx) * camera_.baselineM / dPx;
    }

    const CameraModel& camera() const { return camera_; }

  private:
    CameraModel camera_;
    double heightM_ = 0.0;
    double tiltRad_ = 0.0;
    double cosTilt_ = 1.0;
    double sinTilt_ = 0.0;
};

}  // namespace canopy::algo
