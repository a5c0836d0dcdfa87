// Pipeline: rectify -> disparity -> U/V-disparity -> ground -> labels -> trunks -> water ->
// fill -> map -> obstacles (the stage table, canopy/common/stages.h)
// (see pipeline.h for the contract and README.md for the method).
#include "canopy/algo/pipeline.h"

#include <opencv2/imgproc.hpp>

#include "canopy/algo/disparity.h"
#include "canopy/algo/grid_mapper.h"
#include "canopy/algo/ground_fill.h"
#include "canopy/algo/ground_fit.h"
#include "canopy/algo/ground_geometry.h"
#include "canopy/algo/ground_kmeans.h"
#include "canopy/algo/ground_profile.h"
#include "canopy/algo/labeler.h"
#include "canopy/algo/obstacle_clusterer.h"
#include "canopy/algo/rectifier.h"
#include "canopy/algo/trunk_detector.h"
#include "canopy/algo/vdisparity.h"
#include "canopy/algo/water.h"
#include "canopy/common/clock.h"

namespace canopy::algo {

namespace {

// The ground stage's parts, created and validated together.
struct GroundStages {
    GroundFitter fitter;
    KmeansGroundFitter kmeans;
    GroundProfile profile;
    PixelLabeler labeler;
    GroundFiller filler;
};

Result<GroundStages> createGroundStages(const PipelineConfig& config) {
    const cv::Size size(config.camera.widthPx, config.camera.heightPx);
    auto fitter =
        GroundFitter::create(config.ground, config.camera, config.disparity.numDisparities);
    if (!fitter) return fitter.error();
    auto kmeans =
        KmeansGroundFitter::create(config.ground, config.camera, config.disparity.numDisparities);
    if (!kmeans) return kmeans.error();
    auto profile = GroundProfile::create(config.ground, config.camera.heightPx);
    if (!profile) return profile.error();
    auto labeler = PixelLabeler::create(config.ground, size);
    if (!labeler) return labeler.error();
    auto filler = GroundFiller::create(config.ground, size);
    if (!filler) return filler.error();
    return GroundStages{std::move(*fitter), std::move(*kmeans), std::move(*profile),
                        std::move(*labeler), std::move(*filler)};
}

class PipelineImpl final : public Pipeline {
  public:
    PipelineImpl(const PipelineConfig& config, Rectifier rectifier, DisparityStage disparity,
                 GroundStages ground, WaterDetector water, GridMapper mapper)
        : config_(config),
          rectifier_(std::move(rectifier)),
          disparity_(std::move(disparity)),
          ground_(std::move(ground.fitter)),
          kmeans_(std::move(ground.kmeans)),
          tracker_(config.ground, config.camera),
          profile_(std::move(ground.profile)),
          labeler_(std::move(ground.labeler)),
          filler_(std::move(ground.filler)),
          water_(std::move(water)),
          mapper_(std::move(mapper)),
          obstacles_(mapper_.widthCells() * mapper_.heightCells(), config.grid.minObstacleSizeM) {
        const cv::Size size(config.camera.widthPx, config.camera.heightPx);
        leftGray_.create(size, CV_8UC1);
        rightGray_.create(size, CV_8UC1);
        leftColour_.create(size, CV_8UC3);
        allocateHistograms(size, config.disparity.numDisparities, vdisp_, udisp_);
        trunks_ =
            TrunkDetector::create(config.trunk, config.camera, config.disparity, config.ground)
                .value();  // validated in create()
    }

    void prepareResult(FrameResult& result) const override {
        const cv::Size size(config_.camera.widthPx, config_.camera.heightPx);
        result.labels.create(size, CV_8UC1);
        result.labels.setTo(0);
        result.confidence.create(size, CV_8UC1);
        result.confidence.setTo(0);
        result.disparityPx.create(size, CV_32FC1);
        result.disparityPx.setTo(cv::Scalar(-1.0));
        mapper_.prepare(result.grid);
        result.ground = GroundEstimate{};
        result.stageNs.fill(0);
    }

