// Scoring result folders against ground-truth sequences (sequence_eval.h).
#include "canopy/eval/sequence_eval.h"

#include <algorithm>
#include <optional>

#include "canopy/drivers/sequence.h"

namespace canopy::eval {

namespace fs = std::filesystem;
using drivers::SequenceStream;

namespace {

// Number of NNNNNN.png files in a stream folder.
int countFrames(const fs::path& dir) {
    std::error_code ec;
    int count = 0;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
        if (entry.path().extension() == ".png") ++count;
    }
    return count;
}

Result<cv::Mat> readDisparity(const fs::path& path, const drivers::SequenceInfo& info) {
    auto encoded = drivers::readFrameImage(path, info.imageWidthPx, info.imageHeightPx, CV_16UC1);
    if (!encoded) return encoded.error();
    cv::Mat disparityPx;
    drivers::decodeDisparityPng(encoded.value(), disparityPx);
    return disparityPx;
}

}  // namespace

struct SequenceEvaluator::PairInputs {
    fs::path truthDir;
    fs::path resultDir;
    drivers::SequenceInfo info;
    StereoGeometry geometry;
    bool hasResultDisparity = false;
    std::optional<TrunkDetections> detections;
    std::optional<Scene> scene;
    std::vector<CameraPose> poses;
    PinholeCamera camera;
};

namespace {

// scene.json and poses.txt of a truth sequence, when scene.json is there.
Status readSceneTruth(const fs::path& truthDir, int frameCount, std::optional<Scene>& scene,
                      std::vector<CameraPose>& poses) {
    std::error_code ec;
    if (!fs::exists(truthDir / kSceneJsonName, ec)) return Status::success();
    auto read = readScene(truthDir / kSceneJsonName);
    if (!read) return read.error();
    if (!fs::exists(truthDir / kPosesTxtName, ec))
        return Error{(truthDir / kPosesTxtName).string() + ": missing (" + kSceneJsonName +
                     " is there: its objects are placed in the frames by the poses)"};
    auto readPosesOk = readPoses(truthDir / kPosesTxtName, frameCount);
    if (!readPosesOk) return readPosesOk.error();
    scene = std::move(read.value());
    poses = std::move(readPosesOk.value());
    return Status::success();
}

}  // namespace

SequenceEvaluator::SequenceEvaluator(EvalConfig config)
    : config_(config),
      labels_({config.maxRangeM}),
      trunks_([&config] {
          TrunkMatchConfig trunkConfig = config.trunks;
          trunkConfig.maxRangeM = config.maxRangeM;
          return trunkConfig;
      }()),
      obstacles_(config.obstacles) {}

bool SequenceEvaluator::hasSceneObjects() const {
    return std::any_of(pairs_.begin(), pairs_.end(),
                       [](const PairSummary& p) { return p.objectsFromScene; });
}

bool SequenceEvaluator::hasDisparity() const {
    return std::any_of(pairs_.begin(), pairs_.end(),
                       [](const PairSummary& p) { return p.hasResultDisparity; });
}

