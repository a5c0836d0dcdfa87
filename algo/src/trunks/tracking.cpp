// Trunk detector, step 6: tracking across frames (see tracking.h and
// trunk_detector.h for the method).
#include "trunks/tracking.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace canopy::algo::trunks {

namespace {

constexpr int kMaxTracks = kMaxTrunks;
constexpr int kMinSeenToCarry = 2;            // a track is carried once the detector found it twice
constexpr double kMaxTrackDepthRatio = 1.25;  // one trunk: disparities within this ratio
constexpr double kMinTrackRatio = 1.0 / kMaxTrackDepthRatio;
constexpr int kRatioBins = 90;  // median ratio to the prediction, 0.5 % bins
constexpr double kRatioBinsPerUnit = kRatioBins / (kMaxTrackDepthRatio - kMinTrackRatio);
constexpr double kMinTrackOverlap = 0.3;  // of the narrower column span
// Carried: at least this share of the predicted strip's valid pixels that
// are not nearer (an occluder hides a trunk; a farther point seen through
// the strip says it is not there) lies at the predicted depth (within
// kMaxTrackDepthRatio).
constexpr double kCarrySupportFraction = 0.6;
constexpr double kCarriedConfidenceDecay = 0.8;  // per carried frame
constexpr double kMinVisibleColumns = 2.0;       // a carried strip still this wide in the image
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

bool sameDepth(double disparityA, double disparityB) {
    const double ratio = disparityA / disparityB;
    return ratio <= kMaxTrackDepthRatio && ratio * kMaxTrackDepthRatio >= 1.0;
}

// The candidate as seen after the camera moved along its optical axis so
// that disparities grew by `scale`: every point's offset from the principal
// point scales with it (slant and disparity slope per row stay).
Candidate scaledAbout(const CameraModel& camera, const Candidate& c, double scale) {
    const double cx = camera.cxPx, cy = camera.cyPx;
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
    const int lastRow = camera.heightPx - 1;
    p.vTop = std::clamp(static_cast<int>(std::lround(row(c.vTop))), 0, lastRow);
    p.vBottom = std::clamp(static_cast<int>(std::lround(row(c.vBottom))), p.vTop, lastRow);
    return p;
}

// Shared columns of a and b at their common middle row, over the narrower
// one's width inside the image (0 when they share no row).
double columnOverlap(const TrunkContext& context, const Candidate& a, const Candidate& b) {
    const int top = std::max(a.vTop, b.vTop), bottom = std::min(a.vBottom, b.vBottom);
    if (bottom < top) return 0.0;
    const double vm = 0.5 * (top + bottom);
    const auto [lowA, highA] = context.edgesAt(a, vm);
    const auto [lowB, highB] = context.edgesAt(b, vm);
    const double narrower = std::min(highA - lowA, highB - lowB) + 1.0;
    if (narrower <= 0.0) return 0.0;
    const double shared = std::min(highA, highB) - std::max(lowA, lowB) + 1.0;
    return std::max(0.0, shared) / narrower;
}

// Columns of the candidate inside the image at its middle row.
double visibleWidthPx(const TrunkContext& context, const Candidate& c) {
    const auto [left, right] = context.edgesAt(c, 0.5 * (c.vTop + c.vBottom));
    return right - left + 1.0;
}

bool atRightSide(const TrunkContext& context, const Candidate& c) {
    return c.openRight ||
           c.outerColumn(false) >= context.camera.widthPx - 1 - context.window.sideMarginCols;
}

bool atLeftSide(const TrunkContext& context, const Candidate& c) {
    return c.openLeft || c.outerColumn(true) <= context.window.sideMarginCols;
}

// Cut by the image's left or right side, or nearer than
// kInvalidBridgeRangeM: where the detector loses trunks it saw before.
bool whereDetectionFails(const TrunkContext& context, const Candidate& c) {
    const double depthM = context.depthOf(c.meanDisparityPx);
    if (depthM <= kInvalidBridgeRangeM || c.openLeft || c.openRight) return true;
    return c.outerColumn(true) <= context.window.sideMarginCols ||
           c.outerColumn(false) >= context.camera.widthPx - 1 - context.window.sideMarginCols;
}

}  // namespace

struct TrunkTracker::CarrySupport {
    int agree = 0;   // valid pixels at the predicted depth (within kMaxTrackDepthRatio)
    int behind = 0;  // valid pixels farther than that
    std::array<int, kRatioBins> histogram{};  // of the agreeing pixels' ratio to the prediction
};

TrunkTracker::TrunkTracker(const CameraModel& camera)
    : widthPx_(camera.widthPx),
      tracks_(kMaxTracks),
      nextTracks_(kMaxTracks),
      trackOf_(kMaxCandidates, -1),
      matchOf_(kMaxTracks, -1),
      stepScratch_(kMaxTracks, 0.0),
      stripAgree_(2 * static_cast<size_t>(camera.widthPx)),
      stripBehind_(2 * static_cast<size_t>(camera.widthPx)) {}

