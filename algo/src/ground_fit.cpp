// GroundFitter (see ground_fit.h).
#include "canopy/algo/ground_fit.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "canopy/algo/ground_geometry.h"

namespace canopy::algo {

namespace {

constexpr int kRefineRounds = 2;  // LS on the band, re-band, LS again
constexpr int64_t kMinBinSupportPx =
    10;  // a disparity bin "supports" the line from this many pixels
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// splitmix64: tiny, portable and fully determined by the seed.
uint64_t nextRandom(uint64_t& state) {
    state += 0x9E3779B97F4A7C15ULL;
    uint64_t z = state;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

Error groundError(const std::string& name, const std::string& why) {
    return Error{"ground." + name + ": " + why};
}

}  // namespace

// The config's [perception.ground] table holds each parameter's range; kept
// here are the rules between parameters and the two bounds the table cannot
// state (it has closed ranges only: max_height_above_ground_m > 0,
// max_slope_deviation in the open (0, 1)).
Status GroundFitter::validate(const GroundParams& p, const CameraModel& camera) {
    if (!(p.maxHeightAboveGroundM > 0.0))
        return groundError("max_height_above_ground_m", "must be > 0");
    if (!(p.maxObstacleHeightM > p.maxHeightAboveGroundM))
        return groundError("max_obstacle_height_m", "must be > max_height_above_ground_m");
    if (!(p.maxSlopeDeviation > 0.0) || p.maxSlopeDeviation >= 1.0)
        return groundError("max_slope_deviation", "must be in (0, 1)");
    if (!(camera.focalPx > 0.0)) return Error{"camera.focal_px: must be > 0"};
    if (!(camera.baselineM > 0.0)) return Error{"camera.baseline_m: must be > 0"};
    if (!(camera.mountHeightM > 0.0)) return Error{"camera.mount_height_m: must be > 0"};
    if (!(std::abs(camera.mountPitchDeg) < 80.0))
        return Error{"camera.mount_pitch_deg: must be in (-80, 80)"};
    return Status::success();
}

Result<GroundFitter> GroundFitter::create(const GroundParams& params, const CameraModel& camera,
                                          int numDisparities) {
    if (Status valid = validate(params, camera); !valid) return valid.error();
    GroundFitter fitter;
    fitter.params_ = params;
    fitter.camera_ = camera;
    fitter.numDisparities_ = numDisparities;
    fitter.priorSlope_ = GroundGeometry::fromPrior(camera).line().slope;
    fitter.binSupport_.assign(static_cast<size_t>(numDisparities), 0);
    fitter.cumulative_.assign(
        static_cast<size_t>(camera.heightPx) * static_cast<size_t>(numDisparities), 0);
    return fitter;
}

bool GroundFitter::slopeAllowed(double slope) const {
    return std::abs(slope - priorSlope_) <= params_.maxSlopeDeviation * priorSlope_;
}

int GroundFitter::pickCell(uint64_t& rng) const {
    const auto target = static_cast<int64_t>(nextRandom(rng) % static_cast<uint64_t>(total_));
    const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), target);
    return static_cast<int>(it - cumulative_.begin());
}

// Calls visit(v, d, count) for every non-empty V-disparity cell whose bin
// lies within ransacInlierPx (px of disparity) of the line's disparity at
// that row, d(v) = (v - c)/m. The band runs along rows because v is exact
// and d carries the matching and binning error.
template <typename Visit>
void forEachBandCell(const cv::Mat& vdisp, const VDisparityLine& line, double tolerancePx,
                     Visit&& visit) {
    const int maxBin = vdisp.cols - 1;
    for (int v = 0; v < vdisp.rows; ++v) {
        const double dLine = (v - line.intercept) / line.slope;
        const int dLo = std::max(1, static_cast<int>(std::ceil(dLine - tolerancePx)));
        const int dHi = std::min(maxBin, static_cast<int>(std::floor(dLine + tolerancePx)));
        const int* row = vdisp.ptr<int>(v);
        for (int d = dLo; d <= dHi; ++d)
            if (row[d] > 0) visit(v, d, row[d]);
    }
}

int64_t GroundFitter::bandScore(const cv::Mat& vdisp, double slope, double intercept) const {
    int64_t score = 0;
    forEachBandCell(vdisp, {slope, intercept}, params_.ransacInlierPx,
                    [&score](int, int, int count) { score += count; });
    return score;
}

// Weighted least squares over the band cells: regress d = a*v + b (v exact,
// d noisy; regressing v on d would be biased by the binning) and invert:
// m = 1/a, c = -b/a.
bool GroundFitter::refine(const cv::Mat& vdisp, VDisparityLine& line) const {
    for (int round = 0; round < kRefineRounds; ++round) {
        double sw = 0.0, sv = 0.0, sd = 0.0, svv = 0.0, svd = 0.0;
        forEachBandCell(vdisp, line, params_.ransacInlierPx, [&](int v, int d, int count) {
            const double w = count;
            sw += w;
            sv += w * v;
            sd += w * d;
            svv += w * v * v;
            svd += w * v * d;
        });
        const double det = sw * svv - sv * sv;
        if (sw <= 0.0 || std::abs(det) < 1e-9) return false;
        const double a = (sw * svd - sv * sd) / det;
        const double b = (sd - a * sv) / sw;
        if (!(a > 0.0)) return false;
        line.slope = 1.0 / a;
        line.intercept = -b / a;
    }
    return true;
}