Status SequenceEvaluator::addSequence(const fs::path& truthDir, const fs::path& resultDir,
                                      const FramesScored& onFrameScored) {
    auto info = drivers::readSequenceInfo(truthDir);
    if (!info) return info.error();
    PairInputs inputs;
    inputs.truthDir = truthDir;
    inputs.resultDir = resultDir;
    inputs.info = info.value();
    inputs.geometry = {info->focalPx, info->baselineM};
    std::error_code ec;
    const fs::path resultLabels = resultDir / drivers::streamFolder(SequenceStream::kLabels);
    if (!fs::is_directory(resultLabels, ec))
        return Error{resultLabels.string() + ": missing (no result labels)"};
    const int resultFrames = countFrames(resultLabels);
    if (resultFrames != info->frameCount) {
        return Error{resultLabels.string() + ": holds " + std::to_string(resultFrames) +
                     " frames, but " + (truthDir / "sequence.yaml").string() + " has frame_count " +
                     std::to_string(info->frameCount)};
    }
    const fs::path resultDisparity = resultDir / drivers::streamFolder(SequenceStream::kDisparity);
    inputs.hasResultDisparity = fs::is_directory(resultDisparity, ec);
    if (inputs.hasResultDisparity && countFrames(resultDisparity) != info->frameCount) {
        return Error{resultDisparity.string() + ": holds " +
                     std::to_string(countFrames(resultDisparity)) + " frames, expected " +
                     std::to_string(info->frameCount)};
    }
    if (fs::is_regular_file(resultDir / kTrunksCsvName, ec)) {
        auto detections = readTrunksCsv(resultDir / kTrunksCsvName);
        if (!detections) return detections.error();
        inputs.detections = std::move(detections.value());
    }
    if (auto status = readSceneTruth(truthDir, info->frameCount, inputs.scene, inputs.poses);
        !status)
        return status;
    inputs.camera = {info->focalPx,      info->cxPx,          info->cyPx,
                     info->imageWidthPx, info->imageHeightPx, info->baselineM};
    for (int frame = 0; frame < info->frameCount; ++frame) {
        if (auto status = scoreFrame(inputs, frame); !status) return status;
        if (onFrameScored) onFrameScored(frame + 1, info->frameCount);
    }
    pairs_.push_back({truthDir.string(), resultDir.string(), info->frameCount,
                      inputs.hasResultDisparity, inputs.detections.has_value(),
                      inputs.scene.has_value()});
    return Status::success();
}

Status SequenceEvaluator::scoreFrame(const PairInputs& in, int frameIndex) {
    const int width = in.info.imageWidthPx;
    const int height = in.info.imageHeightPx;
    auto truthLabels = drivers::readFrameImage(
        drivers::framePath(in.truthDir, SequenceStream::kLabels, frameIndex), width, height,
        CV_8UC1);
    if (!truthLabels) return truthLabels.error();
    auto truthDisparity = readDisparity(
        drivers::framePath(in.truthDir, SequenceStream::kDisparity, frameIndex), in.info);
    if (!truthDisparity) return truthDisparity.error();
    auto resultLabels = drivers::readFrameImage(
        drivers::framePath(in.resultDir, SequenceStream::kLabels, frameIndex), width, height,
        CV_8UC1);
    if (!resultLabels) return resultLabels.error();
    cv::Mat resultDisparityPx;
    if (in.hasResultDisparity) {
        auto decoded = readDisparity(
            drivers::framePath(in.resultDir, SequenceStream::kDisparity, frameIndex), in.info);
        if (!decoded) return decoded.error();
        resultDisparityPx = decoded.value();
        (void)accumulateDisparity(*truthDisparity, resultDisparityPx, {}, disparityAll_);
        (void)accumulateDisparity(*truthDisparity, resultDisparityPx, {}, disparityWithinRange_,
                                  in.geometry.disparityPx(config_.maxRangeM));
    }
    if (auto status = labels_.addFrame(*truthLabels, *truthDisparity, *resultLabels, in.geometry);
        !status) {
        return status;
    }
    const int minPixels = trunks_.config().minComponentPixels;
    std::vector<TrunkObject> truthTrunks;
    if (in.scene) {
        const CameraPose& pose = in.poses[static_cast<size_t>(frameIndex)];
        truthTrunks = truthTrunksInFrame(in.scene->trunks, pose, in.camera, *truthLabels,
                                         *truthDisparity, minPixels);
        obstacles_.addFrame(
            in.truthDir.string(), frameIndex, in.scene->obstacles,
            sightObstacles(in.scene->obstacles, pose, in.camera, *truthLabels, *truthDisparity,
                           *resultLabels, obstacles_.rule().boxMarginM));
    } else {
        truthTrunks = extractObjects(*truthLabels, *truthDisparity, in.geometry, minPixels);
    }
    std::vector<TrunkObject> detected;
    if (in.detections) {
        if (auto it = in.detections->find(frameIndex); it != in.detections->end())
            detected = it->second;
    } else {
        detected = extractObjects(*resultLabels, resultDisparityPx, in.geometry, minPixels);
    }
    trunks_.addFrame(truthTrunks, detected);
    return Status::success();
}

}  // namespace canopy::eval
