// TrunkDetector (see trunk_detector.h for the method).
#include "canopy/algo/trunk_detector.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <span>

#include "canopy/algo/vdisparity.h"
#include "canopy/common/class_ids.h"

namespace canopy::algo {

namespace {

constexpr int kMaxCandidates = 128;   // trunk regions kept per frame (then nearest kMaxTrunks)
constexpr int kMinRegionPixels = 60;  // smaller regions are noise
constexpr uint8_t kNotCandidate = 0;  // open_ states
constexpr uint8_t kOpen = 1;
constexpr uint8_t kConsumed = 2;
constexpr double kBridgeGapM = 0.1;  // region growing bridges gaps this wide at the pixel's depth
constexpr int kMaxBridgePx = 24;
// ... and, closer than kInvalidBridgeRangeM, gaps of missing disparity up to
// kInvalidBridgeGapM wide (close, low-texture bark has disparity only at its
// silhouettes and in streaks; farther away such bridges join trunks that
// stand one behind the other).
constexpr double kInvalidBridgeGapM = 0.3;
constexpr int kMaxInvalidBridgePx = 96;
constexpr double kInvalidBridgeRangeM = 3.5;
constexpr double kMinJoinStepPx = 1.0;  // region growing: at least this |delta d|, px
// ... and within this fraction of the region's mean disparity so far: the
// disparity ramp that block matching leaves at an occlusion edge would
// otherwise chain a trunk to one standing behind it (a close upright trunk
// spans about +-15 % of its mean disparity from base to image top).
constexpr double kMaxRegionDisparitySpread = 0.25;
constexpr double kMinFillTolerancePx = 1.5;  // labelling: at least this |delta d|, px
constexpr double kMinAboveGroundM = 0.0;     // candidates stand above the plane (not reflections)
// A region whose top is this close to the frame's first row with disparity
// (block matching leaves half a block above it) leaves the image there.
constexpr int kTopMarginRows = 2;
// A region whose top rows touch the image's left/right side (within this
// many columns: block matching leaves half a block without disparity there;
// top: within kSideTopFraction of its height) is a trunk cut off by the side
// and needs kSideCutHeightFraction * minHeightM of visible height.
constexpr int kSideMarginCols = 8;
constexpr double kSideTopFraction = 0.1;
constexpr double kSideCutHeightFraction = 0.4;
// A region whose top rows touch instead the left band's line, where block
// matching stops at their disparity (u - d within kSideMarginCols: the left
// image still shows the trunk, the right image does not), is a trunk whose
// upper part runs into the band and needs kBandCutHeightFraction *
// minHeightM. More than at the side: the band cuts a bush or rock into a
// narrow, upright strip as well, and at the side the camera, not the
// matcher, has cut the trunk.
constexpr double kBandCutHeightFraction = 0.6;
constexpr double kTallColumnFraction = 0.5;     // split runs: columns this tall x the tallest
constexpr double kMinElongation = 2.0;          // axis length / width of a trunk region
constexpr double kUniformStripVariance = 12.0;  // a uniform strip of width w has variance w^2/12
constexpr double kWidthBandFraction = 0.25;     // rows of the typical width: within this fraction
constexpr double kWidthBandPx = 2.0;            // ... plus this many px
constexpr double kMinFitRows = 10.0;            // the axis fit needs this many rows
constexpr double kOneSidedRowFraction = 0.5;    // narrower rows (x region width): one silhouette
constexpr double kMaxCentreResidualPx = 3.0;  // second pass of the axis fit drops rows beyond this
constexpr int kEdgeSearchInwardPx = 7;  // block matching fattens by about half a block (11 px)
constexpr int kEdgeSearchOutwardPx = 3;
// Step 5: beside a nearer surface, block matching loses up to a block (the
// default 11 px) whose window straddles the depth step, and right of the
// trunk also the half-occlusion band, up to the disparity range wide, px.
constexpr int kDepthStepBlockPx = 11;
constexpr int kMaxOcclusionBandPx = 64;
constexpr int kEdgeSlackPx = 5;              // half a block
constexpr double kMinEdgeStep = 4.0;         // mean grey-level step that makes an edge
constexpr double kStrongEdgeStep = 24.0;     // mean step of a clear silhouette, grey levels
constexpr double kMaxForeignFraction = 0.3;  // upward growth stops at rows with more foreign depth
constexpr double kMaxBaseExtensionM = 0.25;  // root growth to the ground contact, at most (m)
constexpr double kMinMeanDisparitySigmaPx = 0.1;
constexpr int kBaseIterations = 3;
constexpr double kMaxConfidence = 255.0;
constexpr double kHeightWeight = 0.4;  // confidence = weighted height, edge and density scores
constexpr double kEdgeWeight = 0.3;
constexpr double kDensityWeight = 0.3;
// Tracking (step 6 in trunk_detector.h).
constexpr int kMaxTracks = kMaxTrunks;
constexpr int kMinSeenToCarry = 2;            // a track is carried once the detector found it twice
constexpr double kMaxTrackDepthRatio = 1.25;  // one trunk: disparities within this ratio
constexpr double kMinTrackOverlap = 0.3;      // of the narrower column span
// Carried: at least this share of the predicted strip's valid pixels that
// are not nearer (an occluder hides a trunk; a farther point seen through
// the strip says it is not there) lies at the predicted depth (within
// kMaxTrackDepthRatio).
constexpr double kCarrySupportFraction = 0.6;
constexpr double kCarriedConfidenceDecay = 0.8;  // per carried frame
constexpr int kRatioBins = 90;                   // median ratio to the prediction, 0.5 % bins
constexpr double kMinTrackRatio = 1.0 / kMaxTrackDepthRatio;
constexpr double kRatioBinsPerUnit = kRatioBins / (kMaxTrackDepthRatio - kMinTrackRatio);
constexpr double kMinVisibleColumns = 2.0;  // a carried strip still this wide in the image
// A carried strip's side is trimmed when its outer columns hold more pixels
// behind the predicted depth than at it, by more than this many whole
// columns of the strip's rows (a rounded edge straddles one column).
constexpr int kMinOverhangColumns = 2;
// A detection narrower than this share of its track's predicted width (both
// inside the image) is a part of the trunk.
constexpr double kPartialWidthFraction = 0.9;
// An unmatched detection sharing this much of its columns (at its depth)
// with a carried trunk is a part of that trunk.
constexpr double kPartOverlap = 0.5;
// The camera's forward step per frame, from the trunks found again: the
// median of their range decreases, once at least kMinMotionTracks give one,
// smoothed over frames with this weight for the new frame's median (one
// frame's median scatters by about 0.03 m at 1 m/s; the weight halves that
// and still follows a vehicle starting off within 3 frames).
constexpr int kMinMotionTracks = 3;
constexpr double kMotionSmoothing = 0.5;
// Step 4b: an edge within this many columns of where matching stops (the
// left band at the trunk's disparity, the right side) is tested, px; a
// silhouette's step is this many times the bark's texture step, measured
// along kTextureLines lines inside the strip, each row's step taken as the
// largest within kSilhouetteSlackPx of the line.
constexpr double kSideBandSlackPx = 16.0;
constexpr double kSilhouetteOverTexture = 1.5;
constexpr int kTextureLines = 3;
constexpr int kSilhouetteSlackPx = 6;

double degrees(double rad) {
    return rad * 180.0 / std::numbers::pi;
}

double radians(double deg) {
    return deg * std::numbers::pi / 180.0;
}

// A valid disparity away from the expected one by more than tol.
bool atOtherDepth(float d, double expected, double tol) {
    return d > 0.0f && std::abs(static_cast<double>(d) - expected) > tol;
}

double median(std::vector<double>& values, int count) {
    const auto mid = values.begin() + count / 2;
    std::nth_element(values.begin(), mid, values.begin() + count);
    return *mid;
}

}  // namespace

// Running sums of one region (u, v in px, d in px of disparity).
struct TrunkDetector::RegionStats {
    int count = 0;
    int minU = 0, maxU = 0, minV = 0, maxV = 0;
    int minVAtSide = std::numeric_limits<int>::max();  // top row of pixels at the image's sides
    int minVAtBand = std::numeric_limits<int>::max();  // top row of pixels where matching stops
    double su = 0, sv = 0, suu = 0, svv = 0, suv = 0, sd = 0, sdv = 0, sdd = 0;

