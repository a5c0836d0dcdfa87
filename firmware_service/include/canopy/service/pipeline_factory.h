// Builds the perception pipeline's configuration from the service config and
// what the source reports (geometry, raw calibration), and loads OpenCV
// stereo calibration files. Start-up / reload code.
#pragma once

#include <filesystem>

#include "canopy/algo/pipeline.h"
#include "canopy/common/result.h"
#include "canopy/drivers/frame_source.h"
#include "canopy/service/config.h"

namespace canopy::service {

// Reads an OpenCV FileStorage YAML with K1 D1 K2 D2 R T (stereoCalibrate
// conventions) and image_width/image_height. Errors name the file and key.
Result<algo::StereoCalibration> loadStereoCalibration(const std::filesystem::path& file,
                                                      int expectedWidthPx, int expectedHeightPx);
// The same from the file's text (fuzzing, tests); `file` names it in messages.
Result<algo::StereoCalibration> parseStereoCalibration(const std::string& text,
                                                       const std::filesystem::path& file,
                                                       int expectedWidthPx, int expectedHeightPx);

Result<algo::PipelineConfig> makePipelineConfig(const ServiceConfig& config,
                                                const drivers::SourceGeometry& geometry);

// Creates the source the config names: replay, simulated or real Bumblebee2.
Result<std::unique_ptr<drivers::FrameSource>> makeSource(const ServiceConfig& config);

// The real camera's rectified geometry (focal, principal point, baseline)
// from the calibration file, as the pipeline's Rectifier builds it; the
// mount and rate from the config. Opens no camera.
Result<drivers::SourceGeometry> dc1394Geometry(const ServiceConfig& config);

}  // namespace canopy::service
