#include "canopy/service/pipeline_factory.h"

#include <fstream>
#include <sstream>

#include <opencv2/core/persistence.hpp>

#include "canopy/algo/rectifier.h"
#include "canopy/common/regular_file.h"
#include "canopy/drivers/bumblebee2_source.h"
#include "canopy/drivers/opencv_text.h"
#include "canopy/drivers/replay_source.h"
#include "canopy/drivers/sequence.h"
#include "canopy/drivers/sim_bumblebee.h"

namespace canopy::service {

namespace {
Status readMat(const cv::FileStorage& fs, const std::filesystem::path& file, const char* key,
               cv::Mat& out) {
    const cv::FileNode n = fs[key];
    if (n.empty()) return Error{file.string() + ": key '" + key + "' missing"};
    if (Status s = drivers::checkMatrixNode(n, file, key); !s) return s;
    try {
        n >> out;
    } catch (const std::exception& e) {  // cv::Exception, or std:: from inside OpenCV
        return Error{file.string() + ": key '" + key + "' is not a matrix: " + e.what()};
    }
    if (out.empty()) return Error{file.string() + ": key '" + key + "' is empty"};
    out.convertTo(out, CV_64F);
    return {};
}
}  // namespace

Result<algo::StereoCalibration> loadStereoCalibration(const std::filesystem::path& file,
                                                      int expectedWidthPx, int expectedHeightPx) {
    constexpr int64_t kMaxCalibrationBytes = 1 << 20;  // a few kB in practice
    auto text = readRegularFile(file, kMaxCalibrationBytes);
    if (!text) return Error{text.error().message + " (calibration file)"};
    return parseStereoCalibration(text.value(), file, expectedWidthPx, expectedHeightPx);
}

Result<algo::StereoCalibration> parseStereoCalibration(const std::string& text,
                                                       const std::filesystem::path& file,
                                                       int expectedWidthPx, int expectedHeightPx) {
    if (Status s = drivers::checkOpenCvText(text, file); !s) return s.error();
    cv::FileStorage fs;
    try {
        if (!fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY)) {
            return Error{file.string() + ": cannot open calibration file"};
        }
        // A list or scalar at the top would make every key lookup throw.
        if (!fs.root().isMap()) return Error{file.string() + ": expected a map of keys at the top"};
    } catch (const std::exception& e) {  // cv::Exception, or std:: from inside OpenCV
        return Error{file.string() + ": not an OpenCV YAML/XML file: " + e.what()};
    }
    algo::StereoCalibration cal;
    for (auto [key, mat] : {std::pair<const char*, cv::Mat*>{"K1", &cal.K1},
                            {"D1", &cal.D1},
                            {"K2", &cal.K2},
                            {"D2", &cal.D2},
                            {"R", &cal.R},
                            {"T", &cal.T}}) {
        if (Status s = readMat(fs, file, key, *mat); !s) return s.error();
    }
    if (cal.K1.size() != cv::Size(3, 3) || cal.K2.size() != cv::Size(3, 3)) {
        return Error{file.string() + ": K1 and K2 must be 3x3"};
    }
    if (cal.R.size() != cv::Size(3, 3)) return Error{file.string() + ": R must be 3x3"};
    if (cal.T.total() != 3) return Error{file.string() + ": T must have 3 elements"};
    const cv::FileNode w = fs["image_width"];
    const cv::FileNode h = fs["image_height"];
    if (w.empty() || h.empty()) {
        return Error{file.string() + ": keys 'image_width' and 'image_height' required"};
    }
    if (!w.isInt() || !h.isInt()) {
        return Error{file.string() + ": keys 'image_width' and 'image_height' must be integers"};
    }
    if (static_cast<int>(w) != expectedWidthPx || static_cast<int>(h) != expectedHeightPx) {
        return Error{file.string() + ": calibrated for " + std::to_string(static_cast<int>(w)) +
                     "x" + std::to_string(static_cast<int>(h)) + ", camera delivers " +
                     std::to_string(expectedWidthPx) + "x" + std::to_string(expectedHeightPx)};
    }
    if (Status s = drivers::validateStereoCalibration(cal, file); !s) return s.error();
    return cal;
}

Result<algo::PipelineConfig> makePipelineConfig(const ServiceConfig& config,
                                                const drivers::SourceGeometry& g) {
    algo::PipelineConfig p = config.pipeline;
    p.camera.widthPx = g.widthPx;
    p.camera.heightPx = g.heightPx;
    p.camera.focalPx = g.focalPx;
    p.camera.cxPx = g.cxPx;
    p.camera.cyPx = g.cyPx;
    p.camera.baselineM = g.baselineM;
    p.camera.mountHeightM = g.mountHeightM;
    p.camera.mountPitchDeg = g.mountPitchDeg;
    p.referenceIsLeft = g.referenceIsLeft;
    if (!config.calibrationFile.empty()) {
        auto cal = loadStereoCalibration(config.calibrationFile, g.widthPx, g.heightPx);
        if (!cal) return cal.error();
        p.calibration = cal.value();
    } else if (!g.rectified) {
        p.calibration = {g.K1, g.D1, g.K2, g.D2, g.R, g.T};
    }
    return p;
}

