// canopy-calibrate: chessboard stereo calibration writing the OpenCV YAML
// that canopyd's [perception] calibration_file reads.
//
//   canopy-calibrate --square-m METRES --output FILE
//                    (--image-list LIST.xml | --pair LEFT RIGHT ...)
//                    [--board-cols 9] [--board-rows 6]
//
// --square-m, the printed edge of one chessboard square, sets the scale of T
// and so of every range canopyd measures: it has no default (a silent 25 mm
// made a 30 mm board read every distance 17 % short).
//
// Exit: 0 written, 1 calibration or I/O failed, 2 bad arguments.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#include "canopy/drivers/stereo_calibration.h"

namespace {

constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;
// Plausible chessboard squares: a 1 mm micro-target to a 1 m panel. Outside
// this the value is almost surely in the wrong unit (25 for 25 mm).
constexpr double kMinSquareM = 0.001;
constexpr double kMaxSquareM = 1.0;

int usage(const std::string& why) {
    std::fprintf(stderr,
                 "canopy-calibrate: %s\nusage: canopy-calibrate --square-m METRES --output FILE "
                 "(--image-list LIST.xml | --pair LEFT RIGHT ...)\n"
                 "       [--board-cols N] [--board-rows N]\n",
                 why.c_str());
    return kExitUsage;
}

bool parseNumber(const char* text, double& out) {
    char* end = nullptr;
    out = std::strtod(text, &end);
    return end != text && *end == '\0' && std::isfinite(out);
}

// The --square-m value, or why it is refused.
std::optional<std::string> checkSquareM(const char* text, double& squareM) {
    if (!parseNumber(text, squareM)) {
        return std::string("--square-m: expected a number of metres, got '") + text + "'";
    }
    if (squareM < kMinSquareM || squareM > kMaxSquareM) {
        char range[64];
        std::snprintf(range, sizeof range, "%g to %g m", kMinSquareM, kMaxSquareM);
        return std::string("--square-m: ") + text + " m is not a plausible chessboard square (" +
               range + "; give metres, e.g. 0.025 for 25 mm)";
    }
    return std::nullopt;
}

}  // namespace

int main(int argc, char** argv) {
    using namespace canopy::drivers;
    ChessboardSpec board;
    std::string output;
    std::string list;
    std::vector<ImagePair> pairs;
    bool squareGiven = false;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        auto next = [&](int n) { return i + n < argc; };
        double v = 0.0;
        if (arg == "--output" && next(1)) {
            output = argv[++i];
        } else if (arg == "--image-list" && next(1)) {
            list = argv[++i];
        } else if (arg == "--pair" && next(2)) {
            pairs.emplace_back(argv[i + 1], argv[i + 2]);
            i += 2;
        } else if (arg == "--square-m" && next(1)) {
            if (auto why = checkSquareM(argv[++i], board.squareM)) return usage(*why);
            squareGiven = true;
        } else if ((arg == "--board-cols" || arg == "--board-rows") && next(1)) {
            if (!parseNumber(argv[++i], v) || !(v > 0.0))
                return usage(arg + ": expected a positive number");
            if (arg == "--board-cols") board.innerCornersX = static_cast<int>(v);
            if (arg == "--board-rows") board.innerCornersY = static_cast<int>(v);
        } else {
            return usage("unknown or incomplete argument '" + arg + "'");
        }
    }
    if (output.empty()) return usage("--output is required");
    if (!squareGiven) {
        return usage(
            "--square-m METRES is required: the measured edge of one printed chessboard "
            "square sets the scale of every range (no default)");
    }
    if (!list.empty()) {
        auto listed = readImageList(list);
        if (!listed) {
            std::fprintf(stderr, "canopy-calibrate: %s\n", listed.error().message.c_str());
            return kExitFailed;
        }
        pairs.insert(pairs.end(), listed->begin(), listed->end());
    }
    if (pairs.empty()) return usage("give --image-list or --pair");
    auto result = calibrateStereo(pairs, board);
    if (!result) {
        std::fprintf(stderr, "canopy-calibrate: %s\n", result.error().message.c_str());
        return kExitFailed;
    }
    for (const auto& why : result->rejected)
        std::fprintf(stderr, "canopy-calibrate: skipped %s\n", why.c_str());
    if (auto s = writeStereoCalibration(*result, output); !s) {
        std::fprintf(stderr, "canopy-calibrate: %s\n", s.error().message.c_str());
        return kExitFailed;
    }
    std::printf(
        "pairs used %d of %zu, image %dx%d\nRMS reprojection error %.4f px\n"
        "rectified epipolar error %.4f px (mean |dy|)\nbaseline %.4f m\nwritten %s\n",
        result->pairsUsed, pairs.size(), result->imageSize.width, result->imageSize.height,
        result->rmsPx, result->epipolarErrorPx, cv::norm(result->T), output.c_str());
    return 0;
}
