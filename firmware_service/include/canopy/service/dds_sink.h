// MapSink over the DDS adapter (firmware_service/dds): converts the engine's
// plain data to the wire mirrors. Publish thread only (after create()).
#pragma once

#include <memory>

#include "canopy/common/result.h"
#include "canopy/service/config.h"
#include "canopy/service/engine.h"

namespace canopy::service {

Result<std::unique_ptr<MapSink>> makeDdsSink(const ServiceConfig& config);

}  // namespace canopy::service
