// canopy-stereo: runs the project's DisparityStage (algo/) on the Middlebury v2
// scenes, writing DIR/<scene>.png (16-bit KITTI) for `canopy-eval --middlebury`.
//   canopy-stereo --middlebury ROOT --output DIR [--algorithm bm|sgbm|sgbm3way]
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "canopy/algo/disparity.h"
#include "canopy/common/clock.h"
#include "canopy/drivers/sequence.h"

namespace {

namespace fs = std::filesystem;
constexpr int kDisparityStep = 16;

int usage(const char* why) {
    std::fprintf(stderr,
                 "canopy-stereo: %s\nusage: canopy-stereo --middlebury ROOT --output DIR "
                 "[--algorithm bm|sgbm|sgbm3way]\n",
                 why);
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    fs::path root;
    fs::path output;
    canopy::algo::DisparityParams params;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--middlebury" && i + 1 < argc) {
            root = argv[++i];
        } else if (a == "--output" && i + 1 < argc) {
            output = argv[++i];
        } else if (a == "--algorithm" && i + 1 < argc) {
            const std::string alg = argv[++i];
            if (alg == "bm") {
                params.algorithm = canopy::algo::DisparityAlgorithm::kBlockMatching;
            } else if (alg == "sgbm") {
                params.algorithm = canopy::algo::DisparityAlgorithm::kSgbm;
            } else if (alg == "sgbm3way") {
                params.algorithm = canopy::algo::DisparityAlgorithm::kSgbm3Way;
            } else {
                return usage("--algorithm must be bm, sgbm or sgbm3way");
            }
        } else {
            return usage(("unknown argument " + a).c_str());
        }
    }
    if (root.empty() || output.empty()) return usage("--middlebury and --output are required");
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
