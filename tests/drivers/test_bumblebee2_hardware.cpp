// Hardware test: opens a real Bumblebee2 over libdc1394 when one is attached
// and reads frames through Bumblebee2Source; exits 77 (ctest: skipped)
// without FireWire access or without a camera. Not gtest: the skip is the
// process exit code.
#include <cstdio>

#include "canopy/common/clock.h"
#include "canopy/drivers/bumblebee2_source.h"

namespace {
constexpr int kExitSkip = 77;
constexpr int kFrames = 30;
constexpr int64_t kReadTimeoutNs = 500 * canopy::kNsPerMs;
}  // namespace

int main() {
    using namespace canopy::drivers;
    auto bus = createDc1394Bus();
    if (!bus) {
        std::printf("SKIP: %s\n", bus.error().message.c_str());
        return kExitSkip;
    }
    auto cameras = bus.value()->enumerate();
    if (!cameras || cameras->empty()) {
        std::printf("SKIP: no IEEE-1394 camera attached\n");
        return kExitSkip;
    }
    auto source = Bumblebee2Source::create(std::move(bus.value()), Bumblebee2Config{});
    if (!source) return std::printf("FAIL: %s\n", source.error().message.c_str()), 1;
    if (auto s = source.value()->start(); !s)
        return std::printf("FAIL: %s\n", s.error().message.c_str()), 1;
    StereoFrame frame;
    frame.allocate(source.value()->geometry().widthPx, source.value()->geometry().heightPx);
    int delivered = 0;
    for (int i = 0; i < 2 * kFrames && delivered < kFrames; ++i) {
        if (source.value()->read(frame, kReadTimeoutNs) == canopy::FrameStatus::kOk) ++delivered;
    }
    source.value()->stop();
    std::printf("camera %s serial %u: %d/%d frames, skipped %llu, corrupt %llu\n",
                guidToString(source.value()->guid()).c_str(), source.value()->serialNumber(),
                delivered, kFrames,
                static_cast<unsigned long long>(source.value()->counters().skipped.load()),
                static_cast<unsigned long long>(source.value()->stats().corrupt.load()));
    return delivered == kFrames ? 0 : 1;
}
