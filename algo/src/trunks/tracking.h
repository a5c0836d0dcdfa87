// Trunk detector, step 6 (trunk_detector.h): trunks followed across frames.
// Each trunk found becomes a track; a track the detector misses (or finds
// only in part) where detection is known to fail, cut by the image side or
// close, is carried by prediction (the whole trunk scaled about the
// principal point with the camera's forward step) while the disparity in
// its predicted strip bears it out.
// Frame path: the constructor sizes the buffers; nothing else allocates.
#pragma once

#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "trunks/context.h"

namespace canopy::algo::trunks {

class TrunkTracker {
  public:
    TrunkTracker() = default;
    explicit TrunkTracker(const CameraModel& camera);

    // Matches this frame's candidates to the tracks, updates the camera's
    // step from the matches, then replaces a partial match by its track's
    // prediction, appends a carried candidate for each track missed where
    // detection fails, and drops the detections that are parts of a
    // carried trunk (or need a track and continue none).
    void follow(const TrunkContext& context, const cv::Mat& disparityPx, CandidateList& candidates);
    // This frame's trunks (order: (range, candidate index), nearest first,
    // after labelling) become the tracks.
    void update(const CandidateList& candidates, const std::vector<std::pair<double, int>>& order);

    // Forgets every track (a new sequence, or the camera moved away).
    void reset() {
        trackCount_ = 0;
        motionKnown_ = false;
        stepPerFrameM_ = 0.0;
    }
    int trackCount() const { return trackCount_; }

  private:
    struct Track {
        Candidate last;               // as labelled in the last frame it was found or carried
        double growthPerFrame = 1.0;  // disparity ratio between its last two frames
        int seen = 0;                 // frames the detector found it in
        int carried = 0;              // frames in a row carried by prediction since
    };
    struct CarrySupport;  // a predicted strip's pixels at, and behind, the trunk's depth

    bool carryTrack(const TrunkContext& context, const cv::Mat& disparityPx, const Track& track,
                    const Candidate& predicted, Candidate& carried);
    void countCarrySupport(const TrunkContext& context, const cv::Mat& disparityPx,
                           const Candidate& strip, bool byColumn, CarrySupport& support);
    std::pair<int, int> overhangColumns(const Candidate& strip) const;
    void updateMotion(const TrunkContext& context, const CandidateList& candidates);
    void dropUnconfirmed(const TrunkContext& context, int detected, CandidateList& candidates);
    bool leavesWithATrack(const TrunkContext& context, const Candidate& c) const;
    double growthOf(const TrunkContext& context, const Track& track) const;
    Candidate predict(const TrunkContext& context, const Track& track) const;

    int widthPx_ = 0;
    std::vector<Track> tracks_;      // fixed capacity, first trackCount_ used
    std::vector<Track> nextTracks_;  // the next frame's, built in update()
    int trackCount_ = 0;
    std::vector<int> trackOf_;  // per candidate of this frame: the track it continues, or -1
    std::vector<int> matchOf_;  // per track: the candidate of this frame that continues it, or -1
    std::vector<double> stepScratch_;  // per track: its range decrease this frame, m
    double stepPerFrameM_ = 0.0;       // the camera's forward step per frame, m
    bool motionKnown_ = false;
    // Per column of a carried strip (entry widthPx: its left edge line),
    // each row mapped onto the strip's width at vRef: pixels at the
    // predicted depth, and pixels behind it.
    std::vector<int> stripAgree_;
    std::vector<int> stripBehind_;
};

}  // namespace canopy::algo::trunks
