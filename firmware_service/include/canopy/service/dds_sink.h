// MapSink over the DDS adapter (firmware_service/dds): converts the engine's
// plain data to the wire mirrors and publishes, per frame, the map, the
// object lists (trunks + the obstacle-cell groups perception made, water
// bodies) and, if enabled, the label image. Publish thread only (after create()).
#pragma once

#include <memory>

#include "canopy/common/result.h"
#include "canopy/dds/types.h"
#include "canopy/service/config.h"
#include "canopy/service/engine.h"

namespace canopy::service {

// Other writers on the domain with this daemon's sensor_id (see
// dds::Publisher::checkDuplicateSensor). Supervisor thread only; valid as
// long as the sink it came with (the engine owns that).
class SensorIdWatch {
  public:
    virtual ~SensorIdWatch() = default;
    virtual dds::DuplicateSensor check(double waitS) = 0;
};

// Logs a warning (start-up thread) when dds.shared_memory is on but
// iox-roudi is not running, and falls back to the network.
// sourceFps: the source's frame rate, for the map writer's DEADLINE QoS.
// `watch`, if given, receives the sink's duplicate-sensor watch.
Result<std::unique_ptr<MapSink>> makeDdsSink(const ServiceConfig& config, double sourceFps,
                                             SensorIdWatch** watch = nullptr);

// What makeDdsSink checks before it opens a participant (canopyd
// --check-config runs it alone): the [dds] names, the grid against the wire's
// cell capacity, and the Cyclone configuration in $CYCLONEDDS_URI.
Status checkDdsSink(const ServiceConfig& config, double sourceFps);

}  // namespace canopy::service
