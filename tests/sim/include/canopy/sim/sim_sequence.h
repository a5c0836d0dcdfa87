// Writes a rendered sequence to disk in terrain-sequence/1 layout
// (shared/spec/sequence-format.md), optionally with raw Bumblebee2 frames.
#pragma once

#include <filesystem>
#include <functional>

#include "canopy/common/result.h"
#include "canopy/drivers/bumblebee_raw.h"
#include "canopy/sim/renderer.h"

namespace canopy::sim {

struct RawOutputOptions {
    bool enabled = false;  // write SEQ/raw/NNNNNN.raw and SEQ/raw/raw.yaml
    drivers::BayerPattern pattern = drivers::BayerPattern::kRggb;
    drivers::StereoOrder order = drivers::StereoOrder::kRightFirst;
    bool frameInfo = false;  // embed timestamp + frame counter (bumblebee_raw.h)
};

// Called after each written frame with the number written so far (the
// caller's thread; canopy-sim draws its progress line from it).
using FramesWritten = std::function<void(int framesWritten)>;

// Renders frames [0, frameCount) with `renderer` and writes them under
// `sequenceDir`. Errors name the file that failed.
Status writeSimSequence(Renderer& renderer, int frameCount,
                        const std::filesystem::path& sequenceDir, const RawOutputOptions& raw,
                        const FramesWritten& onFrameWritten = {});

// SEQ/raw/NNNNNN.raw
std::filesystem::path rawFramePath(const std::filesystem::path& sequenceDir, int frameIndex);

}  // namespace canopy::sim
