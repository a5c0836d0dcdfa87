// Object scoring from scene.json and poses.txt (scene_objects.h).
#include "canopy/eval/scene_objects.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "canopy/eval/stats.h"

namespace canopy::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
constexpr double kMinAxisStepM = 0.001;
// Axis samples at most this many pixels apart in the image, so that near
// trunks have a sample in every row.
constexpr double kAxisStepPx = 0.5;

bool isHazard(uint8_t label) {
    return label == toByte(ClassId::kTrunk) || label == toByte(ClassId::kObstacle);
}

// Column span, seen-pixel depths and pixel count of one trunk in one frame.
struct TrunkTrace {
    int viewMin = std::numeric_limits<int>::max();
    int viewMax = -1;
    int seenMin = std::numeric_limits<int>::max();
    int seenMax = -1;
    std::vector<double> viewDepthsM;    // axis depth minus the radius, in-view samples
    std::vector<double> seenDepthsM;    // truth depths of the matching pixels
    std::vector<double> seenRowPixels;  // matching pixels per seen row
    int seenPixels = 0;
};

// Counts the truth trunk pixels of row `row` in [c0, c1] whose depth fits a
// surface of the trunk at axis depth zM; adds them to the trace.
void traceRow(const cv::Mat& truthLabels, const cv::Mat& truthDisparityPx,
              const PinholeCamera& camera, int row, int c0, int c1, double zM, double radiusM,
              TrunkTrace& trace) {
    const double tolM = kSurfaceDepthFraction * zM + kSurfaceDepthM;
    const auto* labels = truthLabels.ptr<uint8_t>(row);
    const auto* disparity = truthDisparityPx.ptr<float>(row);
    const int before = trace.seenPixels;
    for (int c = c0; c <= c1; ++c) {
        if (labels[c] != toByte(ClassId::kTrunk) || !(disparity[c] > 0.0F)) continue;
        const double depthM = camera.focalPx * camera.baselineM / static_cast<double>(disparity[c]);
        if (depthM < zM - radiusM - tolM || depthM > zM + tolM) continue;
        trace.seenDepthsM.push_back(depthM);
        ++trace.seenPixels;
        trace.seenMin = std::min(trace.seenMin, c0);
        trace.seenMax = std::max(trace.seenMax, c1);
    }
    if (trace.seenPixels > before) trace.seenRowPixels.push_back(trace.seenPixels - before);
}

TrunkTrace traceTrunk(const SceneTrunk& trunk, const CameraPose& pose, const PinholeCamera& camera,
                      const cv::Mat& truthLabels, const cv::Mat& truthDisparityPx) {
    const double tilt = trunk.tiltDeg * kDegToRad;
    const double azimuth = trunk.tiltDirDeg * kDegToRad;
    const cv::Vec3d axis(std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth),
                         std::cos(tilt));
    const cv::Vec3d foot(trunk.xM, trunk.yM, trunk.baseZM);
    const double radiusM = trunk.diameterM / 2.0;
    std::vector<uint8_t> rowDone(static_cast<size_t>(camera.heightPx), 0);
    TrunkTrace trace;
    double stepM = kAxisStepM;
    for (double s = -kAxisSearchBelowM; s <= trunk.heightM; s += stepM) {
        const cv::Vec3d pc = pose.toCamera(foot + s * axis);
        stepM = kAxisStepM;
        if (pc[2] < kNearPlaneM) continue;
        stepM = std::clamp(kAxisStepPx * pc[2] / camera.focalPx, kMinAxisStepM, kAxisStepM);
        const cv::Point2d p = camera.project(pc);
        const double halfWidthPx = camera.focalPx * radiusM / pc[2];
        const auto row = static_cast<int>(std::lround(p.y));
        const auto c0 = static_cast<int>(std::floor(p.x - halfWidthPx));
        const auto c1 = static_cast<int>(std::ceil(p.x + halfWidthPx));
        if (row < 0 || row >= camera.heightPx || c1 < 0 || c0 >= camera.widthPx) continue;
        const int c0In = std::max(0, c0);
        const int c1In = std::min(camera.widthPx - 1, c1);
        trace.viewMin = std::min(trace.viewMin, c0In);
        trace.viewMax = std::max(trace.viewMax, c1In);
        trace.viewDepthsM.push_back(pc[2] - radiusM);
        if (rowDone[static_cast<size_t>(row)] != 0) continue;
        rowDone[static_cast<size_t>(row)] = 1;
        traceRow(truthLabels, truthDisparityPx, camera, row, c0In, c1In, pc[2], radiusM, trace);
    }
    return trace;
}

