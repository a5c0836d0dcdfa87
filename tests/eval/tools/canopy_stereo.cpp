// canopy-stereo: runs the project's DisparityStage (algo/) on the Middlebury v2
// scenes, writing DIR/<scene>.png (16-bit KITTI) for `canopy-eval --middlebury`.
//   canopy-stereo --middlebury ROOT --output DIR [--algorithm bm|sgbm|sgbm3way|sgm]
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "canopy/algo/disparity.h"
#include "canopy/common/clock.h"
#include "canopy/drivers/sequence.h"
#include "canopy/tools/cli.h"

namespace {

namespace fs = std::filesystem;
constexpr int kDisparityStep = 16;

constexpr const char* kSynopsis =
    "usage: canopy-stereo --middlebury ROOT --output DIR [--algorithm bm|sgbm|sgbm3way|sgm]\n";

}  // namespace

int main(int argc, char** argv) {
    fs::path root;
    fs::path output;
    canopy::algo::DisparityParams params;
    canopy::tools::CommandLine cli("canopy-stereo", kSynopsis,
                                   "Runs algo's disparity stage on the Middlebury v2 scenes "
                                   "(DIR/<scene>.png, 16-bit KITTI) for canopy-eval --middlebury.");
    CLI::App& app = cli.app();
    const std::map<std::string, canopy::algo::DisparityAlgorithm> algorithms{
        {"bm", canopy::algo::DisparityAlgorithm::kBlockMatching},
        {"sgbm", canopy::algo::DisparityAlgorithm::kSgbm},
        {"sgbm3way", canopy::algo::DisparityAlgorithm::kSgbm3Way},
        {"sgm", canopy::algo::DisparityAlgorithm::kSgm}};
    app.add_option("--middlebury", root, "Middlebury v2 root (scene folders)")->required();
    app.add_option("--output", output, "the folder to write")->required();
    std::string algorithm;
    app.add_option("--algorithm", algorithm, "bm, sgbm, sgbm3way or sgm (default: algo's)")
        ->check(CLI::IsMember(algorithms));
    if (auto exit = cli.parse(argc, argv)) return *exit;
    if (!algorithm.empty()) params.algorithm = algorithms.at(algorithm);
    cv::setNumThreads(0);
    fs::create_directories(output);
    int scenes = 0;
    for (const auto& entry : fs::directory_iterator(root)) {
        const fs::path scene = entry.path();
        std::ifstream info(scene / "info.txt");
        double scale = 0;
        int maxDisparity = 0;
        if (!(info >> scale >> maxDisparity)) continue;  // not a scene folder
        const cv::Mat left = cv::imread((scene / "imL.png").string(), cv::IMREAD_GRAYSCALE);
        const cv::Mat right = cv::imread((scene / "imR.png").string(), cv::IMREAD_GRAYSCALE);
        if (left.empty() || right.empty()) {
            std::fprintf(stderr, "canopy-stereo: %s: cannot read imL.png/imR.png\n", scene.c_str());
            return 1;
        }
        params.numDisparities =
            (maxDisparity + kDisparityStep - 1) / kDisparityStep * kDisparityStep;
        auto stage = canopy::algo::DisparityStage::create(params, left.size());
        if (!stage) {
            std::fprintf(stderr, "canopy-stereo: %s\n", stage.error().message.c_str());
            return 1;
        }
        cv::Mat disparity;
        stage->compute(left, right, disparity);  // warm-up: sizes internal buffers
        const int64_t t0 = canopy::monotonicNs();
        stage->compute(left, right, disparity);
        const double ms = static_cast<double>(canopy::monotonicNs() - t0) * 1e-6;
        cv::Mat encoded;
        canopy::drivers::encodeDisparityPng(disparity, encoded);
        const fs::path out = output / (scene.filename().string() + ".png");
        if (!cv::imwrite(out.string(), encoded)) {
            std::fprintf(stderr, "canopy-stereo: %s: cannot write\n", out.c_str());
            return 1;
        }
        std::printf("%s: %dx%d, %d disparities, %.1f ms\n", scene.filename().c_str(), left.cols,
                    left.rows, params.numDisparities, ms);
        ++scenes;
    }
    if (scenes == 0) {
        std::fprintf(stderr, "canopy-stereo: %s: no scene folders with info.txt\n", root.c_str());
        return 1;
    }
    return 0;
}
