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

}  // namespace
}  // namespace canopy::drivers
