// WaterDetector (see water.h for the method).
#include "canopy/algo/water.h"

#include <algorithm>
#include <cmath>

#include "canopy/common/class_ids.h"

namespace canopy::algo {

namespace {

// Evidence votes (dimensionless; a pixel is water at a total >= 1). Tuned
// on canopy-sim's water presets (seeds 1-3) against its dry presets.
// Polarization alone decides when strong; the other cues only tip a weak
// polarization signal, so no non-polarization cue can mark water on its own
// (the thesis's OR of cues marks every smooth, unmatched patch of soil).
constexpr float kWaterEvidence = 1.0f;
constexpr float kPersistentEvidence = 0.7f;    // enough this frame when past frames say water
constexpr float kMaxPolarizationVote = 2.0f;   // cap: one glint must not outlast persistence
constexpr float kMinPolarizationVote = -0.5f;  // ratio below 1: the diffuse-surface side
// Vote sizes follow how much more often each state occurs on water than on
// dry ground in polarized stereo: a match consistent with the plane is rare
// on water (the two views differ), a mirror image below the plane is rare
// on ground, an unmatched pixel is only somewhat more common on water.
constexpr float kInvalidDisparityVote = 0.3f;  // no stereo match on ground (thesis: 65 % on water)
constexpr float kReflectionVote = 0.6f;        // disparity below the ground plane: mirror image
constexpr float kMatchedGroundVote = -0.8f;    // surface texture matched on the plane: solid ground
constexpr float kSmoothVote = 0.2f;            // low texture on the polarized side
constexpr float kSkyVote = 0.2f;               // Rankin's sky-reflection colour rules

// Brightness limits (grey levels) of the ratio cues.
constexpr double kSaturatedLevel = 250.0;  // clipped: the ratio means nothing
constexpr double kRatioDarkOffset = 4.0;   // added to both sides: damps noise in the dark
constexpr double kMinGainLevel = 16.0;     // darker ground is too noisy to estimate G from

// Gain histogram: log(ref/pol) in [-kGainLogRange, kGainLogRange].
constexpr int kGainBins = 512;
constexpr double kGainLogRange = 0.7;  // ratios 0.5-2.0
constexpr int kGainStridePx = 2;       // G from every 2nd row and column
constexpr int kMinGainSamples = 300;   // fewer: keep the previous estimate

constexpr float kMinGroundDispPx = 0.25f;  // rows where the plane is nearer than the horizon
// Disparity error allowed in the polarization ratio: a match is good to a
// pixel; the plane's disparity stands in for an unmatched pixel that may
// sit on a low object (a bush, a root) a few pixels nearer.
constexpr int kCorrespondenceSlackPx = 1;
constexpr int kPlaneSlackPx = 3;

// Sky-reflection rules (Rankin et al. 2004), S and B in [0, 1], H degrees.
constexpr double kSkyMaxSatBright = 0.27;
constexpr double kSkyMinBright = 0.73;
constexpr double kSkyMaxSatGrey = 0.1;
constexpr double kSkyMaxSatBlue = 0.3;
constexpr double kSkyBrightnessMin = 0.6;  // Bmin(S), taken constant (no sky detection here)
constexpr double kDeepWaterHueMinDeg = 240.0;
constexpr double kDeepWaterHueMaxDeg = 285.0;

constexpr double kMaxConfidence = 255.0;
constexpr double kMinDecisionConfidence = 128.0;

constexpr uint8_t kMaskWater = 1;  // water, not yet assigned to a component
constexpr uint8_t kMaskBody = 2;   // water, in a kept component

double hueDeg(double b, double g, double r, double maxC, double delta) {
    constexpr double kSector = 60.0;
    double h = 0.0;
    if (maxC == r)
        h = kSector * (g - b) / delta;
    else if (maxC == g)
        h = kSector * (2.0 + (b - r) / delta);
    else
        h = kSector * (4.0 + (r - g) / delta);
    return h < 0.0 ? h + 360.0 : h;
}

bool skyReflection(const uint8_t* bgr) {
    constexpr double kFull = 255.0;
    const double b = bgr[0] / kFull, g = bgr[1] / kFull, r = bgr[2] / kFull;
    const double maxC = std::max({b, g, r});
    const double delta = maxC - std::min({b, g, r});
    if (maxC <= 0.0) return false;
    const double s = delta / maxC;
    if (s <= kSkyMaxSatBright && maxC >= kSkyMinBright) return true;
    if (maxC <= kSkyBrightnessMin) return false;
    if (s <= kSkyMaxSatGrey) return true;
    if (s > kSkyMaxSatBlue || delta <= 0.0) return false;
    const double h = hueDeg(b, g, r, maxC, delta);
    return h > kDeepWaterHueMinDeg && h < kDeepWaterHueMaxDeg;
}

// 3x3 min (erode) or max (dilate) over rows [firstRow, rows), separable,
// border replicated.
template <bool kDilate>
void morph3(cv::Mat& mask, cv::Mat& tmp, int firstRow) {
    const int cols = mask.cols;
    auto pick = [](uint8_t a, uint8_t b) { return kDilate ? std::max(a, b) : std::min(a, b); };
    for (int v = firstRow; v < mask.rows; ++v) {
        const uint8_t* in = mask.ptr<uint8_t>(v);
        uint8_t* out = tmp.ptr<uint8_t>(v);
        out[0] = pick(in[0], in[std::min(1, cols - 1)]);
        for (int u = 1; u < cols - 1; ++u) out[u] = pick(pick(in[u - 1], in[u]), in[u + 1]);
        if (cols > 1) out[cols - 1] = pick(in[cols - 2], in[cols - 1]);
    }
    for (int v = firstRow; v < mask.rows; ++v) {
        const uint8_t* up = tmp.ptr<uint8_t>(std::max(v - 1, firstRow));
        const uint8_t* mid = tmp.ptr<uint8_t>(v);
        const uint8_t* down = tmp.ptr<uint8_t>(std::min(v + 1, mask.rows - 1));
        uint8_t* out = mask.ptr<uint8_t>(v);
        for (int u = 0; u < cols; ++u) out[u] = pick(pick(up[u], mid[u]), down[u]);
    }
}

// Box sums over the n x n window centred at each pixel of rows
// [firstRow, rows), the window shifted (not cut) to stay inside the image.
// Column sums slide down the rows, then each row's sums slide along it:
// O(1) per pixel, and the inner loops vectorize. squares: sums of x^2
// (int32 holds 15 x 15 x 255^2).
void boxSums(const cv::Mat& src, int n, int firstRow, bool squares, std::vector<int32_t>& columns,
             cv::Mat& sums) {
    const int w = src.cols, h = src.rows, half = n / 2;
    auto addRow = [&](int v, int32_t sign) {
        const uint8_t* in = src.ptr<uint8_t>(v);
        int32_t* col = columns.data();
        for (int u = 0; u < w; ++u) {
            const int32_t x = in[u];
            col[u] += sign * (squares ? x * x : x);
        }
    };
    int top = -1;  // first source row in columns
    for (int v = firstRow; v < h; ++v) {
        const int v0 = std::clamp(v - half, 0, h - n);
        if (top < 0) {
            std::fill(columns.begin(), columns.end(), 0);
            for (int r = v0; r < v0 + n; ++r) addRow(r, 1);
        } else if (v0 != top) {  // moves by one row at a time
            addRow(top, -1);
            addRow(v0 + n - 1, 1);
        }
        top = v0;
        const int32_t* col = columns.data();
        int32_t* out = sums.ptr<int32_t>(v);
        int32_t run = 0;
        for (int u = 0; u < n; ++u) run += col[u];
        for (int u = 0; u <= half; ++u) out[u] = run;
        for (int u = half + 1; u < w - half; ++u) {
            run += col[u + half] - col[u - half - 1];
            out[u] = run;
        }
        for (int u = w - half; u < w; ++u) out[u] = run;
    }
}

double cross(const cv::Point2d& o, const cv::Point2d& a, const cv::Point2d& b) {
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

// Andrew's monotone chain over points sorted by (x, y); returns the vertex
// count written to hull (counter-clockwise, capacity 2n).
int convexHull(const cv::Point2d* pts, int n, cv::Point2d* hull) {
    if (n < 3) {
        std::copy(pts, pts + n, hull);
        return n;
    }
    int k = 0;
    for (int i = 0; i < n; ++i) {
        while (k >= 2 && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0.0) --k;
        hull[k++] = pts[i];
    }
    for (int i = n - 2, lower = k + 1; i >= 0; --i) {
        while (k >= lower && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0.0) --k;
        hull[k++] = pts[i];
    }
    return k - 1;  // last point repeats the first
}

double polygonArea(const cv::Point2d* pts, int n) {
    double twice = 0.0;
    for (int i = 0; i < n; ++i) {
        const cv::Point2d& a = pts[i];
        const cv::Point2d& b = pts[(i + 1) % n];
        twice += a.x * b.y - b.x * a.y;
    }
    return 0.5 * std::abs(twice);
}

}  // namespace

// Each parameter's own range (window_px odd, 3-15, ...) is the config's
// [perception.water] table's; here only what relates it to the image.
Result<WaterDetector> WaterDetector::create(const WaterParams& params, const CameraModel& camera,
                                            bool referenceIsLeft) {
    if (camera.widthPx <= params.windowPx || camera.heightPx <= params.windowPx)
        return Error{"water: image smaller than water.window_px"};
    WaterDetector d;
    d.params_ = params;
    d.camera_ = camera;
    d.referenceIsLeft_ = referenceIsLeft;
    d.halfWindowPx_ = params.windowPx / 2;
    d.invArea_ = 1.0 / (params.windowPx * params.windowPx);
    const int w = camera.widthPx, h = camera.heightPx;
    d.rows_.resize(static_cast<size_t>(h));
    d.sumRef_.create(h, w, CV_32SC1);
    d.sumPol_.create(h, w, CV_32SC1);
    d.sumPolSq_.create(h, w, CV_32SC1);
    d.columnSums_.assign(static_cast<size_t>(w), 0);
    d.eligible_ = cv::Mat::zeros(h, w, CV_8UC1);
    d.evidence_ = cv::Mat::zeros(h, w, CV_32FC1);
    d.mask_ = cv::Mat::zeros(h, w, CV_8UC1);
    d.maskTmp_ = cv::Mat::zeros(h, w, CV_8UC1);
    d.gainHistogram_.assign(kGainBins, 0);
    d.components_ = ComponentGrower(static_cast<size_t>(w) * static_cast<size_t>(h));
    d.rowMinU_.assign(static_cast<size_t>(h), w);
    d.rowMaxU_.assign(static_cast<size_t>(h), -1);
    d.colLastWater_.assign(static_cast<size_t>(w), -1);
    d.colBlocked_.assign(static_cast<size_t>(w), 0);
    d.groundPoints_.resize(2 * static_cast<size_t>(h));
    d.hull_.resize(4 * static_cast<size_t>(h) + 2);
    return d;
}

void WaterDetector::reset() {
    gain_ = 1.0;
    havePrevious_ = false;
    evidence_.setTo(0);
    mask_.setTo(0);
}

bool WaterDetector::inputsOk(const cv::Mat& leftBgr, const cv::Mat& leftGray,
                             const cv::Mat& rightGray, const cv::Mat& disparityPx,
                             const cv::Mat& labels, const cv::Mat& confidence) const {
    const cv::Size size(camera_.widthPx, camera_.heightPx);
    auto is = [&size](const cv::Mat& m, int type) { return m.size() == size && m.type() == type; };
    return (leftBgr.empty() || is(leftBgr, CV_8UC3)) && is(leftGray, CV_8UC1) &&
           is(rightGray, CV_8UC1) && is(disparityPx, CV_32FC1) && is(labels, CV_8UC1) &&
           is(confidence, CV_8UC1);
}

void WaterDetector::detect(const cv::Mat& leftBgr, const cv::Mat& leftGray,
                           const cv::Mat& rightGray, const cv::Mat& disparityPx,
                           const GroundGeometry& geometry, cv::Mat& labels, cv::Mat& confidence,
                           WaterOutput& out) {
    out.bodyCount = 0;
    if (!inputsOk(leftBgr, leftGray, rightGray, disparityPx, labels, confidence)) {
        out.gainRatio = gain_;
        return;
    }
    prepareRows(geometry);
    computeBoxSums(referenceIsLeft_ ? leftGray : rightGray,
                   referenceIsLeft_ ? rightGray : leftGray);
    gain_ = estimateGain(disparityPx, labels);  // mask_ still holds last frame's water
    out.gainRatio = gain_;
    scoreEvidence(leftBgr, disparityPx, labels);
    morphology();
    fillColumns();
    fillRows();
    extractBodies(out);
    writeLabels(labels, confidence);
    havePrevious_ = true;
}

void WaterDetector::prepareRows(const GroundGeometry& geometry) {
    const VDisparityLine line = geometry.line();
    const int h = camera_.heightPx;
    groundHeightM_ = geometry.heightM();
    firstRow_ = h;
    for (int v = h - 1; v >= 0; --v) {
        RowGeometry& row = rows_[static_cast<size_t>(v)];
        row.heightFactor = camera_.baselineM * geometry.rowHeightFactor(v);
        row.groundDispPx =
            line.slope > 0.0 ? static_cast<float>((v - line.intercept) / line.slope) : 0.0f;
        row.forwardM = row.groundDispPx > kMinGroundDispPx
                           ? geometry.forwardM(v, static_cast<double>(row.groundDispPx))
                           : 0.0;
        // Rows are searched bottom-up while the plane stays within range.
        if (firstRow_ == v + 1 && row.groundDispPx > kMinGroundDispPx &&
            row.forwardM <= params_.maxRangeM)
            firstRow_ = v;
    }
}

void WaterDetector::computeBoxSums(const cv::Mat& refGray, const cv::Mat& polGray) {
    const int n = 2 * halfWindowPx_ + 1;
    boxSums(refGray, n, firstRow_, false, columnSums_, sumRef_);
    boxSums(polGray, n, firstRow_, false, columnSums_, sumPol_);
    boxSums(polGray, n, firstRow_, true, columnSums_, sumPolSq_);
}

// Hot path: one load. Columns past the right border read the last one
// (whose window is the same); v is a searched row.
inline double WaterDetector::boxMean(const cv::Mat& sums, int u, int v) const {
    return static_cast<double>(sums.ptr<int32_t>(v)[std::min(u, camera_.widthPx - 1)]) * invArea_;
}

double WaterDetector::estimateGain(const cv::Mat& disparityPx, const cv::Mat& labels) {
    std::fill(gainHistogram_.begin(), gainHistogram_.end(), 0);
    int samples = 0;
    const double binsPerLog = kGainBins / (2.0 * kGainLogRange);
    for (int v = firstRow_; v < camera_.heightPx; v += kGainStridePx) {
        const float* d = disparityPx.ptr<float>(v);
        const uint8_t* label = labels.ptr<uint8_t>(v);
        const uint8_t* water = mask_.ptr<uint8_t>(v);
        for (int u = 0; u < camera_.widthPx; u += kGainStridePx) {
            if (label[u] != toByte(ClassId::kGround) || !(d[u] > 0.0f) || water[u] != 0) continue;
            // Disparities are >= 0 here: truncating d + 0.5 rounds half up.
            const int uRight =
                u - static_cast<int>(d[u] + 0.5f);  // NOLINT(bugprone-incorrect-roundings)
            if (uRight < halfWindowPx_) continue;
            const double ref = boxMean(sumRef_, referenceIsLeft_ ? u : uRight, v);
            const double pol = boxMean(sumPol_, referenceIsLeft_ ? uRight : u, v);
            if (ref < kMinGainLevel || pol < kMinGainLevel || ref > kSaturatedLevel ||
                pol > kSaturatedLevel)
                continue;
            const int bin = static_cast<int>((std::log(ref / pol) + kGainLogRange) * binsPerLog);
            if (bin < 0 || bin >= kGainBins) continue;
            ++gainHistogram_[static_cast<size_t>(bin)];
            ++samples;
        }
    }
    if (samples < kMinGainSamples) return gain_;
    int cumulative = 0;
    for (int bin = 0; bin < kGainBins; ++bin) {
        cumulative += gainHistogram_[static_cast<size_t>(bin)];
        if (2 * cumulative >= samples) return std::exp((bin + 0.5) / binsPerLog - kGainLogRange);
    }
    return gain_;
}

inline float WaterDetector::pixelEvidence(const cv::Mat& leftBgr, float dispPx, int u, int v,
                                          const RowGeometry& row) const {
    float vote = 0.0f;
    if (!(dispPx > 0.0f)) {
        vote += kInvalidDisparityVote;
    } else {
        const double heightM = groundHeightM_ - row.heightFactor / static_cast<double>(dispPx);
        vote += heightM < -params_.minReflectionDepthM ? kReflectionVote : kMatchedGroundVote;
    }
    // The correspondence: the pixel's own match, else where the plane puts it.
    const float corrPx = dispPx > 0.0f ? dispPx : row.groundDispPx;
    // corrPx >= 0: truncating corrPx + 0.5 rounds half up.
    const int uRight = u - static_cast<int>(corrPx + 0.5f);  // NOLINT(bugprone-incorrect-roundings)
    if (uRight < halfWindowPx_) return vote;  // the other view does not see this pixel
    const int uPol = referenceIsLeft_ ? uRight : u;
    const double pol = boxMean(sumPol_, uPol, v);
    const double ratio =
        correspondingRatio(u, uRight, v, dispPx > 0.0f ? kCorrespondenceSlackPx : kPlaneSlackPx);
    if (ratio > 0.0) {
        const double polVote = (ratio - 1.0) / (params_.minPolarizationRatio - 1.0);
        vote += static_cast<float>(std::clamp(polVote, static_cast<double>(kMinPolarizationVote),
                                              static_cast<double>(kMaxPolarizationVote)));
    }
    const double variance = boxMean(sumPolSq_, uPol, v) - pol * pol;
    const double limit = params_.maxTextureStdDev * params_.maxTextureStdDev;
    if (variance < limit) vote += kSmoothVote;  // one-sided: ripples texture running water
    // Colour only matters when it can tip the decision (HSV is the costly part).
    if (!leftBgr.empty() && vote < kWaterEvidence && vote + kSkyVote >= kWaterEvidence &&
        skyReflection(leftBgr.ptr<uint8_t>(v) + ptrdiff_t{3} * u))
        vote += kSkyVote;
    return vote;
}

// ref / (G * pol) at the correspondence, allowing slackPx of disparity
// error: water is bright in the reference at every plausible shift, a
// misaligned shadow edge only at some. So the ratio is the smallest over
// the shifts, and 1 (no evidence) if any shift is at or below 1. 0 when
// either side is clipped. Centre first: most dry ground stops there (and
// no logarithms: this runs for every candidate pixel).
inline double WaterDetector::correspondingRatio(int uLeft, int uRight, int v, int slackPx) const {
    auto ratioAt = [&](int ur) {
        ur = std::max(ur, halfWindowPx_);
        const double ref = boxMean(sumRef_, referenceIsLeft_ ? uLeft : ur, v);
        const double pol = boxMean(sumPol_, referenceIsLeft_ ? ur : uLeft, v);
        if (ref >= kSaturatedLevel || pol >= kSaturatedLevel) return 0.0;
        return (ref + kRatioDarkOffset) / (gain_ * pol + kRatioDarkOffset);
    };
    const double centre = ratioAt(uRight);
    if (centre <= 1.0) return centre;  // dry (or clipped): the shifts cannot add evidence
    double smallest = centre;
    for (int s = 1; s <= slackPx; ++s) {
        const double left = ratioAt(uRight - s);
        const double right = ratioAt(uRight + s);
        if (left == 0.0 || right == 0.0) return 0.0;
        smallest = std::min({smallest, left, right});
        if (smallest <= 1.0) return 1.0;
    }
    return smallest;
}

inline bool WaterDetector::eligible(uint8_t label, float dispPx, const RowGeometry& row) const {
    if (label == toByte(ClassId::kGround)) return true;
    // Anything else with a disparity below the plane is a mirror image (no
    // solid object stands below the ground); unknown without a match may be
    // water; the rest (trunks, obstacles, overhangs) is not.
    if (dispPx > 0.0f)
        return groundHeightM_ - row.heightFactor / static_cast<double>(dispPx) <
               -params_.minReflectionDepthM;
    return label == toByte(ClassId::kUnknown);
}

void WaterDetector::scoreEvidence(const cv::Mat& leftBgr, const cv::Mat& disparityPx,
                                  const cv::Mat& labels) {
    const auto alpha = static_cast<float>(havePrevious_ ? params_.persistenceAlpha : 0.0);
    for (int v = 0; v < camera_.heightPx; ++v) {
        const float* d = disparityPx.ptr<float>(v);
        const uint8_t* label = labels.ptr<uint8_t>(v);
        uint8_t* candidate = eligible_.ptr<uint8_t>(v);
        float* evidence = evidence_.ptr<float>(v);
        uint8_t* water = mask_.ptr<uint8_t>(v);
        const RowGeometry& row = rows_[static_cast<size_t>(v)];
        const bool searched = v >= firstRow_;
        for (int u = 0; u < camera_.widthPx; ++u) {
            candidate[u] = searched && eligible(label[u], d[u], row) ? 1 : 0;
            const float vote = candidate[u] ? pixelEvidence(leftBgr, d[u], u, v, row) : 0.0f;
            evidence[u] = alpha * evidence[u] + (1.0f - alpha) * vote;
            // The filtered evidence keeps water only where this frame does
            // not speak clearly against it: the image moves with the
            // vehicle, and a plain average would drag edges by frames.
            const bool wet = vote >= kWaterEvidence ||
                             (vote >= kPersistentEvidence && evidence[u] >= kWaterEvidence);
            water[u] = candidate[u] && wet ? kMaskWater : 0;
        }
    }
}

void WaterDetector::morphology() {
    if (firstRow_ >= camera_.heightPx) return;
    morph3<false>(mask_, maskTmp_, firstRow_);  // open: drop isolated specks
    morph3<true>(mask_, maskTmp_, firstRow_);
    morph3<true>(mask_, maskTmp_, firstRow_);  // close: fill pinholes
    morph3<false>(mask_, maskTmp_, firstRow_);
    for (int v = firstRow_; v < camera_.heightPx; ++v) {
        uint8_t* water = mask_.ptr<uint8_t>(v);
        const uint8_t* candidate = eligible_.ptr<uint8_t>(v);
        for (int u = 0; u < camera_.widthPx; ++u) water[u] &= candidate[u];
    }
}

// Per column, bridges a run of candidate pixels between two water pixels
// when the run spans at most fillGapM on the ground (the thesis fills
// between the top and bottom water marks; a metric limit keeps two ponds
// apart). Row-major with per-column state, for cache order.
void WaterDetector::fillColumns() {
    if (!(params_.fillGapM > 0.0)) return;
    std::fill(colLastWater_.begin(), colLastWater_.end(), -1);
    std::fill(colBlocked_.begin(), colBlocked_.end(), 0);
    for (int v = firstRow_; v < camera_.heightPx; ++v) {
        uint8_t* water = mask_.ptr<uint8_t>(v);
        const uint8_t* candidate = eligible_.ptr<uint8_t>(v);
        const double forwardM = rows_[static_cast<size_t>(v)].forwardM;
        for (int u = 0; u < camera_.widthPx; ++u) {
            int& last = colLastWater_[static_cast<size_t>(u)];
            uint8_t& blocked = colBlocked_[static_cast<size_t>(u)];
            if (water[u] == 0) {
                if (candidate[u] == 0) blocked = 1;
                continue;
            }
            if (last >= 0 && !blocked && v - last > 1 &&
                rows_[static_cast<size_t>(last)].forwardM - forwardM <= params_.fillGapM) {
                for (int r = last + 1; r < v; ++r) mask_.ptr<uint8_t>(r)[u] = kMaskWater;
            }
            last = v;
            blocked = 0;
        }
    }
}

// Per row, bridges a run of candidate pixels between two water pixels up to
// fillGapM wide on the ground: reflections of dark upright trunks are
// vertical strips of weak polarization across a pond.
void WaterDetector::fillRows() {
    if (!(params_.fillGapM > 0.0)) return;
    for (int v = firstRow_; v < camera_.heightPx; ++v) {
        uint8_t* water = mask_.ptr<uint8_t>(v);
        const uint8_t* candidate = eligible_.ptr<uint8_t>(v);
        const double metresPerPx =
            camera_.baselineM / static_cast<double>(rows_[static_cast<size_t>(v)].groundDispPx);
        const int maxGapPx = static_cast<int>(params_.fillGapM / metresPerPx);
        // Columns the other view does not see carry no polarization cue:
        // the row's first water pixel extends to the border across them.
        const int unseenPx =
            static_cast<int>(std::ceil(rows_[static_cast<size_t>(v)].groundDispPx)) +
            halfWindowPx_ + kCorrespondenceSlackPx;
        int last = -1;
        bool blocked = false;
        for (int u = 0; u < camera_.widthPx; ++u) {
            if (last < 0 && water[u] != 0 && !blocked && u <= unseenPx) {
                std::fill(water, water + u, kMaskWater);
                last = u;
                continue;
            }
            if (water[u] == 0) {
                blocked = blocked || candidate[u] == 0;
                continue;
            }
            if (last >= 0 && !blocked && u - last > 1 && u - last - 1 <= maxGapPx)
                std::fill(water + last + 1, water + u, kMaskWater);
            last = u;
            blocked = false;
        }
    }
}

uint8_t WaterDetector::pixelConfidence(float evidence) {
    const double c = kMinDecisionConfidence + (kMaxConfidence - kMinDecisionConfidence) *
                                                  static_cast<double>(evidence - kWaterEvidence);
    return static_cast<uint8_t>(std::clamp(c, kMinDecisionConfidence, kMaxConfidence));
}

// 4-connected components of the mask (ComponentGrower); its member list
// clears a dropped component.
void WaterDetector::extractBodies(WaterOutput& out) {
    const int w = camera_.widthPx, h = camera_.heightPx;
    uint8_t* mask = mask_.data;  // continuous, w x h
    const auto claim = [mask](int index) {
        if (mask[index] != kMaskWater) return false;
        mask[index] = kMaskBody;
        return true;
    };
    for (int seed = firstRow_ * w; seed < w * h; ++seed) {
        if (!claim(seed)) continue;
        BodyStats stats{0, seed % w, seed % w, seed / w, seed / w, 0.0};
        components_.grow4(seed, w, firstRow_, h, claim,
                          [&](int index) { addToBody(index / w, index % w, stats); });
        if (stats.count < params_.minBodyPixels) {
            for (const int index : components_.members()) mask[index] = 0;
        } else {
            addBody(stats, out);
        }
        for (int r = stats.vMin; r <= stats.vMax; ++r) {
            rowMinU_[static_cast<size_t>(r)] = w;
            rowMaxU_[static_cast<size_t>(r)] = -1;
        }
    }
}

void WaterDetector::addToBody(int v, int u, BodyStats& stats) {
    ++stats.count;
    stats.uMin = std::min(stats.uMin, u);
    stats.uMax = std::max(stats.uMax, u);
    stats.vMin = std::min(stats.vMin, v);
    stats.vMax = std::max(stats.vMax, v);
    stats.confSum += pixelConfidence(evidence_.ptr<float>(v)[u]);
    int& rowMin = rowMinU_[static_cast<size_t>(v)];
    int& rowMax = rowMaxU_[static_cast<size_t>(v)];
    rowMin = std::min(rowMin, u);
    rowMax = std::max(rowMax, u);
}

// Outline: the row extremes of the component, projected onto the ground
// plane at the plane's disparity (x forward, y left), convex hull.
int WaterDetector::outline(const BodyStats& stats, WaterBody& body) {
    int n = 0;
    const double b = camera_.baselineM;
    for (int r = stats.vMax; r >= stats.vMin; --r) {  // forward grows upwards: sorted by x
        const int uMax = rowMaxU_[static_cast<size_t>(r)];
        if (uMax < 0) continue;
        const RowGeometry& row = rows_[static_cast<size_t>(r)];
        const double d = static_cast<double>(row.groundDispPx);
        const double x = row.forwardM;
        const double yRight = -(uMax + 0.5 - camera_.cxPx) * b / d;  // pixel edges
        const double yLeft = -(rowMinU_[static_cast<size_t>(r)] - 0.5 - camera_.cxPx) * b / d;
        groundPoints_[static_cast<size_t>(n++)] = {x, yRight};
        groundPoints_[static_cast<size_t>(n++)] = {x, yLeft};
    }
    const int hullCount = convexHull(groundPoints_.data(), n, hull_.data());
    body.areaM2 = polygonArea(hull_.data(), hullCount);
    body.outlineCount = std::min(hullCount, kMaxWaterOutline);
    for (int i = 0; i < body.outlineCount; ++i) {
        // Evenly spaced hull vertices when the hull has more than fit.
        const int k = hullCount <= kMaxWaterOutline ? i : i * hullCount / kMaxWaterOutline;
        body.outlineXM[static_cast<size_t>(i)] =
            static_cast<float>(hull_[static_cast<size_t>(k)].x);
        body.outlineYM[static_cast<size_t>(i)] =
            static_cast<float>(hull_[static_cast<size_t>(k)].y);
    }
    return hullCount;
}

// Inserts the body into out.bodies, nearest first, keeping kMaxWaterBodies.
void WaterDetector::addBody(const BodyStats& stats, WaterOutput& out) {
    const double nearestM = rows_[static_cast<size_t>(stats.vMax)].forwardM;
    if (out.bodyCount == kMaxWaterBodies &&
        nearestM >= out.bodies[kMaxWaterBodies - 1].nearestRangeM)
        return;
    WaterBody body;
    body.uMinPx = stats.uMin;
    body.uMaxPx = stats.uMax;
    body.vMinPx = stats.vMin;
    body.vMaxPx = stats.vMax;
    body.pixelCount = stats.count;
    body.nearestRangeM = nearestM;
    body.confidence = stats.confSum / (kMaxConfidence * stats.count);
    outline(stats, body);
    int slot = std::min(out.bodyCount, kMaxWaterBodies - 1);
    while (slot > 0 && out.bodies[static_cast<size_t>(slot - 1)].nearestRangeM > nearestM) {
        out.bodies[static_cast<size_t>(slot)] = out.bodies[static_cast<size_t>(slot - 1)];
        --slot;
    }
    out.bodies[static_cast<size_t>(slot)] = body;
    out.bodyCount = std::min(out.bodyCount + 1, kMaxWaterBodies);
}

void WaterDetector::writeLabels(cv::Mat& labels, cv::Mat& confidence) const {
    for (int v = firstRow_; v < camera_.heightPx; ++v) {
        const uint8_t* water = mask_.ptr<uint8_t>(v);
        const float* evidence = evidence_.ptr<float>(v);
        uint8_t* label = labels.ptr<uint8_t>(v);
        uint8_t* conf = confidence.ptr<uint8_t>(v);
        for (int u = 0; u < camera_.widthPx; ++u) {
            if (water[u] != kMaskBody) continue;
            label[u] = toByte(ClassId::kWater);
            conf[u] = pixelConfidence(evidence[u]);
        }
    }
}

}  // namespace canopy::algo
