// Issue 19: canopy-calibrate's ROS camera_info bridge (drivers/tools/camera_info.h).
// Export -> import returns the same K1 D1 K2 D2 R T and rectification; a
// camera_info pair as ROS camera_calibration writes it imports to the rig's
// baseline and rotation; bad files are refused naming the file and key; the
// tool converts both ways and canopyd's loader accepts what it writes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>

#include <opencv2/calib3d.hpp>

#include "../firmware_service/process_harness.h"
#include "camera_info.h"
#include "canopy/service/pipeline_factory.h"

namespace canopy::drivers {
namespace {

constexpr int kWidthPx = 640;  // Bumblebee2 BB2-03S2 at 640x480
constexpr int kHeightPx = 480;
constexpr double kBaselineM = 0.12;
constexpr double kRoundTripTol = 1e-9;
// The hand-written files carry 6 decimals, as camera_calibration writes them.
constexpr double kSixDecimalTol = 1e-5;
constexpr double kRowTolPx = 1e-3;
constexpr int64_t kToolTimeoutNs = 20 * kNsPerS;
// The hand-written rig: rectification rotates the left camera 0.01 rad and
// the right camera -0.008 rad about y, so the right camera sits 0.018 rad
// about y from the left, 0.12 m along the rectified x axis.
constexpr double kLeftRectifyRad = 0.01;
constexpr double kRightRectifyRad = -0.008;
constexpr double kRectifiedFocalPx = 480.25;

cv::Mat rotationY(double rad) {
    return (cv::Mat_<double>(3, 3) << std::cos(rad), 0, std::sin(rad), 0, 1, 0, -std::sin(rad), 0,
            std::cos(rad));
}

double maxDiff(const cv::Mat& a, const cv::Mat& b) {
    return cv::norm(a.reshape(1, 1), b.reshape(1, 1), cv::NORM_INF);
}

// A Bumblebee2-like raw calibration: fx ~ 512 px (3.8 mm lens, 7.4 um pixels).
StereoPair bumblebeePair(int coefficients) {
    StereoPair pair;
    pair.imageSize = {kWidthPx, kHeightPx};
    pair.K1 = (cv::Mat_<double>(3, 3) << 512.34, 0, 321.5, 0, 512.01, 238.7, 0, 0, 1);
    pair.K2 = (cv::Mat_<double>(3, 3) << 511.87, 0, 318.9, 0, 511.66, 242.1, 0, 0, 1);
    const double d1[] = {-0.3521, 0.1472, 0.00021, -0.00043, 0.0012, 0.0031, -0.0007, 0.0002};
    const double d2[] = {-0.3489, 0.1418, -0.00012, 0.00031, 0.0009, 0.0027, -0.0004, 0.0001};
    pair.D1 = cv::Mat(1, coefficients, CV_64F, const_cast<double*>(d1)).clone();
    pair.D2 = cv::Mat(1, coefficients, CV_64F, const_cast<double*>(d2)).clone();
    cv::Rodrigues(cv::Vec3d(0.004, -0.012, 0.002), pair.R);
    pair.T = (cv::Mat_<double>(3, 1) << -0.11995, 0.0011, -0.0007);
    return pair;
}

double maxPairDiff(const StereoPair& a, const StereoPair& b) {
    return std::max({maxDiff(a.K1, b.K1), maxDiff(a.D1, b.D1), maxDiff(a.K2, b.K2),
                     maxDiff(a.D2, b.D2), maxDiff(a.R, b.R), maxDiff(a.T, b.T)});
}

// Writes the pair as left.yaml + right.yaml into `dir` and reads it back.
Result<StereoPair> exportImport(const StereoPair& pair, const std::filesystem::path& dir) {
    auto infos = cameraInfoFromStereo(pair);
    if (!infos) return infos.error();
    const auto leftFile = dir / "left.yaml";
    const auto rightFile = dir / "right.yaml";
    if (Status s = writeCameraInfo(infos->first, leftFile); !s) return s.error();
    if (Status s = writeCameraInfo(infos->second, rightFile); !s) return s.error();
    auto left = readCameraInfo(leftFile);
    if (!left) return left.error();
    auto right = readCameraInfo(rightFile);
    if (!right) return right.error();
    return stereoFromCameraInfo(*left, *right, leftFile, rightFile);
}

// camera_calibration's layout and "%8f" numbers.
std::string rosCameraInfo(const char* name, const char* k, const char* d, const char* r,
                          const char* p) {
    const auto matrix = [](const char* key, int rows, int cols, const char* data) {
        return std::string(key) + ":\n  rows: " + std::to_string(rows) +
               "\n  cols: " + std::to_string(cols) + "\n  data: [" + data + "]\n";
    };
    return "image_width: 640\nimage_height: 480\ncamera_name: " + std::string(name) + "\n" +
           matrix("camera_matrix", 3, 3, k) + "distortion_model: plumb_bob\n" +
           matrix("distortion_coefficients", 1, 5, d) + matrix("rectification_matrix", 3, 3, r) +
           matrix("projection_matrix", 3, 4, p);
}

std::string rosLeft() {
    return rosCameraInfo(
        "narrow_stereo/left",
        "512.340000, 0.000000, 321.500000, 0.000000, 512.010000, 238.700000, 0.000000, 0.000000, "
        "1.000000",
        "-0.352100, 0.147200, 0.000210, -0.000430, 0.000000",
        "0.999950, 0.000000, 0.010000, 0.000000, 1.000000, 0.000000, -0.010000, 0.000000, 0.999950",
        "480.250000, 0.000000, 330.100000, 0.000000, 0.000000, 480.250000, 240.400000, 0.000000, "
        "0.000000, 0.000000, 1.000000, 0.000000");
}

// Tx = -480.25 px * 0.12 m = -57.63.
std::string rosRight() {
    return rosCameraInfo(
        "narrow_stereo/right",
        "511.870000, 0.000000, 318.900000, 0.000000, 511.660000, 242.100000, 0.000000, 0.000000, "
        "1.000000",
        "-0.348900, 0.141800, -0.000120, 0.000310, 0.000000",
        "0.999968, 0.000000, -0.008000, 0.000000, 1.000000, 0.000000, 0.008000, 0.000000, 0.999968",
        "480.250000, 0.000000, 330.100000, -57.630000, 0.000000, 480.250000, 240.400000, 0.000000, "
        "0.000000, 0.000000, 1.000000, 0.000000");
}

std::string replaceFirst(std::string text, const std::string& from, const std::string& to) {
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    return text;
}

// The error readCameraInfo gives for `text`, or "" when it loads.
std::string readError(const test::TempDir& dir, const std::string& text) {
    const auto file = dir.path() / "bad.yaml";
    test::writeFile(file, text);
    auto sut = readCameraInfo(file);
    return sut ? "" : sut.error().message;
}

// left.yaml and right.yaml written into a temporary folder and read back.
struct RosPairFiles {
    test::TempDir dir;
    std::filesystem::path leftFile = dir.path() / "left.yaml";
    std::filesystem::path rightFile = dir.path() / "right.yaml";
    RosCameraInfo left;
    RosCameraInfo right;
};

// Fills `files` from the texts; false (with a gtest failure) if either is refused.
bool readRosPair(RosPairFiles& files, const std::string& leftText, const std::string& rightText) {
    test::writeFile(files.leftFile, leftText);
    test::writeFile(files.rightFile, rightText);
    auto left = readCameraInfo(files.leftFile);
    auto right = readCameraInfo(files.rightFile);
    EXPECT_TRUE(left) << left.error().message;
    EXPECT_TRUE(right) << right.error().message;
    if (!left || !right) return false;
    files.left = *left;
    files.right = *right;
    return true;
}

TEST(CameraInfo, ExportImportRoundTripIsExact) {
    for (const int coefficients : {5, 8}) {
        test::TempDir dir;
        const StereoPair pair = bumblebeePair(coefficients);

        auto sut = exportImport(pair, dir.path());

        ASSERT_TRUE(sut) << sut.error().message;
        const double error = maxPairDiff(pair, *sut);
        std::printf("camera_info round trip (%d coefficients): max |diff| K D R T = %.3g\n",
                    coefficients, error);
        EXPECT_LT(error, kRoundTripTol);
        EXPECT_EQ(sut->imageSize, pair.imageSize);
        auto before = cameraInfoFromStereo(pair);
        auto after = cameraInfoFromStereo(*sut);
        ASSERT_TRUE(before && after);
        EXPECT_LT(maxDiff(before->first.P, after->first.P), kRoundTripTol);
        EXPECT_LT(maxDiff(before->second.P, after->second.P), kRoundTripTol);
        EXPECT_LT(maxDiff(before->first.R, after->first.R), kRoundTripTol);
        EXPECT_LT(maxDiff(before->second.R, after->second.R), kRoundTripTol);
    }
}

TEST(CameraInfo, ExportWritesRosKeysAndPlumbBob) {
    test::TempDir dir;
    auto infos = cameraInfoFromStereo(bumblebeePair(5));
    ASSERT_TRUE(infos) << infos.error().message;
    const auto file = dir.path() / "left.yaml";

    ASSERT_TRUE(writeCameraInfo(infos->first, file));

    const std::string text = test::readFile(file);
    for (const char* key :
         {"image_width: 640\n", "image_height: 480\n", "camera_name: left\n", "camera_matrix:\n",
          "distortion_model: plumb_bob\n", "distortion_coefficients:\n  rows: 1\n  cols: 5\n",
          "rectification_matrix:\n  rows: 3\n  cols: 3\n",
          "projection_matrix:\n  rows: 3\n  cols: 4\n"})
        EXPECT_NE(text.find(key), std::string::npos) << key << " in\n" << text;
    EXPECT_EQ(text.find("%YAML"), std::string::npos);
}

TEST(CameraInfo, RosPairImportsToTheRigsBaselineAndRotation) {
    RosPairFiles files;
    ASSERT_TRUE(readRosPair(files, rosLeft(), rosRight()));

    auto sut = stereoFromCameraInfo(files.left, files.right, files.leftFile, files.rightFile);

    ASSERT_TRUE(sut) << sut.error().message;
    EXPECT_NEAR(cv::norm(sut->T), kBaselineM, kSixDecimalTol);
    EXPECT_LT(maxDiff(sut->R, rotationY(kLeftRectifyRad - kRightRectifyRad)), kSixDecimalTol);
    const cv::Mat expectedT =
        rotationY(-kRightRectifyRad) * (cv::Mat_<double>(3, 1) << -kBaselineM, 0, 0);
    EXPECT_LT(maxDiff(sut->T, expectedT), kSixDecimalTol);
    EXPECT_EQ(sut->imageSize, cv::Size(kWidthPx, kHeightPx));
    // A point seen by both cameras lands on one rectified row, disparity f B / Z.
    const cv::Mat x1 = (cv::Mat_<double>(3, 1) << 0.5, -0.3, 6.0);
    const cv::Mat x2 = sut->R * x1 + sut->T;
    const cv::Mat k = files.left.P(cv::Rect(0, 0, 3, 3));
    const cv::Mat p1 = k * files.left.R * x1;
    const cv::Mat p2 = k * files.right.R * x2;
    const cv::Mat xRect = files.left.R * x1;
    const double zM = xRect.at<double>(2);
    EXPECT_NEAR(p1.at<double>(1) / p1.at<double>(2), p2.at<double>(1) / p2.at<double>(2),
                kRowTolPx);
    EXPECT_NEAR(p1.at<double>(0) / p1.at<double>(2) - p2.at<double>(0) / p2.at<double>(2),
                kRectifiedFocalPx * kBaselineM / zM, kRowTolPx);
}

TEST(CameraInfo, BadFilesAreRefusedNamingFileAndKey) {
    test::TempDir dir;
    const std::string file = (dir.path() / "bad.yaml").string();
    const std::string good = rosLeft();
    const struct {
        const char* what;
        std::string text;
        const char* key;
    } cases[] = {
        {"missing key", good.substr(0, good.find("projection_matrix:")), "'projection_matrix'"},
        {"missing image size", replaceFirst(good, "image_height: 480\n", ""), "'image_height'"},
        {"NaN", replaceFirst(good, "512.340000", ".nan"), "'camera_matrix'"},
        {"text number", replaceFirst(good, "512.340000", "fx"), "'camera_matrix'"},
        {"wrong rows", replaceFirst(good, "rows: 3\n  cols: 3", "rows: 2\n  cols: 3"),
         "'camera_matrix'"},
        {"wrong cols", replaceFirst(good, "rows: 1\n  cols: 5", "rows: 1\n  cols: 4"),
         "'distortion_coefficients'"},
        {"short data", replaceFirst(good, "-0.352100, ", ""), "'distortion_coefficients'"},
        {"unknown model", replaceFirst(good, "plumb_bob", "equidistant"), "'distortion_model'"},
        {"not a rotation", replaceFirst(good, "0.999950, 0.000000, 0.010000", "0.5, 0.0, 0.01"),
         "'rectification_matrix'"},
        {"bad projection",
         replaceFirst(good, "0.000000, 0.000000, 1.000000, 0.000000]", "0, 0, 2, 0]"),
         "'projection_matrix'"},
        {"zero focal", replaceFirst(good, "512.340000", "0.0"), "'camera_matrix'"},
    };
    for (const auto& c : cases) {
        const std::string sut = readError(dir, c.text);

        EXPECT_NE(sut.find(file), std::string::npos) << c.what << ": " << sut;
        EXPECT_NE(sut.find(c.key), std::string::npos) << c.what << ": " << sut;
    }
}

TEST(CameraInfo, MismatchedImageSizesAreRefusedNamingFileAndKey) {
    RosPairFiles files;
    ASSERT_TRUE(readRosPair(files, rosLeft(),
                            replaceFirst(rosRight(), "image_width: 640", "image_width: 800")));

    auto sut = stereoFromCameraInfo(files.left, files.right, files.leftFile, files.rightFile);

    ASSERT_FALSE(sut);
    EXPECT_NE(sut.error().message.find(files.rightFile.string() + ": key 'image_width'"),
              std::string::npos)
        << sut.error().message;
    EXPECT_NE(sut.error().message.find(files.leftFile.string()), std::string::npos);
}

TEST(CameraInfo, SwappedFilesAreRefused) {
    RosPairFiles files;
    ASSERT_TRUE(readRosPair(files, rosLeft(), rosRight()));

    auto sut = stereoFromCameraInfo(files.right, files.left, files.rightFile, files.leftFile);

    ASSERT_FALSE(sut);
    EXPECT_NE(sut.error().message.find(files.rightFile.string() + ": key 'projection_matrix'"),
              std::string::npos)
        << sut.error().message;
}

TEST(CameraInfo, StereoPairFilePassesCanopydsLoader) {
    test::TempDir dir;
    const StereoPair pair = bumblebeePair(5);
    const auto file = dir.path() / "stereo.yaml";

    ASSERT_TRUE(writeStereoPair(pair, file));

    auto loaded = service::parseStereoCalibration(test::readFile(file), file, kWidthPx, kHeightPx);
    ASSERT_TRUE(loaded) << loaded.error().message;
    EXPECT_LT(maxDiff(loaded->T, pair.T), kRoundTripTol);
    auto sut = readStereoPair(file);
    ASSERT_TRUE(sut) << sut.error().message;
    EXPECT_LT(maxPairDiff(pair, *sut), kRoundTripTol);
}

int runTool(const std::vector<std::string>& args, const std::filesystem::path& log) {
    std::vector<std::string> argv{test::binPath("canopy-calibrate")};
    argv.insert(argv.end(), args.begin(), args.end());
    test::ChildProcess tool(argv, {}, log);
    if (!tool.spawned()) return -1;
    return tool.waitExit(kToolTimeoutNs);
}

TEST(CameraInfo, ToolConvertsBothWays) {
    test::TempDir dir;
    const StereoPair pair = bumblebeePair(5);
    const auto stereo = dir.path() / "stereo.yaml";
    const auto rosDir = dir.path() / "ros";
    const auto back = dir.path() / "back.yaml";
    const auto log = dir.path() / "log.txt";
    ASSERT_TRUE(writeStereoPair(pair, stereo));

    ASSERT_EQ(runTool({"--to-camera-info", stereo, "--output-dir", rosDir}, log), 0)
        << test::readFile(log);
    ASSERT_EQ(runTool({"--from-camera-info", rosDir / "left.yaml", rosDir / "right.yaml",
                       "--output", back},
                      log),
              0)
        << test::readFile(log);

    auto sut = service::parseStereoCalibration(test::readFile(back), back, kWidthPx, kHeightPx);
    ASSERT_TRUE(sut) << sut.error().message;
    EXPECT_LT(maxDiff(sut->R, pair.R), kRoundTripTol);
    EXPECT_LT(maxDiff(sut->T, pair.T), kRoundTripTol);
    EXPECT_NE(test::readFile(log).find("baseline 0.1200 m"), std::string::npos)
        << test::readFile(log);
}

}  // namespace
}  // namespace canopy::drivers