    void reset(int u, int v) {
        *this = RegionStats{};
        minU = maxU = u;
        minV = maxV = v;
    }
    // cols: the image width (pixels near its sides give minVAtSide).
    void add(int u, int v, double d, int cols) {
        if (u <= kSideMarginCols || u >= cols - 1 - kSideMarginCols)
            minVAtSide = std::min(minVAtSide, v);
        else if (u - d <= kSideMarginCols)
            minVAtBand = std::min(minVAtBand, v);
        ++count;
        minU = std::min(minU, u);
        maxU = std::max(maxU, u);
        minV = std::min(minV, v);
        maxV = std::max(maxV, v);
        su += u;
        sv += v;
        suu += static_cast<double>(u) * u;
        svv += static_cast<double>(v) * v;
        suv += static_cast<double>(u) * v;
        sd += d;
        sdv += d * v;
        sdd += d * d;
    }
};

// Each parameter's own range is the config's [perception.trunk] table's;
// here only the rules between parameters and the camera.
Status TrunkDetector::validate(const TrunkParams& params, const CameraModel& camera) {
    if (!(params.minDiameterM > 0.0 && params.maxDiameterM > params.minDiameterM))
        return Error{"trunk.min_diameter_m/max_diameter_m: need 0 < min < max"};
    if (camera.widthPx <= 0 || camera.heightPx <= 0 || !(camera.focalPx > 0.0) ||
        !(camera.baselineM > 0.0))
        return Error{"trunk: camera size, focal length and baseline must be > 0"};
    return Status::success();
}

Result<TrunkDetector> TrunkDetector::create(const TrunkParams& params, const CameraModel& camera) {
    if (Status valid = validate(params, camera); !valid) return valid.error();
    TrunkDetector sut;
    sut.params_ = params;
    sut.camera_ = camera;
    sut.minDisparityPx_ = camera.focalPx * camera.baselineM / params.maxRangeM;
    sut.open_.create(camera.heightPx, camera.widthPx, CV_8UC1);
    const size_t rows = static_cast<size_t>(camera.heightPx);
    sut.region_ = ComponentGrower(static_cast<size_t>(camera.widthPx) * rows);
    sut.rowLeft_.resize(rows);
    sut.rowRight_.resize(rows);
    sut.columnCount_.resize(static_cast<size_t>(camera.widthPx));
    sut.stripAgree_.resize(2 * static_cast<size_t>(camera.widthPx));
    sut.stripBehind_.resize(2 * static_cast<size_t>(camera.widthPx));
    sut.scratch_.resize(rows);
    sut.candidates_.resize(kMaxCandidates);
    sut.order_.resize(kMaxCandidates);
    sut.tracks_.resize(kMaxTracks);
    sut.nextTracks_.resize(kMaxTracks);
    sut.trackOf_.assign(kMaxCandidates, -1);
    sut.matchOf_.assign(kMaxTracks, -1);
    sut.stepScratch_.assign(kMaxTracks, 0.0);
    return sut;
}

void TrunkDetector::detect(const cv::Mat& leftGray, const cv::Mat& disparityPx,
                           const GroundGeometry& geometry, cv::Mat& labels, cv::Mat& confidence,
                           TrunkOutput& out) {
    out.count = 0;
    candidateCount_ = 0;
    if (open_.empty()) return;  // default-constructed
    sinTilt_ = std::sin(-geometry.pitchRad());
    cosTilt_ = std::cos(-geometry.pitchRad());
    markCandidates(disparityPx, labels, geometry);
    growRegions(disparityPx, leftGray);
    mergeSplitCandidates(disparityPx, labels);
    followTracks(disparityPx, candidateCount_);
    for (int i = 0; i < candidateCount_; ++i) {
        Candidate& c = candidates_[static_cast<size_t>(i)];
        extendUp(disparityPx, labels, c);
        extendDown(disparityPx, labels, geometry, c);
        const TrunkObject object = toObject(c, geometry);
        fill(c, object.confidence, disparityPx, labels, confidence);
        order_[static_cast<size_t>(i)] = {object.rangeM, i};
    }
    std::sort(order_.begin(), order_.begin() + candidateCount_);
    out.count = std::min(candidateCount_, kMaxTrunks);
    for (int k = 0; k < out.count; ++k) {
        const Candidate& c =
            candidates_[static_cast<size_t>(order_[static_cast<size_t>(k)].second)];
        out.trunks[static_cast<size_t>(k)] = toObject(c, geometry);
    }
    updateTracks();
}

// The candidate as seen after the camera moved along its optical axis so
// that disparities grew by `scale`: every point's offset from the principal
// point scales with it (slant and disparity slope per row stay).
TrunkDetector::Candidate TrunkDetector::scaledAbout(const Candidate& c, double scale) const {
    const double cx = camera_.cxPx, cy = camera_.cyPx;
    auto row = [&](double v) { return cy + (v - cy) * scale; };
    Candidate p = c;
    p.vRef = row(c.vRef);
    p.leftEdge = cx + (c.leftEdge - cx) * scale;
    p.rightEdge = cx + (c.rightEdge - cx) * scale;
    p.dRef = c.dRef * scale;
    p.meanDisparityPx = c.meanDisparityPx * scale;
    p.dSigmaPx = c.dSigmaPx * scale;
    p.regionWidthPx = c.regionWidthPx * scale;
    p.widthGrowthPerRow = c.widthGrowthPerRow / scale;  // the width's change per row stays
    p.pixelCount = static_cast<int>(std::lround(c.pixelCount * scale * scale));
    const int lastRow = camera_.heightPx - 1;
    p.vTop = std::clamp(static_cast<int>(std::lround(row(c.vTop))), 0, lastRow);
    p.vBottom = std::clamp(static_cast<int>(std::lround(row(c.vBottom))), p.vTop, lastRow);
    return p;
}

// Shared columns of a and b at their common middle row, over the narrower
// one's width inside the image (0 when they share no row).
double TrunkDetector::columnOverlap(const Candidate& a, const Candidate& b) const {
    const int top = std::max(a.vTop, b.vTop), bottom = std::min(a.vBottom, b.vBottom);
    if (bottom < top) return 0.0;
    const double vm = 0.5 * (top + bottom);
    const auto [lowA, highA] = edgesAt(a, vm);
    const auto [lowB, highB] = edgesAt(b, vm);
    const double narrower = std::min(highA - lowA, highB - lowB) + 1.0;
    if (narrower <= 0.0) return 0.0;
    const double shared = std::min(highA, highB) - std::max(lowA, lowB) + 1.0;
    return std::max(0.0, shared) / narrower;
}

// The candidate's edge lines at row v, inside the image; an open side is
// the image side (step 4b).
std::pair<double, double> TrunkDetector::edgesAt(const Candidate& c, double v) const {
    const double lastColumn = camera_.widthPx - 1.0;
    return {c.openLeft ? 0.0 : std::max(0.0, c.edgeAt(true, v)),
            c.openRight ? lastColumn : std::min(lastColumn, c.edgeAt(false, v))};
}

// Columns of the candidate inside the image at its middle row.
double TrunkDetector::visibleWidthPx(const Candidate& c) const {
    const auto [left, right] = edgesAt(c, 0.5 * (c.vTop + c.vBottom));
    return right - left + 1.0;
}

// Camera depth (m) of a point at this disparity: Z = f * B / d.
double TrunkDetector::depthOf(double disparityPx) const {
    return camera_.focalPx * camera_.baselineM / disparityPx;
}

// Cut by the image's left or right side, or nearer than
// kInvalidBridgeRangeM: where the detector loses trunks it saw before.
bool TrunkDetector::whereDetectionFails(const Candidate& c) const {
    const double depthM = depthOf(c.meanDisparityPx);
    if (depthM <= kInvalidBridgeRangeM || c.openLeft || c.openRight) return true;
    return c.outerColumn(true) <= kSideMarginCols ||
           c.outerColumn(false) >= camera_.widthPx - 1 - kSideMarginCols;
}

namespace {

bool sameDepth(double disparityA, double disparityB) {
    const double ratio = disparityA / disparityB;
    return ratio <= kMaxTrackDepthRatio && ratio * kMaxTrackDepthRatio >= 1.0;
}

}  // namespace

// Matches this frame's first `detected` candidates to the tracks (the
// predicted trunk and a candidate at its depth share columns), updates the
// camera's step from the matches, then replaces a partial match by its
// track's prediction, appends a carried candidate for each track missed
// where detection fails, and drops the detections that are parts of a
// carried trunk.
void TrunkDetector::followTracks(const cv::Mat& disparityPx, int detected) {
    std::fill(trackOf_.begin(), trackOf_.end(), -1);
    // Each track's detection, predicted with the motion so far.
    for (int t = 0; t < trackCount_; ++t) {
        const Track& track = tracks_[static_cast<size_t>(t)];
        const Candidate predicted = scaledAbout(track.last, growthOf(track));
        int best = -1;
        double bestOverlap = kMinTrackOverlap;
        for (int i = 0; i < detected; ++i) {
            const Candidate& c = candidates_[static_cast<size_t>(i)];
            if (trackOf_[static_cast<size_t>(i)] >= 0 ||
                !sameDepth(c.meanDisparityPx, predicted.meanDisparityPx))
                continue;
            const double overlap = columnOverlap(predicted, c);
            if (overlap >= bestOverlap) {
                bestOverlap = overlap;
                best = i;
            }
        }
        matchOf_[static_cast<size_t>(t)] = best;
        if (best >= 0) trackOf_[static_cast<size_t>(best)] = t;
    }
    updateMotion();
    // Then, with this frame's motion, the tracks the detection missed or
    // found only in part.
    for (int t = 0; t < trackCount_; ++t) {
        const Track& track = tracks_[static_cast<size_t>(t)];
        const Candidate predicted = scaledAbout(track.last, growthOf(track));
        const int best = matchOf_[static_cast<size_t>(t)];
        if (best >= 0) {
            // Narrower than the trunk it continues: only a part was found
            // (one silhouette matched, or patches of a thick trunk's bark).
            // The prediction replaces it when the data bear that out.
            Candidate& found = candidates_[static_cast<size_t>(best)];
            Candidate carried;
            if (track.seen >= kMinSeenToCarry && track.carried < params_.maxCarriedFrames &&
                visibleWidthPx(found) < kPartialWidthFraction * visibleWidthPx(predicted) &&
                carryTrack(disparityPx, track, predicted, carried))
                found = carried;
            continue;
        }
        if (track.seen < kMinSeenToCarry || track.carried >= params_.maxCarriedFrames ||
            candidateCount_ >= kMaxCandidates)
            continue;
        Candidate carried;
        if (!whereDetectionFails(predicted) || !carryTrack(disparityPx, track, predicted, carried))
            continue;
        bool covered = false;  // two tracks that the detector now sees as one trunk
        for (int i = 0; i < detected && !covered; ++i) {
            const Candidate& c = candidates_[static_cast<size_t>(i)];
            covered = sameDepth(c.meanDisparityPx, carried.meanDisparityPx) &&
                      columnOverlap(carried, c) >= kMinTrackOverlap;
        }
        if (covered) continue;
        candidates_[static_cast<size_t>(candidateCount_)] = carried;
        trackOf_[static_cast<size_t>(candidateCount_)] = t;
        ++candidateCount_;
    }
    dropUnconfirmed(detected);
}

// Whether a track's prediction at the candidate's depth reaches the same
// image side as the candidate: a trunk seen before that is leaving the
// image there (its prediction may have drifted off the part still seen).
bool TrunkDetector::leavesWithATrack(const Candidate& c) const {
    const int lastColumn = camera_.widthPx - 1;
    auto atRight = [&](const Candidate& x) {
        return x.openRight || x.outerColumn(false) >= lastColumn - kSideMarginCols;
    };
    auto atLeft = [&](const Candidate& x) {
        return x.openLeft || x.outerColumn(true) <= kSideMarginCols;
    };
    for (int t = 0; t < trackCount_; ++t) {
        const Track& track = tracks_[static_cast<size_t>(t)];
        const Candidate predicted = scaledAbout(track.last, growthOf(track));
        if (!sameDepth(c.meanDisparityPx, predicted.meanDisparityPx)) continue;
        if ((atRight(c) && atRight(predicted)) || (atLeft(c) && atLeft(predicted))) return true;
    }
    return false;
}

// A detection that continues no track but lies at the depth and within the
// columns of a carried trunk is a part of it (a silhouette, a streak of
// bark), not a second trunk: it is dropped. So is one that needs a track
// and continues none, unless a track is leaving the image beside it.
void TrunkDetector::dropUnconfirmed(int detected) {
    constexpr int kDropped = -2;
    for (int i = 0; i < detected; ++i) {
        const Candidate& part = candidates_[static_cast<size_t>(i)];
        if (trackOf_[static_cast<size_t>(i)] >= 0) continue;
        if (part.needsTrack) {
            if (!leavesWithATrack(part)) trackOf_[static_cast<size_t>(i)] = kDropped;
            continue;
        }
        for (int j = 0; j < candidateCount_; ++j) {
            const Candidate& whole = candidates_[static_cast<size_t>(j)];
            if (j == i || !whole.carried ||
                !sameDepth(part.meanDisparityPx, whole.meanDisparityPx) ||
                columnOverlap(part, whole) < kPartOverlap)
                continue;
            trackOf_[static_cast<size_t>(i)] = kDropped;
            break;
        }
    }
    int kept = 0;
    for (int i = 0; i < candidateCount_; ++i) {
        if (trackOf_[static_cast<size_t>(i)] == kDropped) continue;
        candidates_[static_cast<size_t>(kept)] = candidates_[static_cast<size_t>(i)];
        trackOf_[static_cast<size_t>(kept)] = trackOf_[static_cast<size_t>(i)];
        ++kept;
    }
    candidateCount_ = kept;
}

// The camera's forward step this frame: each track found in its last frame
// and again now gives the decrease of its range; their median, smoothed
// over frames. With fewer such tracks the step so far stays.
void TrunkDetector::updateMotion() {
    int count = 0;
    for (int t = 0; t < trackCount_; ++t) {
        const Track& track = tracks_[static_cast<size_t>(t)];
        const int found = matchOf_[static_cast<size_t>(t)];
        if (found < 0 || track.last.carried) continue;
        stepScratch_[static_cast<size_t>(count++)] =
            depthOf(track.last.meanDisparityPx) -
            depthOf(candidates_[static_cast<size_t>(found)].meanDisparityPx);
    }
    if (count < kMinMotionTracks) return;
    const double step = median(stepScratch_, count);
    stepPerFrameM_ =
        motionKnown_ ? stepPerFrameM_ + kMotionSmoothing * (step - stepPerFrameM_) : step;
    motionKnown_ = true;
}

// The disparity ratio that carries the track's last trunk into this frame:
// from the camera's forward step once known (a static trunk at range z
// seen from z - step), else the track's own last growth.
double TrunkDetector::growthOf(const Track& track) const {
    if (!motionKnown_) return track.growthPerFrame;
    const double range = depthOf(track.last.meanDisparityPx);
    const double next = range - stepPerFrameM_;
    if (!(next > range / kMaxTrackDepthRatio)) return kMaxTrackDepthRatio;
    return std::max(kMinTrackRatio, range / next);
}

struct TrunkDetector::CarrySupport {
    int agree = 0;   // valid pixels at the predicted depth (within kMaxTrackDepthRatio)
    int behind = 0;  // valid pixels farther than that
    std::array<int, kRatioBins> histogram{};  // of the agreeing pixels' ratio to the prediction
};

// Counts the strip's support for a carried trunk. byColumn: also per
// column into stripAgree_/stripBehind_, each row's strip mapped onto its
// width at vRef (entry widthPx + k: k columns right of the left edge line
// there), so that a trim follows the edge lines' spread.
void TrunkDetector::countCarrySupport(const cv::Mat& disparityPx, const Candidate& strip,
                                      bool byColumn, CarrySupport& support) {
    const int width = camera_.widthPx;
    if (byColumn) {
        std::fill(stripAgree_.begin(), stripAgree_.end(), 0);
        std::fill(stripBehind_.begin(), stripBehind_.end(), 0);
    }
    const double refWidth = strip.rightEdge - strip.leftEdge + 1.0;
    for (int v = strip.vTop; v <= strip.vBottom; ++v) {
        int u0 = 0, u1 = 0;
        stripColumns(strip, v, u0, u1);
        const double dExpected = strip.disparityAt(v);
        if (!(dExpected > 0.0)) continue;
        const double left = strip.edgeAt(true, v);
        // (an open side's row may reach past its edge line; the lines may
        // even cross there: such a row is not counted by column)
        const double rowWidth = strip.edgeAt(false, v) - left + 1.0;
        const bool rowByColumn = byColumn && rowWidth >= 1.0;
        const double toRef = rowByColumn ? refWidth / rowWidth : 0.0;
        const float* d = disparityPx.ptr<float>(v);
        for (int u = u0; u <= u1; ++u) {
            if (!(d[u] > 0.0f)) continue;
            const double ratio = static_cast<double>(d[u]) / dExpected;
            if (ratio > kMaxTrackDepthRatio) continue;  // nearer: an occluder
            const bool isBehind = ratio < kMinTrackRatio;
            if (isBehind) {
                ++support.behind;
            } else {
                ++support.agree;
                ++support.histogram[static_cast<size_t>(
                    std::min(kRatioBins - 1,
                             static_cast<int>((ratio - kMinTrackRatio) * kRatioBinsPerUnit)))];
            }
            if (!rowByColumn) continue;
            const int k = std::clamp(width + static_cast<int>(std::floor((u - left) * toRef)), 0,
                                     2 * width - 1);
            ++(isBehind ? stripBehind_ : stripAgree_)[static_cast<size_t>(k)];
        }
    }
}

// The columns to trim off the strip's left and right sides (after
// countCarrySupport with byColumn): of its columns, the run holding the
// most pixels at the predicted depth net of those behind it is kept; a
// side beyond it is trimmed when it holds more pixels behind than at the
// depth by over kMinOverhangColumns whole columns of the strip's rows. An
// open side (the image side) is not trimmed.
std::pair<int, int> TrunkDetector::overhangColumns(const Candidate& strip) const {
    const int width = camera_.widthPx;
    const int first = width;
    const int last =
        std::clamp(width + static_cast<int>(std::ceil(strip.rightEdge - strip.leftEdge)), first,
                   2 * width - 1);
    auto net = [&](int k) {
        return stripAgree_[static_cast<size_t>(k)] - stripBehind_[static_cast<size_t>(k)];
    };
    // The run of columns with the largest net sum (Kadane's scan).
    int bestSum = 0, bestFirst = first, bestLast = last, runSum = 0, runFirst = first;
    bool any = false;
    for (int k = first; k <= last; ++k) {
        if (runSum <= 0) {
            runSum = 0;
            runFirst = k;
        }
        runSum += net(k);
        if (!any || runSum > bestSum) {
            any = true;
            bestSum = runSum;
            bestFirst = runFirst;
            bestLast = k;
        }
    }
    const int rows = strip.vBottom - strip.vTop + 1;
    auto excessBehind = [&](int from, int to) {
        int sum = 0;
        for (int k = from; k <= to; ++k) sum -= net(k);
        return sum;
    };
    const int minExcess = kMinOverhangColumns * rows;
    const int left =
        !strip.openLeft && excessBehind(first, bestFirst - 1) > minExcess ? bestFirst - first : 0;
    const int right =
        !strip.openRight && excessBehind(bestLast + 1, last) > minExcess ? last - bestLast : 0;
    return {left, right};
}

// The track's trunk in this frame, if the data bear it out: `predicted`
// (its last trunk scaled by its growth per frame), its sides trimmed back
// where they overhang what lies behind, rescaled by the median ratio of the
// strip's disparities at that depth to the prediction. False when the strip
// holds too little at the predicted depth or too much behind it, or the
// trunk has left the image.
bool TrunkDetector::carryTrack(const cv::Mat& disparityPx, const Track& track,
                               const Candidate& predicted, Candidate& carried) {
    CarrySupport whole;
    countCarrySupport(disparityPx, predicted, true, whole);
    const auto [trimLeft, trimRight] = overhangColumns(predicted);
    const double widthPx = predicted.rightEdge - predicted.leftEdge + 1.0;
    if (trimLeft + trimRight > widthPx - kMinVisibleColumns) return false;
    Candidate strip = predicted;
    strip.leftEdge += trimLeft;
    strip.rightEdge -= trimRight;
    CarrySupport support;
    if (trimLeft + trimRight > 0) {
        countCarrySupport(disparityPx, strip, false, support);
    } else {
        support = whole;
    }
    const int agree = support.agree;
    if (agree < kMinRegionPixels || agree < kCarrySupportFraction * (agree + support.behind))
        return false;
    int bin = 0;
    for (int cumulative = 0; bin < kRatioBins - 1; ++bin) {
        cumulative += support.histogram[static_cast<size_t>(bin)];
        if (2 * cumulative >= agree) break;
    }
    // Within the trunk's own depth relief (front to silhouette) the ratio
    // tells where on the bark the matches lie (often one silhouette only),
    // not that the prediction is off: it corrects only beyond that.
    const double ratio = kMinTrackRatio + (bin + 0.5) / kRatioBinsPerUnit;
    const double relief =
        tolerancePx(predicted, predicted.meanDisparityPx) / predicted.meanDisparityPx;
    const double correction = std::abs(ratio - 1.0) <= relief ? 1.0 : ratio;
    // The trim, moved back into the last frame's columns (the prediction
    // scales them by the growth).
    const double growth = growthOf(track);
    Candidate last = track.last;
    last.leftEdge += trimLeft / growth;
    last.rightEdge -= trimRight / growth;
    carried = scaledAbout(last, growth * correction);
    if (visibleWidthPx(carried) < kMinVisibleColumns) return false;
    carried.carried = true;
    carried.confidenceScale = track.last.confidenceScale * kCarriedConfidenceDecay;
    carried.pixelCount = agree;
    return true;
}

// This frame's trunks (nearest first, after labelling) become the tracks:
// a continued track keeps its count and its growth per frame (geometric
// mean of the last two ratios), a new one starts; a track neither found
// nor carried ends.
void TrunkDetector::updateTracks() {
    int count = 0;
    for (int k = 0; k < candidateCount_ && count < kMaxTracks; ++k) {
        const auto i = static_cast<size_t>(order_[static_cast<size_t>(k)].second);
        const Candidate& c = candidates_[i];
        Track& next = nextTracks_[static_cast<size_t>(count++)];
        next = Track{};
        next.last = c;
        next.seen = c.carried ? 0 : 1;
        const int t = trackOf_[i];
        if (t < 0) continue;
        const Track& before = tracks_[static_cast<size_t>(t)];
        const double growth = std::clamp(c.meanDisparityPx / before.last.meanDisparityPx,
                                         kMinTrackRatio, kMaxTrackDepthRatio);
        next.growthPerFrame =
            before.seen + before.carried >= 2 ? std::sqrt(growth * before.growthPerFrame) : growth;
        next.seen = before.seen + (c.carried ? 0 : 1);
        next.carried = c.carried ? before.carried + 1 : 0;
    }
    std::swap(tracks_, nextTracks_);  // swaps the buffers: no allocation
    trackCount_ = count;
}

// Candidates: not ground, valid disparity within maxRangeM, above the plane.
void TrunkDetector::markCandidates(const cv::Mat& disparityPx, const cv::Mat& labels,
                                   const GroundGeometry& geometry) {
    const double baselineM = camera_.baselineM;
    const auto minD = static_cast<float>(minDisparityPx_);
    firstDisparityRow_ = disparityPx.rows;
    for (int v = 0; v < disparityPx.rows && firstDisparityRow_ == disparityPx.rows; ++v) {
        const float* d = disparityPx.ptr<float>(v);
        if (std::any_of(d, d + disparityPx.cols, [](float x) { return x > 0.0f; }))
            firstDisparityRow_ = v;
    }
    for (int v = 0; v < disparityPx.rows; ++v) {
        const float* d = disparityPx.ptr<float>(v);
        const uint8_t* label = labels.ptr<uint8_t>(v);
        uint8_t* open = open_.ptr<uint8_t>(v);
        // height above ground = h - B*k(v)/d > m  <=>  d*(h - m) > B*k(v)  (d > 0)
        const double rowFactor = baselineM * geometry.rowHeightFactor(v);
        const double margin = geometry.heightM() - kMinAboveGroundM;
        for (int u = 0; u < disparityPx.cols; ++u) {
            const bool candidate = d[u] >= minD && label[u] != toByte(ClassId::kGround) &&
                                   static_cast<double>(d[u]) * margin > rowFactor;
            open[u] = candidate ? kOpen : kNotCandidate;
        }
    }
}

void TrunkDetector::growRegions(const cv::Mat& disparityPx, const cv::Mat& leftGray) {
    const int cols = disparityPx.cols;
    for (int v = 0; v < disparityPx.rows; ++v) {
        const uint8_t* open = open_.ptr<uint8_t>(v);
        for (int u = 0; u < cols; ++u) {
            if (open[u] != kOpen) continue;
            RegionStats stats;
            growOne(disparityPx, v * cols + u, stats);
            if (!tryCandidate(disparityPx, leftGray, stats))
                splitByColumns(disparityPx, leftGray, stats);
        }
    }
}

// Adds the region (its pixels first in region_.members()) as a candidate if it is
// trunk-shaped and its edges stand upright. False: not trunk-shaped.
bool TrunkDetector::tryCandidate(const cv::Mat& disparityPx, const cv::Mat& leftGray,
                                 const RegionStats& stats) {
    if (candidateCount_ >= kMaxCandidates) return true;  // full: nothing more to try
    Candidate& c = candidates_[static_cast<size_t>(candidateCount_)];
    if (!isTrunkShaped(disparityPx, stats, c)) return false;
    fitEdges(stats, leftGray, c);
    const bool upright = std::abs(degrees(std::atan(c.slope))) <= params_.maxTiltDeg;
    if (upright && c.rightEdge - c.leftEdge >= 1.0) ++candidateCount_;
    return true;
}

// A region that is not trunk-shaped may be trunks at about the same depth
// joined by something low (a bush, roots, a log, ground at their depth), or
// a trunk joined to a bush at its base. Each run of columns where the region
// is tall (at least kTallColumnFraction of its tallest column) is tried on
// its own; a region tall over all its columns is not split.
void TrunkDetector::splitByColumns(const cv::Mat& disparityPx, const cv::Mat& leftGray,
                                   const RegionStats& region) {
    if (region.count < kMinRegionPixels) return;
    const int cols = open_.cols;
    const auto count = columnCount_.begin();
    std::fill(count + region.minU, count + region.maxU + 1, 0);
    const auto pixels = region_.members().begin();
    const auto end = pixels + region.count;
    for (auto it = pixels; it != end; ++it) ++count[*it % cols];
    const int peak = *std::max_element(count + region.minU, count + region.maxU + 1);
    const int tall = std::max(1, static_cast<int>(kTallColumnFraction * peak));
    for (int u0 = region.minU; u0 <= region.maxU;) {
        if (count[u0] < tall) {
            ++u0;
            continue;
        }
        int u1 = u0;
        while (u1 < region.maxU && count[u1 + 1] >= tall) ++u1;
        if (u0 == region.minU && u1 == region.maxU) return;
        // The run's pixels first in region_.members() (fitEdges reads them there).
        const auto runEnd = std::partition(pixels, end, [&](int index) {
            const int u = index % cols;
            return u >= u0 && u <= u1;
        });
        RegionStats part;
        part.reset(*pixels % cols, *pixels / cols);
        const auto* d = disparityPx.ptr<float>(0);
        for (auto it = pixels; it != runEnd; ++it)
            part.add(*it % cols, *it / cols, static_cast<double>(d[*it]), cols);
        tryCandidate(disparityPx, leftGray, part);
        u0 = u1 + 1;
    }
}

// A close, thick trunk whose bark has disparity only in patches can give
// several candidates: side by side with a gap of no disparity between them,
// or a streak inside a wider one. Pairs at the same depth whose gap shows no
// other surface become one candidate (repeated until none merge).
void TrunkDetector::mergeSplitCandidates(const cv::Mat& disparityPx, const cv::Mat& labels) {
    bool merged = true;
    while (merged) {
        merged = false;
        for (int i = 0; i < candidateCount_ && !merged; ++i) {
            for (int j = i + 1; j < candidateCount_ && !merged; ++j) {
                Candidate& a = candidates_[static_cast<size_t>(i)];
                const Candidate& b = candidates_[static_cast<size_t>(j)];
                Candidate joined;
                if (!sameTrunk(disparityPx, labels, a, b, joined)) continue;
                a = joined;
                candidates_[static_cast<size_t>(j)] =
                    candidates_[static_cast<size_t>(candidateCount_ - 1)];
                --candidateCount_;
                merged = true;
            }
        }
    }
}

// a and b overlap in rows, agree in depth at their common middle row, and
// are no more than kInvalidBridgeGapM apart there with at most
// kMaxForeignFraction of the gap at another depth; together no wider than
// maxDiameterM. merged: the pair as one candidate, with the larger one's
// slant and disparity fit.
bool TrunkDetector::sameTrunk(const cv::Mat& disparityPx, const cv::Mat& labels, const Candidate& a,
                              const Candidate& b, Candidate& merged) const {
    const int top = std::max(a.vTop, b.vTop);
    const int bottom = std::min(a.vBottom, b.vBottom);
    const int shorter = std::min(a.vBottom - a.vTop, b.vBottom - b.vTop) + 1;
    if (bottom - top + 1 < shorter / 2) return false;
    const int vm = (top + bottom) / 2;
    const Candidate& big = a.pixelCount >= b.pixelCount ? a : b;
    const Candidate& small = a.pixelCount >= b.pixelCount ? b : a;
    auto at = [vm](const Candidate& c, bool left) { return c.edgeAt(left, vm); };
    const double dBigAt = big.dRef + big.dSlope * (vm - big.vRef);
    const double dSmallAt = small.dRef + small.dSlope * (vm - small.vRef);
    if (dBigAt <= 0.0 || std::abs(dBigAt - dSmallAt) > tolerancePx(big, dBigAt)) return false;
    const double left = std::min(at(a, true), at(b, true));
    const double right = std::max(at(a, false), at(b, false));
    const double metresPerPx = camera_.baselineM / dBigAt;
    if ((right - left + 1.0) * metresPerPx > params_.maxDiameterM) return false;
    const double gapStart = std::min(at(a, false), at(b, false));
    const double gapEnd = std::max(at(a, true), at(b, true));
    if ((gapEnd - gapStart - 1.0) * metresPerPx > kInvalidBridgeGapM) return false;
    merged = big;
    merged.widthGrowthPerRow = big.widthGrowthAt(vm);
    merged.vRef = vm;
    merged.leftEdge = left;
    merged.rightEdge = right;
    merged.dRef = dBigAt;
    merged.vTop = std::min(a.vTop, b.vTop);
    merged.vBottom = std::max(a.vBottom, b.vBottom);
    merged.pixelCount = a.pixelCount + b.pixelCount;
    merged.meanDisparityPx =
        (a.meanDisparityPx * a.pixelCount + b.meanDisparityPx * b.pixelCount) / merged.pixelCount;
    merged.edgeStrength = std::max(a.edgeStrength, b.edgeStrength);
    merged.openLeft = a.openLeft || b.openLeft;
    merged.openRight = a.openRight || b.openRight;
    merged.needsTrack = a.needsTrack && b.needsTrack;
    merged.visibleHeightM = (merged.vBottom - merged.vTop + 1) * metresPerPx;
    if (gapEnd <= gapStart + 1.0) return true;  // overlapping: nothing between them
    // The gap over the common rows: another surface there means two trunks.
    int foreign = 0, width = 0;
    for (int v = top; v <= bottom; ++v) {
        const double shift = merged.slope * (v - vm);
        const int u0 = std::max(0, static_cast<int>(std::ceil(gapStart + shift)));
        const int u1 = std::min(disparityPx.cols - 1, static_cast<int>(std::floor(gapEnd + shift)));
        const double dExpected = merged.dRef + merged.dSlope * (v - vm);
        const double tol = tolerancePx(merged, dExpected);
        const float* d = disparityPx.ptr<float>(v);
        const uint8_t* label = labels.ptr<uint8_t>(v);
        for (int u = u0; u <= u1; ++u) {
            foreign += d[u] > 0.0f && (std::abs(static_cast<double>(d[u]) - dExpected) > tol ||
                                       label[u] == toByte(ClassId::kGround));
        }
        width += std::max(0, u1 - u0 + 1);
    }
    return foreign <= kMaxForeignFraction * width;
}

// Breadth-first growth from one seed (ComponentGrower); the region's pixels
// stay in region_.members().
// A neighbour that is not a candidate (no disparity on low-texture bark,
// or labelled ground) is bridged: the growth looks past it, up to
// kBridgeGapM at the pixel's depth, for a candidate at the same depth.
void TrunkDetector::growOne(const cv::Mat& disparityPx, int seedIndex, RegionStats& stats) {
    const int cols = disparityPx.cols;
    const int rows = disparityPx.rows;
    const auto* dAll = disparityPx.ptr<float>(0);  // continuous: FrameResult / test images
    uint8_t* open = open_.ptr<uint8_t>(0);
    const auto stepFraction = static_cast<float>(params_.joinStepFraction);
    const auto minStep = static_cast<float>(kMinJoinStepPx);
    const double bridgePerPx = kBridgeGapM / camera_.baselineM;  // px of gap per px of disparity
    const double invalidBridgePerPx = kInvalidBridgeGapM / camera_.baselineM;
    const double invalidBridgeMinD = camera_.focalPx * camera_.baselineM / kInvalidBridgeRangeM;
    open[seedIndex] = kConsumed;
    stats.reset(seedIndex % cols, seedIndex / cols);
    region_.grow(seedIndex, [&](int index, const auto& push) {
        const int u = index % cols;
        const int v = index / cols;
        const float d = dAll[index];
        stats.add(u, v, static_cast<double>(d), cols);
        const float step = std::max(minStep, stepFraction * d);
        const auto meanD = static_cast<float>(stats.sd / stats.count);
        const auto spread = static_cast<float>(kMaxRegionDisparitySpread) * meanD;
        const int gap = std::max(
            1, std::min(kMaxBridgePx, static_cast<int>(bridgePerPx * static_cast<double>(d))));
        const int invalidGap =
            static_cast<double>(d) < invalidBridgeMinD
                ? gap
                : std::max(gap,
                           std::min(kMaxInvalidBridgePx,
                                    static_cast<int>(invalidBridgePerPx * static_cast<double>(d))));
        // Walks from the pixel in one direction (delta per step, `room` steps
        // inside the image): joins the first candidate at the same depth.
        // Beyond `gap` steps only pixels without disparity are bridged.
        auto visit = [&](int delta, int room) {
            const int reach = std::min(room, invalidGap);
            for (int k = 1; k <= reach; ++k) {
                const int n = index + k * delta;
                if (open[n] == kNotCandidate) {
                    if (k >= gap && dAll[n] > 0.0f) return;
                    continue;
                }
                if (open[n] == kOpen && std::abs(dAll[n] - d) <= step &&
                    std::abs(dAll[n] - meanD) <= spread) {
                    open[n] = kConsumed;
                    push(n);
                }
                return;
            }
        };
        visit(-1, u);
        visit(1, cols - 1 - u);
        visit(-cols, v);
        visit(cols, rows - 1 - v);
    });
}

// Tall, elongated, upright, of trunk width: from the region's second moments.
bool TrunkDetector::isTrunkShaped(const cv::Mat& disparityPx, const RegionStats& s,
                                  Candidate& c) const {
    if (s.count < kMinRegionPixels) return false;
    const double n = s.count;
    const double mu = s.su / n, mv = s.sv / n, md = s.sd / n;
    const double cuu = s.suu / n - mu * mu, cvv = s.svv / n - mv * mv, cuv = s.suv / n - mu * mv;
    const double tiltRad = 0.5 * std::atan2(2.0 * cuv, cvv - cuu);  // major axis from vertical
    const double half = 0.5 * (cuu + cvv);
    const double spread = std::sqrt(0.25 * (cvv - cuu) * (cvv - cuu) + cuv * cuv);
    const double lengthPx = std::sqrt(kUniformStripVariance * (half + spread));
    const double widthPx = std::sqrt(kUniformStripVariance * std::max(0.0, half - spread));
    const double metresPerPx = camera_.baselineM / md;  // Z/f = B/d
    const double heightM = (s.maxV - s.minV + 1) * metresPerPx;
    const double widthM = widthPx * metresPerPx;
    // The top row's ray rises: a trunk that leaves the image there is at
    // least as tall as the mount height.
    const bool leavesTop = s.minV <= firstDisparityRow_ + kTopMarginRows;
    // A close trunk that leans out of the image: its top is cut at the side.
    const bool topAtSide =
        s.minVAtSide <= s.minV + static_cast<int>(kSideTopFraction * (s.maxV - s.minV + 1));
    const bool topAtBand =
        s.minVAtBand <= s.minV + static_cast<int>(kSideTopFraction * (s.maxV - s.minV + 1));
    const double minHeightM = topAtSide   ? kSideCutHeightFraction * params_.minHeightM
                              : topAtBand ? kBandCutHeightFraction * params_.minHeightM
                                          : params_.minHeightM;
    if (heightM < minHeightM && !leavesTop) return false;
    if (std::abs(degrees(tiltRad)) > params_.maxTiltDeg) return false;
    if (widthM < params_.minDiameterM || widthM > params_.maxDiameterM) return false;
    // A thick, close trunk cannot look elongated: the pitched camera sees
    // only about 2 m of it. Tall enough on its own, it passes when it goes on
    // up to the image top through rows without disparity.
    auto upToTheTop = [&] {
        return continuesToTheTop(disparityPx, s.minV, mu + std::tan(tiltRad) * (s.minV - mv),
                                 widthPx, md);
    };
    if (!leavesTop && lengthPx < kMinElongation * widthPx &&
        (heightM < params_.minHeightM || !upToTheTop()))
        return false;
    // Shorter than minHeightM by the side's allowance alone, and what lies
    // above it shows another depth: it may be a rock or bush that goes on
    // beyond the image side as well. Such a one is kept only as the
    // continuation of a track (a trunk seen whole before, now leaving the
    // image).
    const bool needsTrack =
        topAtSide && heightM < params_.minHeightM && !leavesTop && !upToTheTop();
    c = Candidate{};
    c.vRef = mv;
    c.slope = std::tan(tiltRad);
    c.meanDisparityPx = md;
    // Disparity linear in the row: least squares d = dRef + dSlope * (v - mv).
    c.dSlope = cvv > 0.0 ? (s.sdv / n - md * mv) / cvv : 0.0;
    c.dRef = md;
    const double residual = s.sdd / n - md * md - c.dSlope * c.dSlope * cvv;
    c.dSigmaPx = std::sqrt(std::max(0.0, residual));
    // Step 4: the width grows per row as the disparity does (d'/d of the
    // fit), within what a lean of up to maxTiltDeg towards or away from the
    // camera adds to an upright trunk's: tan(lean) / f. An upright trunk's
    // disparity is proportional to g(v) = f*cos(tilt) - (v - cy)*sin(tilt).
    const double g = camera_.focalPx * cosTilt_ - (mv - camera_.cyPx) * sinTilt_;
    const double upright = g > 0.0 ? -sinTilt_ / g : 0.0;
    const double lean = std::tan(radians(params_.maxTiltDeg)) / camera_.focalPx;
    c.widthGrowthPerRow = std::clamp(c.dSlope / md, upright - lean, upright + lean);
    c.vTop = s.minV;
    c.vBottom = s.maxV;
    c.pixelCount = s.count;
    c.visibleHeightM = heightM;
    c.regionWidthPx = widthPx;
    c.needsTrack = needsTrack;
    return true;
}

// The rows above a region's top, up to the frame's first row with
// disparity, over the region's width: none of them may hold more than
// kMaxForeignFraction of pixels at another depth (the trunk continues up
// through bark without disparity; a bush or rock shows what lies behind it).
bool TrunkDetector::continuesToTheTop(const cv::Mat& disparityPx, int topRow, double centreU,
                                      double widthPx, double dTrunk) const {
    const int u0 = std::max(0, static_cast<int>(std::lround(centreU - 0.5 * widthPx)));
    const int u1 =
        std::min(disparityPx.cols - 1, static_cast<int>(std::lround(centreU + 0.5 * widthPx)));
    if (u1 < u0 || topRow <= firstDisparityRow_) return false;
    const double tol = std::max(kMinFillTolerancePx, dTrunk * (params_.fillToleranceFraction +
                                                               widthPx / (2.0 * camera_.focalPx)));
    for (int v = firstDisparityRow_; v < topRow; ++v) {
        const float* d = disparityPx.ptr<float>(v);
        int foreign = 0;
        for (int u = u0; u <= u1; ++u)
            foreign += d[u] > 0.0f && std::abs(static_cast<double>(d[u]) - dTrunk) > tol;
        if (foreign > kMaxForeignFraction * (u1 - u0 + 1)) return false;
    }
    return true;
}

// Edge lines at the median per-row extent of the region, with the slant of
// a line fitted through the row centres. Only rows of the region's typical
// width take part: rows where it merged with a bush or a root are wider.
void TrunkDetector::fitEdges(const RegionStats& s, const cv::Mat& leftGray, Candidate& c) {
    collectRowExtents(s);
    int rowsUsed = 0;
    for (int v = s.minV; v <= s.maxV; ++v) {
        const auto r = static_cast<size_t>(v);
        if (rowLeft_[r] >= 0)
            scratch_[static_cast<size_t>(rowsUsed++)] = rowRight_[r] - rowLeft_[r] + 1;
    }
    double typicalWidth = median(scratch_, rowsUsed);
    // Close bark with little texture: many rows hold disparity at one
    // silhouette only (about a block wide) while the region spans the whole
    // trunk. Those rows are narrower than the region; the width is then the
    // median of the rows that span it.
    const double spanningPx = kOneSidedRowFraction * c.regionWidthPx;
    if (typicalWidth < spanningPx) {
        int spanning = 0;
        for (int i = 0; i < rowsUsed; ++i) {
            const double w = scratch_[static_cast<size_t>(i)];
            if (w >= spanningPx) scratch_[static_cast<size_t>(spanning++)] = w;
        }
        if (spanning >= kMinFitRows) typicalWidth = median(scratch_, spanning);
    }
    const double widthBand = kWidthBandFraction * typicalWidth + kWidthBandPx;
    auto typical = [&](int v) {
        const auto r = static_cast<size_t>(v);
        return rowLeft_[r] >= 0 &&
               std::abs(rowRight_[r] - rowLeft_[r] + 1 - typicalWidth) <= widthBand;
    };
    // The axis: through the row centres (the moments' slope when too few).
    c.slope = fitSlope(
        s, typical, [&](size_t r) { return 0.5 * (rowLeft_[r] + rowRight_[r]); }, c.vRef, c.slope);
    const double spread = 0.5 * typicalWidth * c.widthGrowthPerRow;
    for (const bool left : {true, false}) {
        rowsUsed = 0;
        const double edgeSlope = left ? c.slope - spread : c.slope + spread;
        for (int v = s.minV; v <= s.maxV; ++v) {
            if (!typical(v)) continue;
            const auto r = static_cast<size_t>(v);
            scratch_[static_cast<size_t>(rowsUsed++)] =
                (left ? rowLeft_[r] : rowRight_[r]) - edgeSlope * (v - c.vRef);
        }
        (left ? c.leftEdge : c.rightEdge) = rowsUsed > 0 ? median(scratch_, rowsUsed) : 0.0;
    }
    if (leftGray.empty()) return;
    if (params_.refineEdges) {
        double leftStep = 0.0, rightStep = 0.0;
        const double left = refineEdge(leftGray, c, c.leftEdge, true, leftStep);
        const double right = refineEdge(leftGray, c, c.rightEdge, false, rightStep);
        c.edgeStrength = 0.5 * (leftStep + rightStep);
        if (right - left >= 1.0) {
            c.leftEdge = left;
            c.rightEdge = right;
        }
    }
    if (params_.openToImageSides) {
        openToImageSides(leftGray, c);
        if (c.openLeft != c.openRight) slantByClosedEdge(s, leftGray, c);
    }
}

// A candidate open on one side: there the region's extent, row by row, is
// where matching stopped (close bark may match in some rows only at its
// silhouette), not the trunk's, and it tilts the row centres. The axis (its
// bearing, range and the upright test) keeps that slant: the open side's
// position is unknown anyway. But the closed edge line is the silhouette
// seen in every row, and the strip is labelled and carried along it: its
// slope is fitted to the closed side's extent in every row of the region,
// and set through the width's change per row (only the closed edge shows
// it). The edge keeps its column at vRef and is refined along the new line.
void TrunkDetector::slantByClosedEdge(const RegionStats& s, const cv::Mat& leftGray,
                                      Candidate& c) const {
    const bool closedLeft = c.openRight;
    const double closedSlope = fitSlope(
        s, [&](int v) { return rowLeft_[static_cast<size_t>(v)] >= 0; },
        [&](size_t r) { return closedLeft ? rowLeft_[r] : rowRight_[r]; }, c.vRef,
        c.edgeSlope(closedLeft));
    // edgeSlope(closed) = slope -/+ half the width times its change per row.
    auto followClosedEdge = [&] {
        const double widthPx = c.rightEdge - c.leftEdge + 1.0;
        c.widthGrowthPerRow =
            2.0 * (closedLeft ? c.slope - closedSlope : closedSlope - c.slope) / widthPx;
    };
    followClosedEdge();
    if (!params_.refineEdges) return;
    double step = 0.0;
    double& edge = closedLeft ? c.leftEdge : c.rightEdge;
    const double refined = refineEdge(leftGray, c, edge, closedLeft, step);
    if (c.rightEdge - c.leftEdge < 1.0 + std::abs(refined - edge)) return;
    edge = refined;
    followClosedEdge();
}

// Per row of the region (region_.members()), its leftmost and rightmost column.
void TrunkDetector::collectRowExtents(const RegionStats& s) {
    const int cols = open_.cols;
    std::fill(rowLeft_.begin() + s.minV, rowLeft_.begin() + s.maxV + 1, -1);
    const std::span<const int> members = region_.members();
    for (int i = 0; i < s.count; ++i) {
        const int index = members[static_cast<size_t>(i)];
        const int u = index % cols;
        const auto v = static_cast<size_t>(index / cols);
        if (rowLeft_[v] < 0) {
            rowLeft_[v] = rowRight_[v] = u;
        } else {
            rowLeft_[v] = std::min(rowLeft_[v], u);
            rowRight_[v] = std::max(rowRight_[v], u);
        }
    }
}

// Least-squares line u = centre + slope * (v - vRef) through a column per
// selected row (columnOf), refitted once without rows far from the first
// fit. Returns the slope, or `fallback` when too few rows take part.
template <typename RowFilter, typename RowColumn>
double TrunkDetector::fitSlope(const RegionStats& s, RowFilter selected, RowColumn columnOf,
                               double vRef, double fallback) const {
    double centre = 0.0, slope = fallback, maxResidual = 1e9;
    for (int pass = 0; pass < 2; ++pass) {
        double n = 0, sv = 0, sc = 0, svv = 0, svc = 0;
        for (int v = s.minV; v <= s.maxV; ++v) {
            if (!selected(v)) continue;
            const double column = columnOf(static_cast<size_t>(v));
            const double dv = v - vRef;
            if (pass > 0 && std::abs(column - centre - slope * dv) > maxResidual) continue;
            n += 1;
            sv += dv;
            sc += column;
            svv += dv * dv;
            svc += dv * column;
        }
        const double det = n * svv - sv * sv;
        if (n < kMinFitRows || det <= 0.0) return fallback;
        slope = (n * svc - sv * sc) / det;
        centre = (sc - slope * sv) / n;
        maxResidual = kMaxCentreResidualPx;
    }
    return slope;
}

// Mean intensity step across the line u = offset + slope * (v - vRef) over
// the candidate's rows (left edge: between columns u-1 and u; right: u and
// u+1), grey levels; with slackPx > 0 each row takes its largest step within
// that many columns of the line (a silhouette that curves with perspective).
// used: the rows where the step lies inside the image.
double TrunkDetector::stepAlong(const cv::Mat& gray, const Candidate& c, double offset,
                                double lineSlope, bool left, int slackPx, int& used) const {
    double sum = 0.0;
    used = 0;
    for (int v = c.vTop; v <= c.vBottom; ++v) {
        const int col = static_cast<int>(std::lround(offset + lineSlope * (v - c.vRef)));
        const int a = left ? col - 1 : col;
        if (a < 0 || a + 1 >= gray.cols) continue;
        const uint8_t* row = gray.ptr<uint8_t>(v);
        int step = 0;
        for (int b = std::max(0, a - slackPx); b <= std::min(gray.cols - 2, a + slackPx); ++b)
            step =
                std::max(step, std::abs(static_cast<int>(row[b + 1]) - static_cast<int>(row[b])));
        sum += step;
        ++used;
    }
    return used > 0 ? sum / used : 0.0;
}

// Moves one edge line to the offset with the largest mean intensity step
// across it. meanStep: that step, grey levels.
double TrunkDetector::refineEdge(const cv::Mat& gray, const Candidate& c, double edge, bool left,
                                 double& meanStep) const {
    const int inward = left ? 1 : -1;
    const int maxIn =
        std::min(kEdgeSearchInwardPx, static_cast<int>((c.rightEdge - c.leftEdge) / 2.0) - 1);
    double bestScore = -1.0;
    int bestOffset = 0;
    for (int k = -kEdgeSearchOutwardPx; k <= maxIn; ++k) {
        int used = 0;
        const double score =
            stepAlong(gray, c, edge + inward * k, c.edgeSlope(left), left, 0, used);
        if (score > bestScore) {
            bestScore = score;
            bestOffset = k;
        }
    }
    meanStep = std::max(0.0, bestScore);
    return bestScore >= kMinEdgeStep ? edge + inward * bestOffset : edge;
}

// Step 4b. A left-image column u < d shows a point the right image does not
// hold, so a trunk at disparity d has no disparity left of about d plus
// half a block, and none in the last half block on the right. An edge at
// that limit is where matching stopped, not a silhouette unless the image
// shows one there: a step along the edge line clearly above the bark's own
// texture (kSilhouetteOverTexture x the mean step along lines inside the
// strip). Without one there, the strongest such step beyond it is the
// silhouette; without any, the trunk is open to the image side: its strip
// reaches the side, and its edge stays where it was measured (diameter and
// bearing do not guess beyond it).
void TrunkDetector::openToImageSides(const cv::Mat& gray, Candidate& c) const {
    const double vm = 0.5 * (c.vTop + c.vBottom);
    const bool leftAtLimit = c.edgeAt(true, vm) <= c.disparityAt(vm) + kSideBandSlackPx;
    const bool rightAtLimit = c.edgeAt(false, vm) >= camera_.widthPx - 1 - kSideBandSlackPx;
    if (!leftAtLimit && !rightAtLimit) return;
    const int minRows = std::max(static_cast<int>(kMinFitRows), (c.vBottom - c.vTop + 1) / 2);
    double texture = 0.0;
    int used = 0;
    for (int k = 1; k <= kTextureLines; ++k) {
        const double offset = c.leftEdge + (c.rightEdge - c.leftEdge) * k / (kTextureLines + 1.0);
        texture += stepAlong(gray, c, offset, c.slope, true, kSilhouetteSlackPx, used);
    }
    const double threshold =
        std::max(kMinEdgeStep, kSilhouetteOverTexture * texture / kTextureLines);
    for (const bool left : {true, false}) {
        if (!(left ? leftAtLimit : rightAtLimit)) continue;
        // The lines keep the axis's slant: the edge's spread would be half the
        // change of a width measured only up to where matching stopped.
        const double lineSlope = c.slope;
        const double atTop = lineSlope * (c.vTop - c.vRef);
        const double atBottom = lineSlope * (c.vBottom - c.vRef);
        double& edge = left ? c.leftEdge : c.rightEdge;
        if (stepAlong(gray, c, edge, lineSlope, left, kSilhouetteSlackPx, used) >= threshold)
            continue;
        // Offsets beyond the edge, up to the line leaving the image at every row.
        const double outside =
            left ? -std::max(atTop, atBottom) - 1.0 : camera_.widthPx - std::min(atTop, atBottom);
        const int direction = left ? -1 : 1;
        double best = threshold;
        bool found = false;
        for (double offset = std::round(edge) + direction;
             left ? offset > outside : offset < outside; offset += direction) {
            const double step =
                stepAlong(gray, c, offset, lineSlope, left, kSilhouetteSlackPx, used);
            if (used >= minRows && step >= best) {
                best = step;
                edge = offset;
                found = true;
            }
        }
        (left ? c.openLeft : c.openRight) = !found;
    }
}

// The image columns between the candidate's edge lines at row v (u1 < u0:
// none inside the image).
void TrunkDetector::stripColumns(const Candidate& c, int v, int& u0, int& u1) const {
    const auto [left, right] = edgesAt(c, v);
    u0 = static_cast<int>(std::ceil(left));
    u1 = static_cast<int>(std::floor(right));
}

// Pixels of the strip between the edges at row v that belong to another
// surface: a disparity away from the trunk's, or labelled ground.
int TrunkDetector::foreignPixels(const cv::Mat& disparityPx, const cv::Mat& labels,
                                 const Candidate& c, int v, int& stripWidth) const {
    int u0 = 0, u1 = 0;
    stripColumns(c, v, u0, u1);
    stripWidth = std::max(0, u1 - u0 + 1);
    const double dExpected = c.disparityAt(v);
    const double tol = tolerancePx(c, dExpected);
    const float* d = disparityPx.ptr<float>(v);
    const uint8_t* label = labels.ptr<uint8_t>(v);
    int foreign = 0;
    for (int u = u0; u <= u1; ++u) {
        const bool valid = d[u] > 0.0f;
        foreign += valid && (std::abs(static_cast<double>(d[u]) - dExpected) > tol ||
                             label[u] == toByte(ClassId::kGround));
    }
    return foreign;
}

// Grows the top upwards through rows whose strip holds no more than
// kMaxForeignFraction of another surface (bands without disparity).
void TrunkDetector::extendUp(const cv::Mat& disparityPx, const cv::Mat& labels,
                             Candidate& c) const {
    for (int v = c.vTop - 1; v >= 0; --v) {
        int width = 0;
        const int foreign = foreignPixels(disparityPx, labels, c, v, width);
        if (width == 0 || foreign > kMaxForeignFraction * width) break;
        c.vTop = v;
    }
}

// Grows the bottom the same way down to the ground contact (the row where
// the ground plane has the trunk's disparity), then over the root, which is
// labelled ground by its height but is part of the trunk.
void TrunkDetector::extendDown(const cv::Mat& disparityPx, const cv::Mat& labels,
                               const GroundGeometry& geometry, Candidate& c) const {
    const VDisparityLine line = geometry.line();
    auto groundRow = [&](int v) {
        const double d = c.dRef + c.dSlope * (v - c.vRef);
        return static_cast<int>(std::lround(line.slope * d + line.intercept));
    };
    for (int v = c.vBottom + 1; v < camera_.heightPx && v <= groundRow(v); ++v) {
        int width = 0;
        const int foreign = foreignPixels(disparityPx, labels, c, v, width);
        if (width == 0 || foreign > kMaxForeignFraction * width) break;
        c.vBottom = v;
    }
    const int maxRows =
        static_cast<int>(kMaxBaseExtensionM * c.meanDisparityPx / camera_.baselineM);
    const int limit = std::min(camera_.heightPx - 1, c.vBottom + maxRows);
    int base = c.vBottom;
    for (int i = 0; i < kBaseIterations; ++i) base = std::clamp(groundRow(base), c.vBottom, limit);
    c.vBottom = base;
}

// Disparity agreement with the trunk: its own depth relief (front to
// silhouette, a radius: d * w / 2f) plus fillToleranceFraction of d.
double TrunkDetector::tolerancePx(const Candidate& c, double dExpected) const {
    const double widthPx = c.rightEdge - c.leftEdge + 1.0;
    const double relief = widthPx / (2.0 * camera_.focalPx);
    return std::max(kMinFillTolerancePx, dExpected * (params_.fillToleranceFraction + relief));
}

void TrunkDetector::fill(const Candidate& c, double confidence, const cv::Mat& disparityPx,
                         cv::Mat& labels, cv::Mat& confidenceImage) const {
    const auto conf =
        static_cast<uint8_t>(std::clamp(confidence * kMaxConfidence, 0.0, kMaxConfidence));
    for (int v = c.vTop; v <= c.vBottom; ++v) {
        // Every column the edge lines cross at least half of.
        const auto [left, right] = edgesAt(c, v);
        const int u0 = static_cast<int>(std::ceil(left - 0.5));
        const int u1 = static_cast<int>(std::floor(right + 0.5));
        if (u1 < u0) continue;
        const double dExpected = c.disparityAt(v);
        const double tol = tolerancePx(c, dExpected);
        const float* d = disparityPx.ptr<float>(v);
        uint8_t* label = labels.ptr<uint8_t>(v);
        uint8_t* confRow = confidenceImage.ptr<uint8_t>(v);
        for (int u = u0; u <= u1; ++u) {
            if (atOtherDepth(d[u], dExpected, tol)) continue;
            label[u] = toByte(ClassId::kTrunk);
            confRow[u] = conf;
        }
        for (const int direction : {-1, 1}) {
            const int first = direction < 0 ? u0 - 1 : u1 + 1;
            const int last =
                lastTrunkColumnBeyond(d, label, disparityPx.cols, first, direction, dExpected, tol);
            if (last == first - direction) continue;
            const int lo = std::min(first, last), hi = std::max(first, last);
            std::fill(label + lo, label + hi + 1, toByte(ClassId::kTrunk));
            std::fill(confRow + lo, confRow + hi + 1, conf);
        }
    }
}

// Step 5, beyond an edge (direction -1: left of the strip, +1: right; first:
// the column next to it). The columns without disparity or at the trunk's
// depth up to a nearer surface, when it lies within kDepthStepBlockPx (left)
// or the disparity step plus that (right: the half-occlusion band), are the
// trunk's. Otherwise the pixels at its depth (not ground), and on the right
// also those without disparity, within kEdgeSlackPx are: the edge lines are
// fitted, and a silhouette row can lie a few columns outside them. Returns
// the last such column (first - direction: none).
int TrunkDetector::lastTrunkColumnBeyond(const float* d, const uint8_t* label, int cols, int first,
                                         int direction, double dExpected, double tol) {
    auto foreign = [&](int u) { return atOtherDepth(d[u], dExpected, tol); };
    const int reach = kDepthStepBlockPx + (direction < 0 ? 0 : kMaxOcclusionBandPx);
    const int limit = std::clamp(first + direction * reach, -1, cols);
    int u = first;
    while (u != limit && !foreign(u)) u += direction;
    const double stepPx = u == limit ? 0.0 : static_cast<double>(d[u]) - dExpected;
    const bool nearer = u != first && u != limit && stepPx > 0.0 &&
                        std::abs(u - first) <= kDepthStepBlockPx + (direction < 0 ? 0.0 : stepPx);
    if (nearer) return u - direction;
    // On the right, when what lies behind shows within a block, also without
    // disparity: the trunk's own columns whose window straddled the step to
    // it (not sky or bark without texture). On the left those are the
    // background's half-occlusion band.
    const bool stepLoss = direction > 0 && u != limit && u - first <= kDepthStepBlockPx;
    const int slackEnd = std::clamp(first + direction * kEdgeSlackPx, -1, cols);
    int last = first - direction;
    for (int k = first; k != slackEnd && (d[k] > 0.0f || stepLoss) && !foreign(k) &&
                        label[k] != toByte(ClassId::kGround);
         k += direction)
        last = k;
    return last;
}

TrunkObject TrunkDetector::toObject(const Candidate& c, const GroundGeometry& geometry) const {
    const double f = camera_.focalPx;
    const double fb = f * camera_.baselineM;
    TrunkObject t;
    const double atBottom = c.slope * (c.vBottom - c.vRef);
    // The columns it covers in the image: a carried trunk's predicted edges
    // may lie beyond the image side, like an open side's.
    const int lastColumn = camera_.widthPx - 1;
    t.uMinPx = c.openLeft
                   ? 0
                   : std::clamp(static_cast<int>(std::lround(c.outerColumn(true))), 0, lastColumn);
    t.uMaxPx = c.openRight ? lastColumn
                           : std::clamp(static_cast<int>(std::lround(c.outerColumn(false))),
                                        t.uMinPx, lastColumn);
    t.vTopPx = c.vTop;
    t.vBottomPx = c.vBottom;
    t.tiltDeg = degrees(std::atan(c.slope));
    t.depthM = fb / c.meanDisparityPx;
    // Huertas et al.: diameter = edge-to-edge width at the axis's depth; the
    // silhouette lies about one radius behind the visible front surface.
    const double widthPx = (c.rightEdge - c.leftEdge + 1.0) * std::cos(std::atan(c.slope));
    t.diameterM = widthPx * t.depthM / std::max(1.0, f - 0.5 * widthPx);
    // Axis at ground level: the base row, the disparity fit extrapolated there.
    const double dBase = std::max(minDisparityPx_, c.dRef + c.dSlope * (c.vBottom - c.vRef));
    const double uBase = 0.5 * (c.leftEdge + c.rightEdge) + atBottom;
    const double xFront = geometry.forwardM(c.vBottom, dBase);
    const double yFront = geometry.lateralM(uBase, dBase);
    const double frontRange = std::hypot(xFront, yFront);
    t.rangeM = frontRange + 0.5 * t.diameterM;
    const double scale = frontRange > 0.0 ? t.rangeM / frontRange : 1.0;
    t.xM = xFront * scale;
    t.yM = yFront * scale;
    t.bearingDeg = degrees(std::atan2(t.yM, t.xM));
    const int rows = std::max(1, c.vBottom - c.vTop + 1);
    const double dSigma = std::max(kMinMeanDisparitySigmaPx, c.dSigmaPx / std::sqrt(rows));
    t.rangeSigmaM = t.depthM * t.depthM / fb * dSigma;
    const double heightScore = std::min(1.0, c.visibleHeightM / (2.0 * params_.minHeightM));
    const double edgeScore = std::min(1.0, c.edgeStrength / kStrongEdgeStep);
    const double area = std::max(1.0, widthPx * rows);
    const double densityScore = std::min(1.0, c.pixelCount / area);
    t.confidence = c.confidenceScale * (kHeightWeight * heightScore + kEdgeWeight * edgeScore +
                                        kDensityWeight * densityScore);
    return t;
}

namespace {

constexpr int kMinTrunkPixels = 20;  // floor of the column count, against noise at small d

void countObstacleColumns(const cv::Mat& disparityPx, const cv::Mat& labels, cv::Mat& udisp) {
    std::fill(udisp.ptr<int>(0), udisp.ptr<int>(0) + udisp.total(),
              0);  // continuous: allocateHistograms
    for (int v = 0; v < disparityPx.rows; ++v) {
        const float* d = disparityPx.ptr<float>(v);
        const uint8_t* label = labels.ptr<uint8_t>(v);
        for (int u = 0; u < disparityPx.cols; ++u) {
            if (label[u] != toByte(ClassId::kObstacle)) continue;
            const int bin = disparityBin(d[u], udisp.rows);
            if (bin > 0) ++udisp.ptr<int>(bin)[u];
        }
    }
}

}  // namespace

void labelTrunks(const cv::Mat& disparityPx, double baselineM, const TrunkParams& params,
                 cv::Mat& obstacleUdisp, cv::Mat& labels) {
    countObstacleColumns(disparityPx, labels, obstacleUdisp);
    const int maxBin = obstacleUdisp.rows - 1;
    const double rowsPerBin = params.minHeightM / baselineM;  // threshold rows per px of disparity
    for (int v = 0; v < disparityPx.rows; ++v) {
        const float* d = disparityPx.ptr<float>(v);
        uint8_t* label = labels.ptr<uint8_t>(v);
        for (int u = 0; u < disparityPx.cols; ++u) {
            if (label[u] != toByte(ClassId::kObstacle)) continue;
            const int bin = disparityBin(d[u], obstacleUdisp.rows);
            if (bin == 0) continue;
            int count = obstacleUdisp.ptr<int>(bin)[u];
            if (bin > 1) count += obstacleUdisp.ptr<int>(bin - 1)[u];
            if (bin < maxBin) count += obstacleUdisp.ptr<int>(bin + 1)[u];
            if (count >= kMinTrunkPixels && count >= rowsPerBin * bin)
                label[u] = toByte(ClassId::kTrunk);
        }
    }
}

}  // namespace canopy::algo
