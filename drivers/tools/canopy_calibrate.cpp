// canopy-calibrate: chessboard stereo calibration writing the OpenCV YAML
// that canopyd's [perception] calibration_file reads, and its conversion to
// and from ROS camera_info YAML (camera_info.h).
//
//   canopy-calibrate --square-m METRES --output FILE
//                    (--image-list LIST.xml | --pair LEFT RIGHT ...)
//                    [--board-cols 9] [--board-rows 6]
//   canopy-calibrate --from-camera-info LEFT.yaml RIGHT.yaml --output FILE
//   canopy-calibrate --to-camera-info FILE --output-dir DIR
//
// --square-m, the printed edge of one chessboard square, sets the scale of T
// and so of every range canopyd measures: it has no default (a silent 25 mm
// made a 30 mm board read every distance 17 % short).
//
// Exit: 0 written, 1 calibration or I/O failed, 2 bad arguments.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "camera_info.h"
#include "canopy/drivers/stereo_calibration.h"
#include "canopy/tools/cli.h"

namespace {

using canopy::tools::kExitUsage;
constexpr int kExitFailed = canopy::tools::kExitData;
// Plausible chessboard squares: a 1 mm micro-target to a 1 m panel. Outside
// this the value is almost surely in the wrong unit (25 for 25 mm).
constexpr double kMinSquareM = 0.001;
constexpr double kMaxSquareM = 1.0;

constexpr const char* kUsage =
    "usage: canopy-calibrate --square-m METRES --output FILE "
    "(--image-list LIST.xml | --pair LEFT RIGHT ...)\n"
    "                        [--board-cols N] [--board-rows N]\n"
    "       canopy-calibrate --from-camera-info LEFT.yaml RIGHT.yaml --output FILE\n"
    "           ROS camera_info pair -> the OpenCV YAML canopyd reads\n"
    "       canopy-calibrate --to-camera-info FILE --output-dir DIR\n"
    "           OpenCV YAML -> DIR/left.yaml, DIR/right.yaml (ROS camera_info)\n"
    "       canopy-calibrate --help | --version\n";

int usage(const std::string& why) {
    std::fprintf(stderr, "canopy-calibrate: %s\n%s", why.c_str(), kUsage);
    return kExitUsage;
}

int failed(const canopy::Error& error) {
    std::fprintf(stderr, "canopy-calibrate: %s\n", error.message.c_str());
    return kExitFailed;
}

bool parseNumber(const std::string& text, double& out) {
    char* end = nullptr;
    out = std::strtod(text.c_str(), &end);
    return end != text.c_str() && *end == '\0' && std::isfinite(out);
}

// The --square-m value, or why it is refused.
std::optional<std::string> checkSquareM(const std::string& text, double& squareM) {
    if (!parseNumber(text, squareM)) {
        return "--square-m: expected a number of metres, got '" + text + "'";
    }
    if (squareM < kMinSquareM || squareM > kMaxSquareM) {
        char range[64];
        std::snprintf(range, sizeof range, "%g to %g m", kMinSquareM, kMaxSquareM);
        return "--square-m: " + text + " m is not a plausible chessboard square (" + range +
               "; give metres, e.g. 0.025 for 25 mm)";
    }
    return std::nullopt;
}

// What the command line asks for; which mode is chosen by the fields set.
struct Options {
    canopy::drivers::ChessboardSpec board;
    bool squareGiven = false;
    std::string output;
    std::string list;
    std::vector<canopy::drivers::ImagePair> pairs;
    std::vector<std::string> fromCameraInfo;  // left, right
    std::string toCameraInfo;
    std::string outputDir;
};

// Fills `o` from argv: nullopt to run, otherwise the exit code.
std::optional<int> parseArguments(int argc, char** argv, Options& o) {
    canopy::tools::CommandLine cli("canopy-calibrate", kUsage);
    CLI::App& app = cli.app();
    std::string squareM;
    std::vector<std::pair<std::string, std::string>> pairs;
    app.add_option("--square-m", squareM, "printed edge of one chessboard square, metres");
    app.add_option("--output", o.output, "the OpenCV calibration YAML to write");
    app.add_option("--image-list", o.list, "OpenCV image list XML of left/right pairs");
    app.add_option("--pair", pairs, "one LEFT RIGHT image pair (repeatable)")
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
    app.add_option("--board-cols", o.board.innerCornersX, "inner corners across (default 9)")
        ->check(CLI::PositiveNumber);
    app.add_option("--board-rows", o.board.innerCornersY, "inner corners down (default 6)")
        ->check(CLI::PositiveNumber);
    app.add_option("--from-camera-info", o.fromCameraInfo, "ROS camera_info LEFT.yaml RIGHT.yaml")
        ->expected(2);
    app.add_option("--to-camera-info", o.toCameraInfo, "OpenCV calibration YAML to convert");
    app.add_option("--output-dir", o.outputDir, "where --to-camera-info writes");
    if (auto exit = cli.parse(argc, argv)) return exit;
    for (auto& [left, right] : pairs) o.pairs.emplace_back(left, right);
    if (app.count("--square-m") > 0) {
        if (auto why = checkSquareM(squareM, o.board.squareM)) return usage(*why);
        o.squareGiven = true;
    }
    return std::nullopt;
}

bool chessboardArgumentsGiven(const Options& o) {
    return o.squareGiven || !o.list.empty() || !o.pairs.empty();
}

// --from-camera-info LEFT RIGHT --output FILE
int fromCameraInfo(const Options& o) {
    using namespace canopy::drivers;
    if (o.output.empty()) return usage("--from-camera-info needs --output FILE");
    const std::filesystem::path leftFile = o.fromCameraInfo[0];
    const std::filesystem::path rightFile = o.fromCameraInfo[1];
    auto left = readCameraInfo(leftFile);
    if (!left) return failed(left.error());
    auto right = readCameraInfo(rightFile);
    if (!right) return failed(right.error());
    auto pair = stereoFromCameraInfo(*left, *right, leftFile, rightFile);
    if (!pair) return failed(pair.error());
    if (auto s = writeStereoPair(*pair, o.output); !s) return failed(s.error());
    std::printf("image %dx%d\nbaseline %.4f m\nwritten %s\n", pair->imageSize.width,
                pair->imageSize.height, cv::norm(pair->T), o.output.c_str());
    return 0;
}

// --to-camera-info FILE --output-dir DIR
int toCameraInfo(const Options& o) {
    using namespace canopy::drivers;
    if (o.outputDir.empty()) return usage("--to-camera-info needs --output-dir DIR");
    auto pair = readStereoPair(o.toCameraInfo);
    if (!pair) return failed(pair.error());
    auto infos = cameraInfoFromStereo(*pair);
    if (!infos) return failed(infos.error());
    const std::filesystem::path dir = o.outputDir;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return failed({dir.string() + ": cannot create: " + ec.message()});
    for (const auto& [info, name] :
         {std::pair{&infos->first, "left.yaml"}, std::pair{&infos->second, "right.yaml"}}) {
        if (auto s = writeCameraInfo(*info, dir / name); !s) return failed(s.error());
        std::printf("written %s\n", (dir / name).c_str());
    }
    std::printf("baseline %.4f m\n", cv::norm(pair->T));
    return 0;
}

// --square-m METRES --output FILE (--image-list LIST | --pair LEFT RIGHT ...)
int chessboard(Options o) {
    using namespace canopy::drivers;
    if (o.output.empty()) return usage("--output is required");
    if (!o.squareGiven) {
        return usage(
            "--square-m METRES is required: the measured edge of one printed chessboard "
            "square sets the scale of every range (no default)");
    }
    if (!o.list.empty()) {
        auto listed = readImageList(o.list);
        if (!listed) return failed(listed.error());
        o.pairs.insert(o.pairs.end(), listed->begin(), listed->end());
    }
    if (o.pairs.empty()) return usage("give --image-list or --pair");
    auto result = calibrateStereo(o.pairs, o.board);
    if (!result) return failed(result.error());
    for (const auto& why : result->rejected)
        std::fprintf(stderr, "canopy-calibrate: skipped %s\n", why.c_str());
    if (auto s = writeStereoCalibration(*result, o.output); !s) return failed(s.error());
    std::printf(
        "pairs used %d of %zu, image %dx%d\nRMS reprojection error %.4f px\n"
        "rectified epipolar error %.4f px (mean |dy|)\nbaseline %.4f m\nwritten %s\n",
        result->pairsUsed, o.pairs.size(), result->imageSize.width, result->imageSize.height,
        result->rmsPx, result->epipolarErrorPx, cv::norm(result->T), o.output.c_str());
    return 0;
}

int run(int argc, char** argv) {
    Options o;
    if (auto exit = parseArguments(argc, argv, o)) return *exit;
    const bool from = !o.fromCameraInfo.empty();
    const bool to = !o.toCameraInfo.empty();
    if (from && to) return usage("give --from-camera-info or --to-camera-info, not both");
    if ((from || to) && chessboardArgumentsGiven(o))
        return usage(
            "--square-m, --image-list and --pair calibrate from chessboards; they do "
            "not apply to --from-camera-info or --to-camera-info");
    if (!to && !o.outputDir.empty()) return usage("--output-dir goes with --to-camera-info");
    if (to && !o.output.empty())
        return usage(
            "--to-camera-info writes --output-dir DIR (left.yaml, right.yaml), not --output");
    if (from) return fromCameraInfo(o);
    if (to) return toCameraInfo(o);
    return chessboard(std::move(o));
}

}  // namespace

int main(int argc, char** argv) {
    return canopy::tools::runMain("canopy-calibrate", [&] { return run(argc, argv); });
}