    FrameStatus process(const cv::Mat& leftBgr, const cv::Mat& rightBgr,
                        FrameResult& result) override {
        if (!inputOk(leftBgr) || !inputOk(rightBgr) || leftBgr.type() != rightBgr.type())
            return FrameStatus::kBadInput;
        if (!resultPrepared(result)) prepareResult(result);  // allocates once if the caller did not
        try {
            runStages(leftBgr, rightBgr, result);
        } catch (...) {  // OpenCV asserts throw; nothing may escape the frame path
            return FrameStatus::kBadInput;
        }
        return FrameStatus::kOk;
    }

    const PipelineConfig& config() const override { return config_; }

    const cv::Mat& vDisparity() const { return vdisp_; }

  private:
    bool inputOk(const cv::Mat& image) const {
        return image.cols == config_.camera.widthPx && image.rows == config_.camera.heightPx &&
               (image.type() == CV_8UC3 || image.type() == CV_8UC1);
    }

    bool resultPrepared(const FrameResult& result) const {
        const cv::Size size(config_.camera.widthPx, config_.camera.heightPx);
        return result.labels.size() == size && result.labels.type() == CV_8UC1 &&
               result.confidence.size() == size && result.confidence.type() == CV_8UC1 &&
               result.disparityPx.size() == size && result.disparityPx.type() == CV_32FC1 &&
               result.grid.widthCells == mapper_.widthCells() &&
               result.grid.heightCells == mapper_.heightCells() &&
               result.grid.cellCount() == static_cast<size_t>(mapper_.widthCells()) *
                                              static_cast<size_t>(mapper_.heightCells());
    }

    void runStages(const cv::Mat& left, const cv::Mat& right, FrameResult& result) {
        int64_t t = monotonicNs();
        auto lap = [&t, &result](Stage stage) {
            const int64_t now = monotonicNs();
            result.stageNs[stageIndex(stage)] = now - t;
            t = now;
        };
        rectifier_.rectify(left, right, leftGray_, rightGray_, leftColour_);
        // Rectified colour: the input itself when it needs no rectification.
        const cv::Mat& leftColour =
            rectifier_.passthrough() ? (left.type() == CV_8UC3 ? left : noColour_) : leftColour_;
        lap(Stage::kRectify);
        disparity_.compute(leftGray_, rightGray_, result.disparityPx);
        lap(Stage::kDisparity);
        computeUVDisparity(result.disparityPx, vdisp_, udisp_);
        lap(Stage::kVDisparity);
        const GroundGeometry geometry = estimateGround(leftColour, result);
        lap(Stage::kGround);
        labeler_.label(result.disparityPx, geometry, profile_, result.labels, result.confidence);
        lap(Stage::kLabels);
        trunkOut_.count = 0;
        if (config_.trunk.enabled)
            trunks_.detect(leftGray_, result.disparityPx, geometry, result.labels,
                           result.confidence, trunkOut_);
        result.trunkCount = trunkOut_.count;
        result.trunks = trunkOut_.trunks;
        lap(Stage::kTrunks);
        if (config_.water.enabled) {
            // Colour is available when the input needs no rectification.
            water_.detect(leftColour, leftGray_, rightGray_, result.disparityPx, geometry,
                          result.labels, result.confidence, waterOut_);
            result.waterBodyCount = waterOut_.bodyCount;
            result.waterBodies = waterOut_.bodies;
            result.polarizationGain = waterOut_.gainRatio;
        }
        lap(Stage::kWater);
        // After water: the fill never overwrites water, trunk or obstacle.
        if (config_.ground.fillEnabled)
            filler_.fill(leftColour, result.disparityPx, result.ground.horizonRow, result.labels,
                         result.confidence);
        lap(Stage::kFill);
        mapper_.update(result.labels, result.confidence, result.disparityPx, geometry, result.grid);
        lap(Stage::kMap);
        obstacles_.extract(result.grid, result.obstacles);  // sized for this grid: cannot refuse
        lap(Stage::kObstacles);
    }

