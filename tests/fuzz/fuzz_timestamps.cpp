// libFuzzer target: timestamps.txt from memory (drivers::parseTimestamps).
// Accepted stamps are contiguous from frame 0; errors name file and line.
#include <cstddef>
#include <cstdint>
#include <string>

#include "canopy/drivers/sequence.h"
#include "fuzz_support.h"

using canopy::fuzz::check;
using canopy::fuzz::rejectedNaming;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text = canopy::fuzz::inputText(data, size);
    auto sut = canopy::drivers::parseTimestamps(text, "fuzz/timestamps.txt");
    if (rejectedNaming(sut, "fuzz/timestamps.txt:")) return 0;
    for (size_t i = 0; i < sut->size(); ++i) check((*sut)[i].frameIndex == static_cast<int>(i));
    return 0;
}
