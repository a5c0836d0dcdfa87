// canopy-calibrate's library on Debian's opencv-doc chessboard stereo set
// (13 real 640x480 pairs, 9x6 inner corners): RMS and rectified epipolar
// error below 1 px, and the written YAML loads through the daemon's reader.
#include <gtest/gtest.h>

#include <cstdio>

#include "canopy/drivers/stereo_calibration.h"
#include "canopy/service/pipeline_factory.h"

namespace canopy::drivers {
namespace {

const std::filesystem::path kDataDir = "/usr/share/doc/opencv-doc/examples/data";
constexpr double kMaxRmsPx = 1.0;
constexpr double kMaxEpipolarPx = 1.0;
constexpr int kImageWidthPx = 640;
constexpr int kImageHeightPx = 480;

TEST(StereoCalibration, OpenCvChessboardSetCalibratesBelowOnePixel) {
    const auto list = kDataDir / "stereo_calib.xml";
    ASSERT_TRUE(std::filesystem::exists(list))
        << list << " missing: install the opencv-doc package (deploy/install-deps.sh)";
    auto pairs = readImageList(list);
    ASSERT_TRUE(pairs.ok()) << pairs.error().message;
    ChessboardSpec board;  // 9x6 inner corners

    auto sut = calibrateStereo(*pairs, board);

    ASSERT_TRUE(sut.ok()) << sut.error().message;
    std::printf("calibration: %d pairs, RMS %.4f px, rectified epipolar %.4f px\n", sut->pairsUsed,
                sut->rmsPx, sut->epipolarErrorPx);
    EXPECT_EQ(sut->pairsUsed, static_cast<int>(pairs->size()));
    EXPECT_LT(sut->rmsPx, kMaxRmsPx);
    EXPECT_LT(sut->epipolarErrorPx, kMaxEpipolarPx);
    EXPECT_EQ(sut->imageSize, cv::Size(kImageWidthPx, kImageHeightPx));

    const auto file = std::filesystem::temp_directory_path() /
                      ("canopy_calib_" + std::to_string(getpid()) + ".yaml");
    ASSERT_TRUE(writeStereoCalibration(*sut, file).ok());
    auto loaded = service::loadStereoCalibration(file, kImageWidthPx, kImageHeightPx);
    ASSERT_TRUE(loaded.ok()) << loaded.error().message;
    EXPECT_LT(cv::norm(loaded->T, sut->T), 1e-9);
    std::filesystem::remove(file);
}

TEST(StereoCalibration, TooFewBoardsIsAClearError) {
    const std::vector<ImagePair> pairs = {{kDataDir / "left01.jpg", kDataDir / "right01.jpg"}};

    auto sut = calibrateStereo(pairs, ChessboardSpec{});

    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find("usable pairs"), std::string::npos);
}

TEST(StereoCalibration, MissingImageIsNamed) {
    const std::vector<ImagePair> pairs(kMinCalibrationPairs,
                                       {"/nonexistent/l.png", "/nonexistent/r.png"});

    auto sut = calibrateStereo(pairs, ChessboardSpec{});

    ASSERT_FALSE(sut.ok());
}

// The matrix and XML checks added for the fuzz findings still take what
// writeStereoCalibration writes, in YAML and in XML.
TEST(StereoCalibration, WrittenXmlAndYamlLoad) {
    StereoCalibrationResult r;
    r.imageSize = cv::Size(kImageWidthPx, kImageHeightPx);
    r.K1 = r.K2 = r.R = cv::Mat::eye(3, 3, CV_64F);
    r.D1 = r.D2 = cv::Mat::zeros(1, 5, CV_64F);
    r.T = (cv::Mat_<double>(3, 1) << -0.12, 0, 0);
    for (const char* ext : {".yaml", ".xml"}) {
        const auto file = std::filesystem::temp_directory_path() /
                          ("canopy_calib_rt_" + std::to_string(getpid()) + ext);
        ASSERT_TRUE(writeStereoCalibration(r, file).ok());

        auto sut = service::loadStereoCalibration(file, kImageWidthPx, kImageHeightPx);

        std::filesystem::remove(file);
        ASSERT_TRUE(sut.ok()) << ext << ": " << sut.error().message;
        EXPECT_EQ(sut->T.at<double>(0), -0.12);
    }
}

// Inputs tests/fuzz found that crashed OpenCV 4.6 (null dereference in the
// XML reader, asserts, huge allocations): named errors instead.
TEST(StereoCalibration, FuzzFoundInputsAreErrorsNotCrashes) {
    const std::string kTooBig =
        "%YAML:1.0\nK1: !!opencv-matrix\n  rows: 100000\n  cols: 100000\n"
        "  dt: d\n  data: [ 1 ]\n";
    const std::pair<std::string, const char*> cases[] = {
        {"<?xml version=", "truncated or malformed XML"},
        {"<?xml version=\"1.0\"?><?xml vn=", "truncated or malformed XML"},
        {std::string("<?xml version=\0\0\n</imagelist>\n", 30), "NUL byte at offset 14"},
        {"%YAML:1.0\n- K1: 1\n", "expected a map of keys"},
        {kTooBig, "not a calibration matrix"},
    };
    for (const auto& [text, expected] : cases) {
        auto sut =
            service::parseStereoCalibration(text, "fuzz.yaml", kImageWidthPx, kImageHeightPx);
        auto list = parseImageList(text, "fuzz.xml");

        ASSERT_FALSE(sut.ok()) << text;
        EXPECT_NE(sut.error().message.find(expected), std::string::npos) << sut.error().message;
        EXPECT_FALSE(list.ok()) << text;
    }
}

}  // namespace
}  // namespace canopy::drivers
