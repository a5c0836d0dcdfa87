// Middlebury v2 loading and scoring (middlebury.h).
#include "canopy/eval/middlebury.h"

#include <algorithm>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

namespace canopy::eval {

namespace fs = std::filesystem;

namespace {

constexpr const char* kInfoFile = "info.txt";

// Reads an 8-bit grey image; palette PNGs (tsukuba's 4-bit GT, the masks)
// decode to their grey levels.
Result<cv::Mat> readGrey(const fs::path& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) return Error{path.string() + ": missing"};
    cv::Mat image;
    try {
        image = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
    } catch (const cv::Exception& e) {
        return Error{path.string() + ": cannot decode: " + e.what()};
    }
    if (image.empty()) return Error{path.string() + ": cannot decode"};
    return image;
}

Result<cv::Mat> readColour(const fs::path& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) return Error{path.string() + ": missing"};
    cv::Mat image;
    try {
        image = cv::imread(path.string(), cv::IMREAD_COLOR);
    } catch (const cv::Exception& e) {
        return Error{path.string() + ": cannot decode: " + e.what()};
    }
    if (image.empty()) return Error{path.string() + ": cannot decode"};
    return image;
}

Status readInfo(const fs::path& path, MiddleburyScene& scene) {
    std::ifstream file(path);
    if (!file) return Error{path.string() + ": cannot open"};
    if (!(file >> scene.scale >> scene.maxDisparityPx) || !(scene.scale > 0.0) ||
        scene.maxDisparityPx <= 0) {
        return Error{path.string() + ": expected \"<scale> <max disparity>\" with positive values"};
    }
    return Status::success();
}

}  // namespace

const char* regionName(MiddleburyRegion region) {
    switch (region) {
        case MiddleburyRegion::kNonOcc:
            return "nonocc";
        case MiddleburyRegion::kAll:
            return "all";
        case MiddleburyRegion::kDisc:
            return "disc";
    }
    return "?";
}

Result<std::vector<std::string>> listMiddleburyScenes(const fs::path& root) {
    std::error_code ec;
    if (!fs::is_directory(root, ec)) return Error{root.string() + ": not a directory"};
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(root, ec)) {
        if (entry.is_directory(ec) && fs::is_regular_file(entry.path() / kInfoFile, ec)) {
            names.push_back(entry.path().filename().string());
        }
    }
    if (names.empty()) return Error{root.string() + ": no Middlebury scenes (no <scene>/info.txt)"};
    std::sort(names.begin(), names.end());
    return names;
}

Result<MiddleburyScene> loadMiddleburyScene(const fs::path& root, const std::string& name) {
    const fs::path dir = root / name;
    MiddleburyScene scene;
    scene.name = name;
    if (auto status = readInfo(dir / kInfoFile, scene); !status) return status.error();
    auto left = readColour(dir / "imL.png");
    if (!left) return left.error();
    auto right = readColour(dir / "imR.png");
    if (!right) return right.error();
    auto truth = readGrey(dir / "groundtruth.png");
    if (!truth) return truth.error();
    scene.leftBgr = left.value();
    scene.rightBgr = right.value();
    truth->convertTo(scene.truthPx, CV_32F, 1.0 / scene.scale);
    for (auto region : kMiddleburyRegions) {
        const fs::path maskPath = dir / (std::string(regionName(region)) + ".png");
        auto mask = readGrey(maskPath);
        if (!mask) return mask.error();
        if (mask->size() != scene.truthPx.size())
            return Error{maskPath.string() + ": size differs from groundtruth.png"};
        scene.masks[static_cast<size_t>(region)] = mask.value();
    }
    if (scene.leftBgr.size() != scene.truthPx.size()) {
        return Error{(dir / "imL.png").string() + ": size differs from groundtruth.png"};
    }
    return scene;
}

Result<MiddleburyScore> scoreMiddlebury(const MiddleburyScene& scene, const cv::Mat& estimatePx) {
    if (estimatePx.size() != scene.truthPx.size()) {
        return Error{"middlebury " + scene.name + ": result is " + std::to_string(estimatePx.cols) +
                     "x" + std::to_string(estimatePx.rows) + ", ground truth " +
                     std::to_string(scene.truthPx.cols) + "x" + std::to_string(scene.truthPx.rows)};
    }
    MiddleburyScore score;
    score.scene = scene.name;
    for (auto region : kMiddleburyRegions) {
        auto status = accumulateDisparity(scene.truthPx, estimatePx, scene.mask(region),
                                          score.regions[static_cast<size_t>(region)]);
        if (!status) return status.error();
    }
    return score;
}

}  // namespace canopy::eval