namespace {
// kind = "sim": the simulated Bumblebee2 serving a canopy-sim --raw folder;
// geometry (rectified) from that folder's sequence.yaml.
Result<std::unique_ptr<drivers::FrameSource>> makeSimCamera(const ServiceConfig& config) {
    const auto& cam = config.camera;
    if (cam.simPath.empty()) {
        return Error{config.sourceFile.string() +
                     ": key 'source.camera.sim_path': required when source.kind = \"sim\""};
    }
    auto info = drivers::readSequenceInfo(cam.simPath);
    if (!info) return info.error();
    if (info->referenceIsLeft() != cam.bumblebee.polarizer0degLeft) {
        return Error{config.sourceFile.string() +
                     ": source.camera.polarizer_0deg_side disagrees with " +
                     (cam.simPath / "sequence.yaml").string()};
    }
    auto scene = drivers::loadSimScene(cam.simPath, cam.simMaxFrames);
    if (!scene) return scene.error();
    auto faults = drivers::parseSimFaults(cam.simFaults);
    if (!faults) return faults.error();
    drivers::SimBumblebeeConfig simConfig;
    simConfig.faultSchedule = std::move(faults.value());
    auto device = drivers::SimBumblebee::create(simConfig, std::move(scene.value()));
    if (!device) return device.error();
    drivers::Bumblebee2Config b = cam.bumblebee;
    b.geometry = drivers::geometryFromSequence(*info);  // size, fps, side: from the config
    auto source = drivers::Bumblebee2Source::create(
        std::make_unique<drivers::SimBus>(std::move(device.value())), b);
    if (!source) return source.error();
    source.value()->setKind("sim");
    return std::unique_ptr<drivers::FrameSource>(std::move(source.value()));
}

// kind = "dc1394": the real camera; raw frames are unrectified, so the
// calibration file is required.
Result<std::unique_ptr<drivers::FrameSource>> makeDc1394Camera(const ServiceConfig& config) {
    auto geometry = dc1394Geometry(config);
    if (!geometry) return geometry.error();
    drivers::Bumblebee2Config b = config.camera.bumblebee;
    b.geometry = geometry.value();
    auto bus = drivers::createDc1394Bus();
    if (!bus) return bus.error();
    auto source = drivers::Bumblebee2Source::create(std::move(bus.value()), b);
    if (!source) return source.error();
    return std::unique_ptr<drivers::FrameSource>(std::move(source.value()));
}
}  // namespace

Result<drivers::SourceGeometry> dc1394Geometry(const ServiceConfig& config) {
    if (config.calibrationFile.empty()) {
        return Error{config.sourceFile.string() +
                     ": key 'perception.calibration_file': required when source.kind = \"dc1394\""};
    }
    const drivers::Bumblebee2Config& b = config.camera.bumblebee;
    // The rectified camera model (focal, principal point, baseline) follows
    // from the calibration exactly as the pipeline's Rectifier will build it.
    auto cal = loadStereoCalibration(config.calibrationFile, b.widthPx, b.heightPx);
    if (!cal) return cal.error();
    auto rectifier = algo::Rectifier::create(cal.value(), cv::Size(b.widthPx, b.heightPx));
    if (!rectifier) return rectifier.error();
    drivers::SourceGeometry g = b.geometry;
    // As the source reports it once open (Bumblebee2Source's constructor).
    g.widthPx = b.widthPx;
    g.heightPx = b.heightPx;
    g.fps = b.fps;
    g.referenceIsLeft = b.polarizer0degLeft;
    const cv::Mat& p1 = rectifier->leftProjection();
    g.focalPx = p1.at<double>(0, 0);
    g.cxPx = p1.at<double>(0, 2);
    g.cyPx = p1.at<double>(1, 2);
    g.baselineM = cv::norm(cal->T);  // calibration T is in metres
    g.rectified = false;
    return g;
}

Result<std::unique_ptr<drivers::FrameSource>> makeSource(const ServiceConfig& config) {
    switch (config.sourceKind) {
        case SourceKind::kReplay: {
            if (config.replay.sequenceDir.empty()) {
                return Error{config.sourceFile.string() +
                             ": key 'source.replay.path': required when source.kind = \"replay\""};
            }
            auto replay = drivers::ReplaySource::create(config.replay);
            if (!replay) return replay.error();
            return std::unique_ptr<drivers::FrameSource>(std::move(replay.value()));
        }
        case SourceKind::kSim:
            return makeSimCamera(config);
        case SourceKind::kDc1394:
            return makeDc1394Camera(config);
    }
    return Error{"unknown source kind"};
}

}  // namespace canopy::service
