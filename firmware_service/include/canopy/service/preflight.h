// canopyd's start-up checks without the hardware: what `canopyd
// --check-config` runs. The daemon's start-up goes through the same
// functions (prepareStateDir, makeSource, makePipelineConfig,
// Pipeline::create, checkDdsSink), so a config that passes this starts;
// only opening the camera and the DDS participant are left out.
// Start-up code (allocates).
#pragma once

#include <filesystem>

#include "canopy/common/result.h"
#include "canopy/service/config.h"

namespace canopy::service {

// The first failing check's error, naming the file and key; success when
// the daemon would start with `config` and this state directory.
Status preflight(const ServiceConfig& config, const std::filesystem::path& stateDir);

}  // namespace canopy::service