// Disparity bins with at least kMinBinSupportPx band pixels: a line that
// only crosses an obstacle column or a single row gathers few.
int GroundFitter::supportedBins(const cv::Mat& vdisp, const VDisparityLine& line) {
    std::fill(binSupport_.begin(), binSupport_.end(), 0);
    forEachBandCell(vdisp, line, params_.ransacInlierPx, [this](int, int d, int count) {
        binSupport_[static_cast<size_t>(d)] += count;
    });
    return static_cast<int>(std::count_if(binSupport_.begin(), binSupport_.end(),
                                          [](int64_t n) { return n >= kMinBinSupportPx; }));
}

GroundEstimate GroundFitter::fit(const cv::Mat& vdisp) {
    GroundEstimate estimate;
    int64_t running = 0;
    const int* cells = vdisp.ptr<int>(0);  // continuous: created by allocateHistograms
    for (size_t i = 0; i < cumulative_.size(); ++i) cumulative_[i] = running += cells[i];
    total_ = running;
    if (total_ < params_.minGroundPoints) return estimate;

    uint64_t rng = params_.ransacSeed;
    VDisparityLine best;
    int64_t bestScore = 0;
    for (int it = 0; it < params_.ransacIterations; ++it) {
        const int a = pickCell(rng);
        const int b = pickCell(rng);
        // Cell index = row * numDisparities + disparity bin.
        const int da = a % numDisparities_, db = b % numDisparities_;
        const int va = a / numDisparities_, vb = b / numDisparities_;
        if (da == db) continue;
        const double slope = static_cast<double>(vb - va) / (db - da);
        if (!slopeAllowed(slope)) continue;
        const double intercept = va - slope * da;
        const int64_t score = bandScore(vdisp, slope, intercept);
        if (score > bestScore) {
            bestScore = score;
            best = {slope, intercept};
        }
    }
    if (bestScore == 0) return estimate;
    return fromCandidate(vdisp, best);
}

GroundEstimate GroundFitter::fromCandidate(const cv::Mat& vdisp, VDisparityLine line) {
    if (!refine(vdisp, line) || !slopeAllowed(line.slope)) return GroundEstimate{};
    const int64_t inliers = bandScore(vdisp, line.slope, line.intercept);
    if (inliers < params_.minGroundPoints ||
        supportedBins(vdisp, line) < params_.minInlierDisparities)
        return GroundEstimate{};
    double sw = 0.0, sv = 0.0, sd = 0.0;
    forEachBandCell(vdisp, line, params_.ransacInlierPx, [&](int v, int d, int count) {
        sw += count;
        sv += static_cast<double>(count) * v;
        sd += static_cast<double>(count) * d;
    });
    pivotRow_ = sv / sw;  // sw >= inliers > 0
    pivotDisparityPx_ = sd / sw;
    return estimateFromLine(camera_, line, static_cast<int>(inliers));
}

GroundTracker::GroundTracker(const GroundParams& params, const CameraModel& camera)
    : params_(params), camera_(camera) {}

void GroundTracker::update(GroundEstimate& current, double pivotRow, double pivotDisparityPx) {
    if (!current.valid) {
        if (previous_.valid && heldFrames_ < params_.trackHoldFrames) {
            ++heldFrames_;
            current = previous_;
            current.inlierCount = 0;  // held, not measured
        }
        return;
    }
    heldFrames_ = 0;
    const double alpha = params_.slopeTrackingAlpha;
    if (previous_.valid && alpha > 0.0) {
        const double slope = alpha * previous_.vdispSlope + (1.0 - alpha) * current.vdispSlope;
        const VDisparityLine line{slope, pivotRow - slope * pivotDisparityPx};
        current = estimateFromLine(camera_, line, current.inlierCount);
    }
    previous_ = current;
}

GroundEstimate estimateFromLine(const CameraModel& camera, const VDisparityLine& line,
                                int inlierCount) {
    const GroundGeometry geometry = GroundGeometry::fromLine(camera, line);
    GroundEstimate estimate;
    estimate.valid = true;
    estimate.vdispSlope = line.slope;
    estimate.vdispIntercept = line.intercept;
    estimate.cameraHeightM = geometry.heightM();
    estimate.cameraPitchDeg = geometry.pitchRad() * kRadToDeg;
    estimate.horizonRow =
        std::clamp(static_cast<int>(std::lround(line.intercept)), 0, camera.heightPx - 1);
    estimate.inlierCount = inlierCount;
    return estimate;
}

void smoothEstimate(const CameraModel& camera, double alpha, const GroundEstimate& previous,
                    GroundEstimate& current) {
    if (!(alpha > 0.0) || !previous.valid || !current.valid) return;
    const VDisparityLine line{
        alpha * previous.vdispSlope + (1.0 - alpha) * current.vdispSlope,
        alpha * previous.vdispIntercept + (1.0 - alpha) * current.vdispIntercept};
    current = estimateFromLine(camera, line, current.inlierCount);
}

}  // namespace canopy::algo