// Box test in the obstacle's own frame, grown by marginM.
struct ObstacleBox {
    cv::Vec3d baseM;
    double cosYaw = 1.0;
    double sinYaw = 0.0;
    double halfXM = 0.0;
    double halfYM = 0.0;
    double sizeZM = 0.0;
    double marginM = 0.0;

    ObstacleBox(const SceneObstacle& o, double margin)
        : baseM(o.xM, o.yM, o.zM),
          cosYaw(std::cos(o.yawDeg * kDegToRad)),
          sinYaw(std::sin(o.yawDeg * kDegToRad)),
          halfXM(o.sizeXM / 2.0),
          halfYM(o.sizeYM / 2.0),
          sizeZM(o.sizeZM),
          marginM(margin) {}

    bool contains(const cv::Vec3d& worldM) const {
        const cv::Vec3d d = worldM - baseM;
        const double localX = cosYaw * d[0] + sinYaw * d[1];
        const double localY = -sinYaw * d[0] + cosYaw * d[1];
        return std::abs(localX) <= halfXM + marginM && std::abs(localY) <= halfYM + marginM &&
               d[2] >= -marginM && d[2] <= sizeZM + marginM;
    }
};

}  // namespace

cv::Point2d PinholeCamera::project(const cv::Vec3d& cameraM) const {
    return {focalPx * cameraM[0] / cameraM[2] + cxPx, focalPx * cameraM[1] / cameraM[2] + cyPx};
}

cv::Vec3d PinholeCamera::backProject(double uPx, double vPx, double disparityPx) const {
    const double z = focalPx * baselineM / disparityPx;
    return {(uPx - cxPx) * z / focalPx, (vPx - cyPx) * z / focalPx, z};
}

std::vector<TrunkObject> truthTrunksInFrame(const std::vector<SceneTrunk>& trunks,
                                            const CameraPose& pose, const PinholeCamera& camera,
                                            const cv::Mat& truthLabels,
                                            const cv::Mat& truthDisparityPx, int minVisiblePixels) {
    CV_Assert(truthLabels.type() == CV_8UC1 && truthDisparityPx.type() == CV_32FC1);
    CV_Assert(truthLabels.cols == camera.widthPx && truthLabels.rows == camera.heightPx &&
              truthDisparityPx.size() == truthLabels.size());
    std::vector<TrunkObject> objects;
    for (const auto& trunk : trunks) {
        const TrunkTrace trace = traceTrunk(trunk, pose, camera, truthLabels, truthDisparityPx);
        if (trace.viewMax < 0) continue;
        TrunkObject object;
        object.diameterM = trunk.diameterM;
        object.scored = trace.seenPixels >= minVisiblePixels;
        object.pixelCount = trace.seenPixels;
        if (object.scored) {
            object.uMinPx = trace.seenMin;
            object.uMaxPx = trace.seenMax;
            object.depthM = median(trace.seenDepthsM);
            object.seenWidthM = median(trace.seenRowPixels) * object.depthM / camera.focalPx;
        } else {
            object.uMinPx = trace.viewMin;
            object.uMaxPx = trace.viewMax;
            object.depthM = median(trace.viewDepthsM);
        }
        objects.push_back(object);
    }
    return objects;
}

