// libFuzzer target: one frame image of a sequence from memory
// (drivers::decodeFrameImage), as each stream reads it: left/right 8-bit
// BGR, labels 8-bit grey, disparity 16-bit grey, all at the seeds' size.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "canopy/drivers/sequence.h"
#include "fuzz_support.h"

namespace {

using canopy::fuzz::check;
using canopy::fuzz::rejectedNaming;

constexpr int kWidthPx = 32;  // fuzz_seed_gen writes frames of this size
constexpr int kHeightPx = 24;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::vector<uint8_t> encoded(data, data + size);
    for (const int type : {CV_8UC3, CV_8UC1, CV_16UC1}) {
        auto sut = canopy::drivers::decodeFrameImage(encoded, "fuzz/000000.png", kWidthPx,
                                                     kHeightPx, type);
        if (rejectedNaming(sut, "fuzz/000000.png: ")) continue;
        check(sut->type() == type && sut->cols == kWidthPx && sut->rows == kHeightPx);
    }
    return 0;
}