    // Ground line (RANSAC or the thesis K-means), tracked across frames,
    // then the per-row profile; returns the plane geometry of the line.
    GroundGeometry estimateGround(const cv::Mat& leftColour, FrameResult& result) {
        if (config_.ground.method == GroundMethod::kKmeans)
            result.ground = kmeans_.fit(leftColour, result.disparityPx, vdisp_, udisp_, ground_);
        else
            result.ground = ground_.fit(vdisp_);
        tracker_.update(result.ground, ground_.pivotRow(), ground_.pivotDisparityPx());
        smoothEstimate(config_.camera, config_.ground.smoothingAlpha, previousGround_,
                       result.ground);
        previousGround_ = result.ground;
        const GroundGeometry geometry =
            result.ground.valid
                ? GroundGeometry::fromLine(config_.camera,
                                           {result.ground.vdispSlope, result.ground.vdispIntercept})
                : GroundGeometry::fromPrior(config_.camera);
        profile_.build(vdisp_, geometry.line(),
                       config_.ground.profileEnabled && result.ground.valid);
        result.ground.horizonRow = profile_.horizonRow();
        return geometry;
    }

    PipelineConfig config_;
    Rectifier rectifier_;
    DisparityStage disparity_;
    GroundFitter ground_;
    KmeansGroundFitter kmeans_;
    GroundTracker tracker_;
    GroundProfile profile_;
    PixelLabeler labeler_;
    GroundFiller filler_;
    WaterDetector water_;
    WaterOutput waterOut_;
    cv::Mat noColour_;  // empty: no rectified colour image this frame
    GridMapper mapper_;
    ObstacleClusterer obstacles_;    // the map's obstacle cell groups
    cv::Mat leftGray_, rightGray_;   // CV_8UC1 matcher input
    cv::Mat leftColour_;             // CV_8UC3 rectified left colour (with a calibration)
    cv::Mat vdisp_, udisp_;          // CV_32SC1 histograms
    GroundEstimate previousGround_;  // last frame's (smoothed) estimate, for smoothingAlpha
    TrunkDetector trunks_;           // trunk objects and dense trunk labels
    TrunkOutput trunkOut_;
};

Status validateCamera(const CameraModel& camera) {
    if (camera.widthPx <= 0 || camera.heightPx <= 0)
        return Error{"camera.width_px/height_px: must be > 0"};
    if (!(camera.cxPx >= 0.0 && camera.cxPx < camera.widthPx))
        return Error{"camera.cx_px: must lie in the image"};
    if (!(camera.cyPx >= 0.0 && camera.cyPx < camera.heightPx))
        return Error{"camera.cy_px: must lie in the image"};
    return Status::success();
}

}  // namespace

Result<std::unique_ptr<Pipeline>> Pipeline::create(const PipelineConfig& config) {
    if (Status valid = validateCamera(config.camera); !valid) return valid.error();
    if (Status trunk = TrunkDetector::validate(config.trunk, config.camera); !trunk)
        return trunk.error();
    const cv::Size size(config.camera.widthPx, config.camera.heightPx);
    auto rectifier = Rectifier::create(config.calibration, size);
    if (!rectifier) return rectifier.error();
    auto disparity = DisparityStage::create(config.disparity, size);
    if (!disparity) return disparity.error();
    auto ground = createGroundStages(config);
    if (!ground) return ground.error();
    auto water = WaterDetector::create(config.water, config.camera, config.referenceIsLeft);
    if (!water) return water.error();
    auto mapper = GridMapper::create(config.grid, config.camera.widthPx);
    if (!mapper) return mapper.error();
    return std::unique_ptr<Pipeline>(new PipelineImpl(config, std::move(*rectifier),
                                                      std::move(*disparity), std::move(*ground),
                                                      std::move(*water), std::move(*mapper)));
}

}  // namespace canopy::algo
