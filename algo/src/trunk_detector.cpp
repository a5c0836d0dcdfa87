// TrunkDetector: runs the trunk stages of algo/src/trunks/ in order (see
// trunk_detector.h for the method, and each stage's header for its step).
#include "canopy/algo/trunk_detector.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "trunks/context.h"
#include "trunks/edge_fit.h"
#include "trunks/labelling.h"
#include "trunks/merge.h"
#include "trunks/region_growing.h"
#include "trunks/shape_test.h"
#include "trunks/tracking.h"

namespace canopy::algo {

using trunks::Candidate;
using trunks::CandidateList;
using trunks::degrees;
using trunks::EdgeFitter;
using trunks::firstRowWithDisparity;
using trunks::kMaxCandidates;
using trunks::MatcherWindow;
using trunks::mergeSplitCandidates;
using trunks::RegionGrower;
using trunks::RegionStats;
using trunks::ShapeTest;
using trunks::toObject;
using trunks::TrunkContext;
using trunks::TrunkLabeller;
using trunks::TrunkTracker;

class TrunkDetector::Stages {
  public:
    Stages(const TrunkParams& params, const CameraModel& camera, const DisparityParams& matcher,
           const GroundParams& ground)
        : regions_(camera),
          shapes_(camera),
          edges_(camera, MatcherWindow::of(matcher)),
          labeller_(MatcherWindow::of(matcher)),
          tracker_(camera),
          candidates_(kMaxCandidates),
          order_(kMaxCandidates) {
        context_.params = params;
        context_.camera = camera;
        context_.window = MatcherWindow::of(matcher);
        context_.minDisparityPx = camera.focalPx * camera.baselineM / params.maxRangeM;
        context_.obstacleLimitM = ground.maxObstacleHeightM;
    }

    void detect(const cv::Mat& leftGray, const cv::Mat& disparityPx, const GroundGeometry& geometry,
                cv::Mat& labels, cv::Mat& confidence, TrunkOutput& out) {
        candidates_.clear();
        beginFrame(disparityPx, geometry);
        regions_.markCandidates(context_, disparityPx, labels, geometry);
        findCandidates(leftGray, disparityPx);
        mergeSplitCandidates(context_, disparityPx, labels, candidates_);
        tracker_.follow(context_, disparityPx, candidates_);
        labelCandidates(disparityPx, geometry, labels, confidence);
        report(geometry, out);
        tracker_.update(candidates_, order_);
    }

    TrunkTracker& tracker() { return tracker_; }
    const TrunkTracker& tracker() const { return tracker_; }

  private:
    void beginFrame(const cv::Mat& disparityPx, const GroundGeometry& geometry) {
        context_.sinTilt = std::sin(-geometry.pitchRad());
        context_.cosTilt = std::cos(-geometry.pitchRad());
        context_.firstDisparityRow = firstRowWithDisparity(disparityPx);
        context_.geometry = &geometry;
    }

    // Steps 2-4: each grown region that is trunk-shaped, else each of its
    // runs of tall columns that is, with its edges fitted.
    void findCandidates(const cv::Mat& leftGray, const cv::Mat& disparityPx) {
        regions_.forEachRegion(context_, disparityPx, [&](const RegionStats& region) {
            if (tryCandidate(leftGray, disparityPx, region)) return;
            const int runs = shapes_.tallColumnRuns(region, regions_.members(), disparityPx.cols);
            for (int k = 0; k < runs; ++k)
                tryCandidate(leftGray, disparityPx,
                             shapes_.takeRun(context_, k, regions_.members(), disparityPx));
        });
    }

    // Adds the region (its pixels first in members()) as a candidate if it
    // is trunk-shaped and its edges stand upright. False: not trunk-shaped.
    bool tryCandidate(const cv::Mat& leftGray, const cv::Mat& disparityPx,
                      const RegionStats& region) {
        if (candidates_.full()) return true;  // nothing more to try
        Candidate& c = candidates_.next();
        if (!shapes_.isTrunkShaped(context_, disparityPx, region, c)) return false;
        edges_.fitEdges(context_, region, regions_.members(), leftGray, c);
        const bool upright = std::abs(degrees(std::atan(c.slope))) <= context_.params.maxTiltDeg;
        if (upright && c.rightEdge - c.leftEdge >= 1.0) candidates_.push();
        return true;
    }

    // Step 5, and each candidate's range for the order nearest first.
    void labelCandidates(const cv::Mat& disparityPx, const GroundGeometry& geometry,
                         cv::Mat& labels, cv::Mat& confidence) {
        for (int i = 0; i < candidates_.count(); ++i) {
            Candidate& c = candidates_[i];
            labeller_.extendUp(context_, disparityPx, labels, c);
            labeller_.extendDown(context_, disparityPx, labels, geometry, c);
            const TrunkObject object = toObject(context_, c, geometry);
            labeller_.fill(context_, c, object.confidence, disparityPx, labels, confidence);
            order_[static_cast<size_t>(i)] = {object.rangeM, i};
        }
        std::sort(order_.begin(), order_.begin() + candidates_.count());
    }

    // The nearest kMaxTrunks as trunk objects.
    void report(const GroundGeometry& geometry, TrunkOutput& out) const {
        out.count = std::min(candidates_.count(), kMaxTrunks);
        for (int k = 0; k < out.count; ++k) {
            const Candidate& c = candidates_[order_[static_cast<size_t>(k)].second];
            out.trunks[static_cast<size_t>(k)] = toObject(context_, c, geometry);
        }
    }

    TrunkContext context_;
    RegionGrower regions_;
    ShapeTest shapes_;
    EdgeFitter edges_;
    TrunkLabeller labeller_;
    TrunkTracker tracker_;
    CandidateList candidates_;
    std::vector<std::pair<double, int>> order_;  // (range, candidate index), sorted per frame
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

Result<TrunkDetector> TrunkDetector::create(const TrunkParams& params, const CameraModel& camera,
                                            const DisparityParams& matcher,
                                            const GroundParams& ground) {
    if (Status valid = validate(params, camera); !valid) return valid.error();
    TrunkDetector sut;
    sut.stages_ = std::make_unique<Stages>(params, camera, matcher, ground);
    return sut;
}

TrunkDetector::TrunkDetector() = default;
TrunkDetector::~TrunkDetector() = default;
TrunkDetector::TrunkDetector(TrunkDetector&&) noexcept = default;
TrunkDetector& TrunkDetector::operator=(TrunkDetector&&) noexcept = default;

void TrunkDetector::detect(const cv::Mat& leftGray, const cv::Mat& disparityPx,
                           const GroundGeometry& geometry, cv::Mat& labels, cv::Mat& confidence,
                           TrunkOutput& out) {
    out.count = 0;
    if (stages_) stages_->detect(leftGray, disparityPx, geometry, labels, confidence, out);
}

void TrunkDetector::resetTracks() {
    if (stages_) stages_->tracker().reset();
}

int TrunkDetector::trackCount() const {
    return stages_ ? stages_->tracker().trackCount() : 0;
}

}  // namespace canopy::algo