Candidate TrunkTracker::predict(const TrunkContext& context, const Track& track) const {
    return scaledAbout(context.camera, track.last, growthOf(context, track));
}

void TrunkTracker::follow(const TrunkContext& context, const cv::Mat& disparityPx,
                          CandidateList& candidates) {
    const int detected = candidates.count();
    std::fill(trackOf_.begin(), trackOf_.end(), -1);
    // Each track's detection, predicted with the motion so far: the
    // predicted trunk and a candidate at its depth share columns.
    for (int t = 0; t < trackCount_; ++t) {
        const Candidate predicted = predict(context, tracks_[static_cast<size_t>(t)]);
        int best = -1;
        double bestOverlap = kMinTrackOverlap;
        for (int i = 0; i < detected; ++i) {
            const Candidate& c = candidates[i];
            if (trackOf_[static_cast<size_t>(i)] >= 0 ||
                !sameDepth(c.meanDisparityPx, predicted.meanDisparityPx))
                continue;
            const double overlap = columnOverlap(context, predicted, c);
            if (overlap >= bestOverlap) {
                bestOverlap = overlap;
                best = i;
            }
        }
        matchOf_[static_cast<size_t>(t)] = best;
        if (best >= 0) trackOf_[static_cast<size_t>(best)] = t;
    }
    updateMotion(context, candidates);
    // Then, with this frame's motion, the tracks the detection missed or
    // found only in part.
    const int maxCarried = context.params.maxCarriedFrames;
    for (int t = 0; t < trackCount_; ++t) {
        const Track& track = tracks_[static_cast<size_t>(t)];
        const Candidate predicted = predict(context, track);
        const int best = matchOf_[static_cast<size_t>(t)];
        if (best >= 0) {
            // Narrower than the trunk it continues: only a part was found
            // (one silhouette matched, or patches of a thick trunk's bark).
            // The prediction replaces it when the data bear that out.
            Candidate& found = candidates[best];
            Candidate carried;
            if (track.seen >= kMinSeenToCarry && track.carried < maxCarried &&
                visibleWidthPx(context, found) <
                    kPartialWidthFraction * visibleWidthPx(context, predicted) &&
                carryTrack(context, disparityPx, track, predicted, carried))
                found = carried;
            continue;
        }
        if (track.seen < kMinSeenToCarry || track.carried >= maxCarried || candidates.full())
            continue;
        Candidate carried;
        if (!whereDetectionFails(context, predicted) ||
            !carryTrack(context, disparityPx, track, predicted, carried))
            continue;
        bool covered = false;  // two tracks that the detector now sees as one trunk
        for (int i = 0; i < detected && !covered; ++i) {
            const Candidate& c = candidates[i];
            covered = sameDepth(c.meanDisparityPx, carried.meanDisparityPx) &&
                      columnOverlap(context, carried, c) >= kMinTrackOverlap;
        }
        if (covered) continue;
        trackOf_[static_cast<size_t>(candidates.count())] = t;
        candidates.push(carried);
    }
    dropUnconfirmed(context, detected, candidates);
}

// Whether a track's prediction at the candidate's depth reaches the same
// image side as the candidate: a trunk seen before that is leaving the
// image there (its prediction may have drifted off the part still seen).
bool TrunkTracker::leavesWithATrack(const TrunkContext& context, const Candidate& c) const {
    for (int t = 0; t < trackCount_; ++t) {
        const Candidate predicted = predict(context, tracks_[static_cast<size_t>(t)]);
        if (!sameDepth(c.meanDisparityPx, predicted.meanDisparityPx)) continue;
        if ((atRightSide(context, c) && atRightSide(context, predicted)) ||
            (atLeftSide(context, c) && atLeftSide(context, predicted)))
            return true;
    }
    return false;
}

// A detection that continues no track but lies at the depth and within the
// columns of a carried trunk is a part of it (a silhouette, a streak of
// bark), not a second trunk: it is dropped. So is one that needs a track
// and continues none, unless a track is leaving the image beside it.
void TrunkTracker::dropUnconfirmed(const TrunkContext& context, int detected,
                                   CandidateList& candidates) {
    constexpr int kDropped = -2;
    for (int i = 0; i < detected; ++i) {
        const Candidate& part = candidates[i];
        if (trackOf_[static_cast<size_t>(i)] >= 0) continue;
        if (part.needsTrack) {
            if (!leavesWithATrack(context, part)) trackOf_[static_cast<size_t>(i)] = kDropped;
            continue;
        }
        for (int j = 0; j < candidates.count(); ++j) {
            const Candidate& whole = candidates[j];
            if (j == i || !whole.carried ||
                !sameDepth(part.meanDisparityPx, whole.meanDisparityPx) ||
                columnOverlap(context, part, whole) < kPartOverlap)
                continue;
            trackOf_[static_cast<size_t>(i)] = kDropped;
            break;
        }
    }
    int kept = 0;
    for (int i = 0; i < candidates.count(); ++i) {
        if (trackOf_[static_cast<size_t>(i)] == kDropped) continue;
        candidates[kept] = candidates[i];
        trackOf_[static_cast<size_t>(kept)] = trackOf_[static_cast<size_t>(i)];
        ++kept;
    }
    candidates.truncate(kept);
}

