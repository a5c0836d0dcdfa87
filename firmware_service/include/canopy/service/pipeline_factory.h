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

// Creates the replay source the config names (the only kind so far).
Result<std::unique_ptr<drivers::FrameSource>> makeSource(const ServiceConfig& config);

}  // namespace canopy::service
