// Tree-trunk detection (thesis chapter 5, extended): upright structures
// outside the ground become trunk objects with range, bearing, diameter
// (Huertas et al. 2005: the distance between the trunk's two edges at its
// range) and tilt, and their image region is labelled trunk (2) densely.
//
// Method, per frame:
//  1. Candidates: pixels not labelled ground, with a valid disparity of at
//     least f*B/maxRangeM, standing above the fitted ground plane.
//  2. Region growing over the candidates: 4-neighbours join when their
//     disparities differ by at most max(kMinJoinStepPx, joinStepFraction*d),
//     i.e. surfaces that are continuous in depth (the U-disparity cue of the
//     thesis, without its column binning, so slanted trunks stay whole),
//     and stay within 25 % of the region's mean disparity so far (no chain
//     over an occlusion edge's disparity ramp to a trunk behind).
//     Growth bridges gaps of non-candidates up to 0.1 m wide at the pixel's
//     depth and, closer than 3.5 m, gaps of missing disparity up to 0.3 m:
//     close, low-texture bark has disparity only at its silhouettes and in
//     streaks.
//  3. A region is a trunk when it is tall (visible extent along its axis >=
//     minHeightM, or it leaves the image at the top, i.e. reaches the
//     frame's first row with disparity, or >= 0.4 * minHeightM when its top
//     is cut off by the image's left/right side: a close trunk leaning out
//     of the image, or >= 0.6 * minHeightM when its top ends instead on the
//     left band's line, u - d within half a block plus 3 px, where matching stops: a trunk
//     whose upper part runs into the band, seen whole in the left image;
//     more than at the side, because the band also cuts a bush or a rock
//     into a narrow upright strip), elongated (or, tall but thick and close, it goes on up
//     to the image top through rows without disparity), of a plausible
//     width in metres and leans at most maxTiltDeg from vertical (principal
//     axis of the region's second moments). A region that is not is split
//     into its runs of columns where it is at least half as tall as its
//     tallest column, each tried alone: trunks at one depth joined by a log,
//     roots or a bush between them.
//  3b. Candidates at the same depth that overlap, or whose gap (at most
//     0.3 m) shows no other surface, merge: a thick trunk whose bark matched
//     only in patches.
//  4. Its two edges are straight lines about the axis, placed at the
//     region's per-row median left/right extent over the rows of typical
//     width (when most rows are under half the region's width, they hold
//     one silhouette only, and the rows spanning the region set the width).
//     They are not parallel: a cylinder's image width is proportional to
//     its disparity (w = D * d / B), and for an upright trunk d is
//     proportional to g(v) = f*cos(tilt) - (v - cy)*sin(tilt) (forward
//     distance x = B*g/d), so a camera tilted down by 15 deg sees a trunk at
//     3 m about 20 % wider at the image top than at its base; one leaning
//     towards the camera widens faster. Each edge spreads from the axis by
//     half the width's change per row, which follows the region's disparity
//     fit (d'/d) within what a lean of up to maxTiltDeg towards or away
//     from the camera adds to an upright trunk's (tan(lean) / f per row).
//     They are then moved to the strongest
//     intensity step nearby (Sobel-like horizontal difference summed along
//     the line: stereo block matching fattens the region by half a block).
//  4b. Where matching stops: a left-image column u < d shows a point the
//     right image does not hold, so a trunk at disparity d has no
//     disparity in its columns left of about d (plus half a block), nor in
//     the last half block on the right. An edge at that limit without an
//     intensity step of a silhouette there (clearly above the bark's own
//     texture) moves to the strongest such step beyond it; without one the
//     trunk is cut by the image side, and its strip reaches the side.
//     Then the open side's extent per row is where matching stopped, and
//     close bark may match in some rows only at the silhouette: the row
//     centres tilt. The axis keeps that slant (the open side is unknown),
//     but the closed edge line gets its own, fitted to the region's extent
//     on that side in every row (the silhouette), through the width's
//     change per row, which only that edge shows.
//  5. Labelling: every pixel between the edges, from the region's top (grown
//     upwards through invalid disparity) down to where the trunk meets the
//     ground plane, whose disparity is invalid or agrees with the trunk's
//     (linear in the row) becomes trunk. So do, in each row, the columns
//     beyond an edge, without disparity or at the trunk's depth, up to a
//     nearer surface: on the left within a block (a window straddling the
//     depth step matches neither surface), on the right within the
//     disparity step plus a block (the half-occlusion band: the nearer
//     surface hides that part of the trunk from the right camera).
//     Otherwise, the pixels at the trunk's depth (not ground) within half
//     a block of an edge: the edge lines are a fit, and a silhouette row
//     (a bulge, a curve, a matching shift) can lie a few columns out. On
//     the right, also those without disparity: the trunk's own columns
//     whose window straddled the step to what lies behind (on the left,
//     such columns are the background's half-occlusion band).
//  6. Tracking across frames. Driving up to a trunk, the detector loses it
//     in the last metres: cut by the image side, or so close that its bark
//     has disparity at one silhouette only. A static point seen from a
//     camera moving along its optical axis keeps (u - cx) / d and
//     (v - cy) / d, so the whole trunk (edges, rows, disparity) scales
//     about the principal point by s = d_now / d_before. Each trunk found
//     becomes a track. The camera's forward step per frame is the median
//     decrease of range over the tracks found in their last frame and again
//     in this one (at least 3 of them), smoothed over frames: a static trunk
//     at range z is predicted at z - step, s = z / (z - step); before 3
//     tracks have shown a step, a track's own last growth per frame is s.
//     A track the detector misses this frame, found in at least
//     kMinSeenToCarry frames, is predicted so, and is carried when the
//     predicted strip holds enough
//     disparity at the predicted depth (whose median ratio to the
//     prediction corrects s) and little behind it (nearer points are
//     occluders, which hide a trunk; farther ones seen through the strip
//     say it is not there). A strip whose side overhangs what lies
//     behind (the prediction drifted wider, or sideways, than the trunk) is
//     first trimmed back to where the trunk's depth dominates its columns.
//     It is carried
//     only where the detector is known to fail: cut by the image side or
//     nearer than kInvalidBridgeRangeM; at most trunk.max_carried_frames in
//     a row, its confidence decaying each frame. A detection that continues
//     a track but is under 0.9 of its predicted width (one silhouette
//     matched, or a thick trunk's bark in patches) is replaced by the
//     prediction the same way, at any range; a detection that continues no
//     track but lies within a carried trunk's columns at its depth is a
//     part of it and is dropped. A carried trunk is labelled and reported
//     like a found one. A region whose top touches the image side passes
//     the height test with less than minHeightM (a close trunk leaning out
//     of the image); when the rows above it show another depth it may also
//     be a rock or bush going on beyond the side, and it is kept only if it
//     continues a track, or a track at its depth is leaving the image at
//     that side.
//
// Code: each step is a stage of its own under algo/src/trunks/ (region_growing:
// 1-2, shape_test: 3 with verification: 3c (the top above the obstacle
// limit), merge: 3b, edge_fit: 4-4b, labelling: 5, tracking: 6);
// TrunkDetector::detect() runs them in order.
//
// Threading: one thread at a time per instance (the perception thread).
// Frame path: create() sizes every buffer; detect() does not allocate.
#pragma once

