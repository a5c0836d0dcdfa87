// canopyd --check-config: see preflight.h.
#include "canopy/service/preflight.h"

#include "canopy/drivers/bumblebee2_source.h"
#include "canopy/service/dds_sink.h"
#include "canopy/service/deadline_report.h"
#include "canopy/service/pipeline_factory.h"

namespace canopy::service {
namespace {

// What the source reports at start, without opening a camera: replay and
// the simulated camera are created as the daemon creates them (neither
// starts a thread before start()); the real camera's geometry comes from
// its calibration, as makeSource derives it.
Result<drivers::SourceGeometry> sourceGeometry(const ServiceConfig& config) {
    if (config.sourceKind == SourceKind::kDc1394) {
        if (Status s = drivers::Bumblebee2Source::validate(config.camera.bumblebee); !s) {
            return Error{config.sourceFile.string() + ": source.camera: " + s.error().message};
        }
        return dc1394Geometry(config);
    }
    auto source = makeSource(config);
    if (!source) return source.error();
    return source.value()->geometry();
}

}  // namespace

Status preflight(const ServiceConfig& config, const std::filesystem::path& stateDir) {
    if (auto dir = prepareStateDir(stateDir, false); !dir) return dir.error();
    // In the daemon's start-up order (Supervisor::startUp), so that both
    // report the same first error.
    auto geometry = sourceGeometry(config);
    if (!geometry) return geometry.error();
    auto pipelineConfig = makePipelineConfig(config, geometry.value());
    if (!pipelineConfig) return pipelineConfig.error();
    if (auto pipeline = algo::Pipeline::create(pipelineConfig.value()); !pipeline) {
        return Error{config.sourceFile.string() + ": perception: " + pipeline.error().message};
    }
    return checkDdsSink(config, geometry->fps);
}

}  // namespace canopy::service