// The camera's forward step this frame: each track found in its last frame
// and again now gives the decrease of its range; their median, smoothed
// over frames. With fewer such tracks the step so far stays.
void TrunkTracker::updateMotion(const TrunkContext& context, const CandidateList& candidates) {
    int count = 0;
    for (int t = 0; t < trackCount_; ++t) {
        const Track& track = tracks_[static_cast<size_t>(t)];
        const int found = matchOf_[static_cast<size_t>(t)];
        if (found < 0 || track.last.carried) continue;
        stepScratch_[static_cast<size_t>(count++)] =
            context.depthOf(track.last.meanDisparityPx) -
            context.depthOf(candidates[found].meanDisparityPx);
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
double TrunkTracker::growthOf(const TrunkContext& context, const Track& track) const {
    if (!motionKnown_) return track.growthPerFrame;
    const double range = context.depthOf(track.last.meanDisparityPx);
    const double next = range - stepPerFrameM_;
    if (!(next > range / kMaxTrackDepthRatio)) return kMaxTrackDepthRatio;
    return std::max(kMinTrackRatio, range / next);
}

// Counts the strip's support for a carried trunk. byColumn: also per
// column into stripAgree_/stripBehind_, each row's strip mapped onto its
// width at vRef (entry widthPx + k: k columns right of the left edge line
// there), so that a trim follows the edge lines' spread.
void TrunkTracker::countCarrySupport(const TrunkContext& context, const cv::Mat& disparityPx,
                                     const Candidate& strip, bool byColumn, CarrySupport& support) {
    const int width = widthPx_;
    if (byColumn) {
        std::fill(stripAgree_.begin(), stripAgree_.end(), 0);
        std::fill(stripBehind_.begin(), stripBehind_.end(), 0);
    }
    const double refWidth = strip.rightEdge - strip.leftEdge + 1.0;
    for (int v = strip.vTop; v <= strip.vBottom; ++v) {
        int u0 = 0, u1 = 0;
        context.stripColumns(strip, v, u0, u1);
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
std::pair<int, int> TrunkTracker::overhangColumns(const Candidate& strip) const {
    const int width = widthPx_;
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
bool TrunkTracker::carryTrack(const TrunkContext& context, const cv::Mat& disparityPx,
                              const Track& track, const Candidate& predicted, Candidate& carried) {
    CarrySupport whole;
    countCarrySupport(context, disparityPx, predicted, true, whole);
    const auto [trimLeft, trimRight] = overhangColumns(predicted);
    const double widthPx = predicted.rightEdge - predicted.leftEdge + 1.0;
    if (trimLeft + trimRight > widthPx - kMinVisibleColumns) return false;
    Candidate strip = predicted;
    strip.leftEdge += trimLeft;
    strip.rightEdge -= trimRight;
    CarrySupport support;
    if (trimLeft + trimRight > 0) {
        countCarrySupport(context, disparityPx, strip, false, support);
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
        context.tolerancePx(predicted, predicted.meanDisparityPx) / predicted.meanDisparityPx;
    const double correction = std::abs(ratio - 1.0) <= relief ? 1.0 : ratio;
    // The trim, moved back into the last frame's columns (the prediction
    // scales them by the growth).
    const double growth = growthOf(context, track);
    Candidate last = track.last;
    last.leftEdge += trimLeft / growth;
    last.rightEdge -= trimRight / growth;
    carried = scaledAbout(context.camera, last, growth * correction);
    if (visibleWidthPx(context, carried) < kMinVisibleColumns) return false;
    carried.carried = true;
    carried.confidenceScale = track.last.confidenceScale * kCarriedConfidenceDecay;
    carried.pixelCount = agree;
    return true;
}

// A continued track keeps its count and its growth per frame (geometric
// mean of the last two ratios), a new one starts; a track neither found
// nor carried ends.
void TrunkTracker::update(const CandidateList& candidates,
                          const std::vector<std::pair<double, int>>& order) {
    int count = 0;
    for (int k = 0; k < candidates.count() && count < kMaxTracks; ++k) {
        const int i = order[static_cast<size_t>(k)].second;
        const Candidate& c = candidates[i];
        Track& next = nextTracks_[static_cast<size_t>(count++)];
        next = Track{};
        next.last = c;
        next.seen = c.carried ? 0 : 1;
        const int t = trackOf_[static_cast<size_t>(i)];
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

}  // namespace canopy::algo::trunks
