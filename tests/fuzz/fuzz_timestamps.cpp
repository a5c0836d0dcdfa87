// libFuzzer target: timestamps.txt from memory (drivers::parseTimestamps).
// Accepted stamps are contiguous from frame 0; errors name file and line.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "canopy/drivers/sequence.h"

namespace {

void check(bool condition) {
    if (!condition) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    auto sut = canopy::drivers::parseTimestamps(text, "fuzz/timestamps.txt");
    if (!sut) {
        check(sut.error().message.rfind("fuzz/timestamps.txt:", 0) == 0);
        return 0;
    }
    for (size_t i = 0; i < sut->size(); ++i) check((*sut)[i].frameIndex == static_cast<int>(i));
    return 0;
}
