// libFuzzer target: canopyd's TOML config reader (service::parseConfig).
// Any input must give a config or an error naming the file; an accepted
// config must be one the daemon can run with (checked invariants below).
#include <cstddef>
#include <cstdint>
#include <string>

#include "canopy/service/config.h"
#include "fuzz_support.h"

using canopy::fuzz::check;
using canopy::fuzz::rejectedNaming;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text = canopy::fuzz::inputText(data, size);
    auto sut = canopy::service::parseConfig(text, "fuzz.toml");
    if (rejectedNaming(sut, "fuzz.toml")) return 0;
    const auto& c = *sut;
    check(c.deadlineMs > 0.0);
    check(c.poolFrames >= 2 && c.poolResults >= 2);
    check(c.imageWidthPx > 0 && c.imageHeightPx > 0);
    check(c.pipeline.grid.xMaxM > c.pipeline.grid.xMinM);
    check(c.pipeline.grid.yMaxM > c.pipeline.grid.yMinM);
    check(c.pipeline.disparity.numDisparities % 16 == 0);
    check(c.pipeline.disparity.blockSizePx % 2 == 1);
    check(canopy::service::keysNeedingRestart(c, c).empty());
    return 0;
}
