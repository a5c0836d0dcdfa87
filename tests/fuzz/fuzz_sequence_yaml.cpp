// libFuzzer target: sequence.yaml (terrain-sequence/1) from memory
// (drivers::parseSequenceInfo). An accepted info must pass the format's rules.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "canopy/drivers/sequence.h"
#include "fuzz_support.h"

using canopy::fuzz::check;
using canopy::fuzz::rejectedNaming;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text = canopy::fuzz::inputText(data, size);
    auto sut = canopy::drivers::parseSequenceInfo(text, "fuzz/sequence.yaml");
    if (rejectedNaming(sut, "fuzz/sequence.yaml")) return 0;
    const auto& info = *sut;
    check(info.imageWidthPx > 0 && info.imageHeightPx > 0 && info.frameCount >= 0);
    check(info.fps > 0.0 && info.focalPx > 0.0 && info.baselineM > 0.0);
    if (!info.rectified) {
        check(info.K1.size() == cv::Size(3, 3) && info.K2.size() == cv::Size(3, 3));
        check(info.R.size() == cv::Size(3, 3) && info.T.total() == 3);
    }
    return 0;
}