#include <array>
#include <memory>

#include <opencv2/core.hpp>

#include "canopy/algo/ground_geometry.h"
#include "canopy/algo/pipeline.h"
#include "canopy/common/result.h"

namespace canopy::algo {

struct TrunkOutput {
    int count = 0;
    std::array<TrunkObject, kMaxTrunks> trunks{};  // first `count` used, nearest first
};

class TrunkDetector {
  public:
    // Validates params (errors name the trunk.* key) and sizes the buffers
    // for the camera's image; the margins that block matching leaves at
    // depth steps and image sides follow the matcher's window (matcher);
    // a trunk's top stands above ground.maxObstacleHeightM.
    static Result<TrunkDetector> create(const TrunkParams& params, const CameraModel& camera,
                                        const DisparityParams& matcher, const GroundParams& ground);
    // The checks of create(), without allocating.
    static Status validate(const TrunkParams& params, const CameraModel& camera);

    // An empty detector (finds nothing); assign a create()d one.
    TrunkDetector();
    ~TrunkDetector();
    TrunkDetector(TrunkDetector&&) noexcept;
    TrunkDetector& operator=(TrunkDetector&&) noexcept;

    // leftGray: CV_8UC1 rectified left image (edge positions). disparityPx:
    // CV_32FC1 (<= 0 invalid). labels/confidence: CV_8UC1 from labelPixels,
    // trunk pixels relabelled in place. All of the camera's size.
    void detect(const cv::Mat& leftGray, const cv::Mat& disparityPx, const GroundGeometry& geometry,
                cv::Mat& labels, cv::Mat& confidence, TrunkOutput& out);

    // Forgets every track (a new sequence, or the camera moved away).
    void resetTracks();
    int trackCount() const;

  private:
    class Stages;  // the steps' stages (algo/src/trunks/), sized by create()
    std::unique_ptr<Stages> stages_;
};

// The thesis's column test, kept as the baseline TrunkDetector is measured
// against (the pipeline does not call it): relabels obstacle pixels as trunk
// where the column's obstacle pixels at bins d-1..d+1 number at least
// minHeightM * d / B (a vertical surface at disparity d spans heightM * d / B
// rows). obstacleUdisp: numDisparities x cols CV_32SC1 scratch
// (allocateHistograms' udisp shape), refilled here.
void labelTrunks(const cv::Mat& disparityPx, double baselineM, const TrunkParams& params,
                 cv::Mat& obstacleUdisp, cv::Mat& labels);

}  // namespace canopy::algo
