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
//     left band's line, u - d within 8 px, where matching stops: a trunk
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
// Threading: one thread at a time per instance (the perception thread).
// Frame path: create() sizes every buffer; detect() does not allocate.
#pragma once

#include <algorithm>
#include <array>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/algo/connected_components.h"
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
    // for the camera's image.
    static Result<TrunkDetector> create(const TrunkParams& params, const CameraModel& camera);
    // The checks of create(), without allocating.
    static Status validate(const TrunkParams& params, const CameraModel& camera);

    // An empty detector (finds nothing); assign a create()d one.
    TrunkDetector() = default;

    // leftGray: CV_8UC1 rectified left image (edge positions). disparityPx:
    // CV_32FC1 (<= 0 invalid). labels/confidence: CV_8UC1 from labelPixels,
    // trunk pixels relabelled in place. All of the camera's size.
    void detect(const cv::Mat& leftGray, const cv::Mat& disparityPx, const GroundGeometry& geometry,
                cv::Mat& labels, cv::Mat& confidence, TrunkOutput& out);

    // A trunk found in one frame, before it becomes a TrunkObject: its axis
    // u = centre + slope * (v - vRef), its edge lines (first and last trunk
    // column) through leftEdge/rightEdge at vRef, spreading from the axis
    // with the width (step 4), and its disparity d = dRef + dSlope * (v - vRef).
    struct Candidate {
        double vRef = 0.0;
        double slope = 0.0;  // columns per row (tan of the image tilt)
        double leftEdge = 0.0;
        double rightEdge = 0.0;
        double dRef = 0.0;
        double dSlope = 0.0;
        double dSigmaPx = 0.0;  // residual of the disparity fit
        double meanDisparityPx = 0.0;
        int vTop = 0;
        int vBottom = 0;
        int pixelCount = 0;
        double edgeStrength = 0.0;  // mean |intensity step| along both edges, grey levels
        double visibleHeightM = 0.0;
        double regionWidthPx = 0.0;    // the grown region's width from its second moments
        double confidenceScale = 1.0;  // < 1: carried by tracking, not found this frame
        bool carried = false;
        // Its strip reaches the image's left/right side: the edge lies where
        // matching stops, with no silhouette seen beyond it (step 4b).
        bool openLeft = false;
        bool openRight = false;
        // Short and at the image side with another depth above it: a trunk
        // only as the continuation of a track (step 6), else dropped.
        bool needsTrack = false;

        // Relative change of the image width per row (step 4): width(v) =
        // width(vRef) * (1 + widthGrowthPerRow * (v - vRef)).
        double widthGrowthPerRow = 0.0;

        double disparityAt(double v) const { return dRef + dSlope * (v - vRef); }
        // Columns per row of one edge line: the axis's slant, minus (left)
        // or plus (right) half the width's change per row.
        double edgeSlope(bool left) const {
            const double spread = 0.5 * (rightEdge - leftEdge + 1.0) * widthGrowthPerRow;
            return left ? slope - spread : slope + spread;
        }
        // The edge line's column at row v (not clamped to the image).
        double edgeAt(bool left, double v) const {
            return (left ? leftEdge : rightEdge) + edgeSlope(left) * (v - vRef);
        }
        // The edge line's outermost column over rows vTop..vBottom.
        double outerColumn(bool left) const {
            const double top = edgeAt(left, vTop), bottom = edgeAt(left, vBottom);
            return left ? std::min(top, bottom) : std::max(top, bottom);
        }
        // widthGrowthPerRow for a reference row moved to v.
        double widthGrowthAt(double v) const {
            const double factor = 1.0 + widthGrowthPerRow * (v - vRef);
            return factor > 0.0 ? widthGrowthPerRow / factor : 0.0;
        }
    };

    // Forgets every track (a new sequence, or the camera moved away).
    void resetTracks() {
        trackCount_ = 0;
        motionKnown_ = false;
        stepPerFrameM_ = 0.0;
    }
    int trackCount() const { return trackCount_; }

  private:
    // A trunk followed across frames (step 6).
    struct Track {
        Candidate last;               // as labelled in the last frame it was found or carried
        double growthPerFrame = 1.0;  // disparity ratio between its last two frames
        int seen = 0;                 // frames the detector found it in
        int carried = 0;              // frames in a row carried by prediction since
    };
    struct RegionStats;
    struct CarrySupport;
    void markCandidates(const cv::Mat& disparityPx, const cv::Mat& labels,
                        const GroundGeometry& geometry);
    void growRegions(const cv::Mat& disparityPx, const cv::Mat& leftGray);
    void growOne(const cv::Mat& disparityPx, int seedIndex, RegionStats& stats);
    bool isTrunkShaped(const cv::Mat& disparityPx, const RegionStats& stats,
                       Candidate& candidate) const;
    bool tryCandidate(const cv::Mat& disparityPx, const cv::Mat& leftGray,
                      const RegionStats& stats);
    void splitByColumns(const cv::Mat& disparityPx, const cv::Mat& leftGray,
                        const RegionStats& region);
    void mergeSplitCandidates(const cv::Mat& disparityPx, const cv::Mat& labels);
    bool sameTrunk(const cv::Mat& disparityPx, const cv::Mat& labels, const Candidate& a,
                   const Candidate& b, Candidate& merged) const;
    bool continuesToTheTop(const cv::Mat& disparityPx, int topRow, double centreU, double widthPx,
                           double dTrunk) const;
    void fitEdges(const RegionStats& stats, const cv::Mat& leftGray, Candidate& candidate);
    void collectRowExtents(const RegionStats& stats);
    template <typename RowFilter, typename RowColumn>
    double fitSlope(const RegionStats& stats, RowFilter selected, RowColumn columnOf, double vRef,
                    double fallback) const;
    void slantByClosedEdge(const RegionStats& stats, const cv::Mat& leftGray,
                           Candidate& candidate) const;
    double stepAlong(const cv::Mat& leftGray, const Candidate& candidate, double offset,
                     double lineSlope, bool left, int slackPx, int& used) const;
    double refineEdge(const cv::Mat& leftGray, const Candidate& candidate, double edge, bool left,
                      double& meanStep) const;
    void openToImageSides(const cv::Mat& leftGray, Candidate& candidate) const;
    int foreignPixels(const cv::Mat& disparityPx, const cv::Mat& labels, const Candidate& candidate,
                      int v, int& stripWidth) const;
    void extendUp(const cv::Mat& disparityPx, const cv::Mat& labels, Candidate& candidate) const;
    void extendDown(const cv::Mat& disparityPx, const cv::Mat& labels,
                    const GroundGeometry& geometry, Candidate& candidate) const;
    double tolerancePx(const Candidate& candidate, double dExpected) const;
    static int lastTrunkColumnBeyond(const float* disparityRow, const uint8_t* labelRow, int cols,
                                     int first, int direction, double dExpected, double tol);
    void fill(const Candidate& candidate, double confidence, const cv::Mat& disparityPx,
              cv::Mat& labels, cv::Mat& confidenceImage) const;
    TrunkObject toObject(const Candidate& candidate, const GroundGeometry& geometry) const;
    void followTracks(const cv::Mat& disparityPx, int detected);
    bool carryTrack(const cv::Mat& disparityPx, const Track& track, const Candidate& predicted,
                    Candidate& carried);
    void countCarrySupport(const cv::Mat& disparityPx, const Candidate& strip, bool byColumn,
                           CarrySupport& support);
    std::pair<int, int> overhangColumns(const Candidate& strip) const;
    void stripColumns(const Candidate& candidate, int v, int& u0, int& u1) const;
    std::pair<double, double> edgesAt(const Candidate& candidate, double v) const;
    void updateTracks();
    void updateMotion();
    void dropUnconfirmed(int detected);
    bool leavesWithATrack(const Candidate& candidate) const;
    double growthOf(const Track& track) const;
    Candidate scaledAbout(const Candidate& candidate, double scale) const;
    double columnOverlap(const Candidate& a, const Candidate& b) const;
    double visibleWidthPx(const Candidate& candidate) const;
    bool whereDetectionFails(const Candidate& candidate) const;
    double depthOf(double disparityPx) const;

    TrunkParams params_;
    CameraModel camera_;
    double minDisparityPx_ = 0.0;
    double sinTilt_ = 0.0;  // this frame's camera tilt (down positive), for the width's growth
    double cosTilt_ = 1.0;
    cv::Mat open_;                  // CV_8UC1: 0 = not a candidate, 1 = open, 2 = in a region
    ComponentGrower region_;        // the region being grown: its pixel indices (w*h)
    std::vector<int> rowLeft_;      // per row: leftmost column of the region, or -1
    std::vector<int> rowRight_;     // per row: rightmost column
    std::vector<int> columnCount_;  // per column: pixels of the region being split
    // Per column of a carried strip (entry widthPx: its left edge line),
    // each row mapped onto the strip's width at vRef: pixels at the
    // predicted depth, and pixels behind it.
    std::vector<int> stripAgree_;
    std::vector<int> stripBehind_;
    std::vector<double> scratch_;        // per row values for medians
    std::vector<Candidate> candidates_;  // fixed capacity, first candidateCount_ used
    int candidateCount_ = 0;
    int firstDisparityRow_ = 0;  // this frame's first row with any disparity (BM: half a block)
    std::vector<std::pair<double, int>> order_;  // (range, candidate index), sorted per frame
    std::vector<Track> tracks_;                  // fixed capacity, first trackCount_ used
    std::vector<Track> nextTracks_;              // the next frame's, built in updateTracks()
    int trackCount_ = 0;
    std::vector<int> trackOf_;  // per candidate of this frame: the track it continues, or -1
    std::vector<int> matchOf_;  // per track: the candidate of this frame that continues it, or -1
    std::vector<double> stepScratch_;  // per track: its range decrease this frame, m
    double stepPerFrameM_ = 0.0;       // the camera's forward step per frame (step 6), m
    bool motionKnown_ = false;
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
