// Middlebury stereo v2 scenes for canopy-eval (tsukuba, venus, teddy, cones
// in /work/shared/data/middlebury-v2): loading and scoring a disparity image
// over the standard nonocc / all / disc regions.
//
// Layout: ROOT/<scene>/{imL.png,imR.png,groundtruth.png,nonocc.png,all.png,
// disc.png,info.txt}; info.txt = "<scale> <max disparity>"; GT disparity =
// grey level / scale, 0 = unknown; mask pixels equal to 255 are in the region.
// Offline code: never throws.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/common/result.h"
#include "canopy/eval/disparity_metrics.h"

namespace canopy::eval {

enum class MiddleburyRegion { kNonOcc, kAll, kDisc };
inline constexpr std::array<MiddleburyRegion, 3> kMiddleburyRegions = {
    MiddleburyRegion::kNonOcc, MiddleburyRegion::kAll, MiddleburyRegion::kDisc};
const char* regionName(MiddleburyRegion region);  // "nonocc", "all", "disc"

struct MiddleburyScene {
    std::string name;
    cv::Mat leftBgr;
    cv::Mat rightBgr;
    cv::Mat truthPx;  // CV_32FC1, disparity in px for the left image, 0 = unknown
    std::array<cv::Mat, kMiddleburyRegions.size()> masks;  // CV_8UC1, 255 = in region
    double scale = 0.0;                                    // grey level per px of disparity
    int maxDisparityPx = 0;                                // search range the benchmark allows

    const cv::Mat& mask(MiddleburyRegion region) const {
        return masks[static_cast<size_t>(region)];
    }
};

// Scene folders under `root` (those holding info.txt), sorted by name.
Result<std::vector<std::string>> listMiddleburyScenes(const std::filesystem::path& root);

// Loads ROOT/<name>; errors name the file.
Result<MiddleburyScene> loadMiddleburyScene(const std::filesystem::path& root,
                                            const std::string& name);

struct MiddleburyScore {
    std::string scene;
    std::array<DisparityCounts, kMiddleburyRegions.size()> regions{};

    const DisparityCounts& region(MiddleburyRegion r) const {
        return regions[static_cast<size_t>(r)];
    }
};

// Scores `estimatePx` (CV_32FC1 px, left image) against the scene.
Result<MiddleburyScore> scoreMiddlebury(const MiddleburyScene& scene, const cv::Mat& estimatePx);

}  // namespace canopy::eval