std::vector<ObstacleSighting> sightObstacles(const std::vector<SceneObstacle>& obstacles,
                                             const CameraPose& pose, const PinholeCamera& camera,
                                             const cv::Mat& truthLabels,
                                             const cv::Mat& truthDisparityPx,
                                             const cv::Mat& resultLabels, double boxMarginM) {
    CV_Assert(truthLabels.type() == CV_8UC1 && resultLabels.type() == CV_8UC1 &&
              truthDisparityPx.type() == CV_32FC1);
    CV_Assert(truthLabels.size() == resultLabels.size() &&
              truthLabels.size() == truthDisparityPx.size());
    std::vector<ObstacleBox> boxes;
    std::vector<ObstacleSighting> sightings(obstacles.size());
    for (size_t i = 0; i < obstacles.size(); ++i) {
        boxes.emplace_back(obstacles[i], boxMarginM);
        sightings[i].obstacleIndex = static_cast<int>(i);
        sightings[i].rangeM = std::numeric_limits<double>::infinity();
    }
    for (int r = 0; r < truthLabels.rows; ++r) {
        const auto* truth = truthLabels.ptr<uint8_t>(r);
        const auto* result = resultLabels.ptr<uint8_t>(r);
        const auto* disparity = truthDisparityPx.ptr<float>(r);
        for (int c = 0; c < truthLabels.cols; ++c) {
            if (truth[c] != toByte(ClassId::kObstacle) || !(disparity[c] > 0.0F)) continue;
            const cv::Vec3d pc = camera.backProject(c, r, static_cast<double>(disparity[c]));
            const cv::Vec3d world = pose.toWorld(pc);
            for (size_t i = 0; i < boxes.size(); ++i) {
                if (!boxes[i].contains(world)) continue;
                ++sightings[i].visiblePixels;
                if (isHazard(result[c])) ++sightings[i].hazardPixels;
                sightings[i].rangeM = std::min(sightings[i].rangeM, pc[2]);
            }
        }
    }
    std::erase_if(sightings, [](const ObstacleSighting& s) { return s.visiblePixels == 0; });
    return sightings;
}

double ObjectRecall::recall() const {
    return instances == 0 ? kNaN : static_cast<double>(found) / static_cast<double>(instances);
}

ObstacleScorer::ObstacleScorer(ObstacleRule rule) : rule_(std::move(rule)) {
    for (double limit : rule_.rangesM) positive_.push_back({limit, 0, 0});
    for (double limit : rule_.negativeRangesM) negative_.push_back({limit, 0, 0});
}

bool ObstacleScorer::scoredPositive(const SceneObstacle& o) const {
    return !o.isNegative() && o.sizeZM >= rule_.minHeightM;
}

bool ObstacleScorer::scoredNegative(const SceneObstacle& o) const {
    return o.isNegative() && o.sizeZM >= rule_.minNegativeDepthM &&
           std::min(o.sizeXM, o.sizeYM) >= rule_.minNegativeWidthM;
}

void ObstacleScorer::addFrame(const std::string& sequence, int frame,
                              const std::vector<SceneObstacle>& obstacles,
                              const std::vector<ObstacleSighting>& sightings) {
    ++frames_;
    for (const auto& s : sightings) {
        if (s.visiblePixels < rule_.minVisiblePixels) continue;
        const SceneObstacle& o = obstacles[static_cast<size_t>(s.obstacleIndex)];
        std::vector<ObjectRecall>* group = nullptr;
        if (scoredPositive(o)) group = &positive_;
        if (scoredNegative(o)) group = &negative_;
        if (group == nullptr) continue;
        const double share = static_cast<double>(s.hazardPixels) / s.visiblePixels;
        const bool found = share >= rule_.foundShare;
        double largestM = 0.0;
        for (auto& recall : *group) {
            largestM = std::max(largestM, recall.maxRangeM);
            if (!(s.rangeM < recall.maxRangeM)) continue;
            ++recall.instances;
            if (found) ++recall.found;
        }
        if (!found && s.rangeM < largestM)
            misses_.push_back(
                {sequence, frame, s.obstacleIndex, o, s.rangeM, s.visiblePixels, share});
    }
}

}  // namespace canopy::eval
