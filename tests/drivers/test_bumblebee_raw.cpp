// Bumblebee2 RAW16 conversions: interleave/deinterlace, Bayer mosaic/debayer
// (OpenCV code mapping), embedded frame info, and canopy-sim's raw output.
#include <array>
#include <filesystem>
#include <fstream>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "canopy/drivers/bumblebee_raw.h"
#include "canopy/sim/renderer.h"
#include "canopy/sim/sim_sequence.h"

namespace canopy::drivers {
namespace {

constexpr std::array<BayerPattern, 4> kPatterns = {BayerPattern::kRggb, BayerPattern::kGbrg,
                                                   BayerPattern::kGrbg, BayerPattern::kBggr};
constexpr uint8_t kRed = 200;
constexpr uint8_t kGreen = 100;
constexpr uint8_t kBlue = 50;
constexpr int kTileImagePx = 8;

cv::Mat patternedBytes(int rows, int cols, int seed) {
    cv::Mat m(rows, cols, CV_8UC1);
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c)
            m.at<uint8_t>(r, c) = static_cast<uint8_t>((r * 31 + c * 7 + seed) & 0xFF);
    }
    return m;
}

TEST(BumblebeeRaw, HandMadeRggbTileDebayersToItsColours) {
    // Arrange: R G / G B tile written by hand, as the sensor delivers it.
    cv::Mat bayer(kTileImagePx, kTileImagePx, CV_8UC1);
    for (int r = 0; r < kTileImagePx; ++r) {
        for (int c = 0; c < kTileImagePx; ++c) {
            const bool evenRow = r % 2 == 0;
            const bool evenCol = c % 2 == 0;
            bayer.at<uint8_t>(r, c) =
                evenRow ? (evenCol ? kRed : kGreen) : (evenCol ? kGreen : kBlue);
        }
    }
    cv::Mat sut;
    // Act
    ASSERT_EQ(debayer(bayer, BayerPattern::kRggb, sut), FrameStatus::kOk);
    // Assert: interior pixels (border handling aside) are exactly the colour.
    const int mid = kTileImagePx / 2;
    const cv::Vec3b px = sut.at<cv::Vec3b>(mid, mid);
    EXPECT_EQ(px[0], kBlue);
    EXPECT_EQ(px[1], kGreen);
    EXPECT_EQ(px[2], kRed);
}

TEST(BumblebeeRaw, MosaicThenDebayerKeepsUniformColourForEveryPattern) {
    const cv::Mat bgr(kTileImagePx, kTileImagePx, CV_8UC3, cv::Scalar(kBlue, kGreen, kRed));
    for (const BayerPattern pattern : kPatterns) {
        cv::Mat bayer, sut;
        ASSERT_EQ(mosaic(bgr, pattern, bayer), FrameStatus::kOk);
        ASSERT_EQ(debayer(bayer, pattern, sut), FrameStatus::kOk);
        const cv::Rect interior(2, 2, kTileImagePx - 4, kTileImagePx - 4);
        cv::Mat diff;
        cv::absdiff(sut(interior), bgr(interior), diff);
        EXPECT_EQ(cv::norm(diff, cv::NORM_INF), 0.0) << toString(pattern);
    }
}

TEST(BumblebeeRaw, MosaicPlacesTheNamedChannelTopLeft) {
    const cv::Mat bgr(2, 2, CV_8UC3, cv::Scalar(kBlue, kGreen, kRed));
    const std::array<uint8_t, 4> expectedTopLeft = {kRed, kGreen, kGreen, kBlue};
    for (size_t i = 0; i < kPatterns.size(); ++i) {
        cv::Mat sut;
        ASSERT_EQ(mosaic(bgr, kPatterns[i], sut), FrameStatus::kOk);
        EXPECT_EQ(sut.at<uint8_t>(0, 0), expectedTopLeft[i]) << toString(kPatterns[i]);
    }
}

TEST(BumblebeeRaw, InterleaveThenDeinterlaceIsExactForBothOrders) {
    constexpr int kRows = 6;
    constexpr int kCols = 10;
    const cv::Mat left = patternedBytes(kRows, kCols, 1);
    const cv::Mat right = patternedBytes(kRows, kCols, 101);
    for (const StereoOrder order : {StereoOrder::kLeftFirst, StereoOrder::kRightFirst}) {
        cv::Mat raw, sutLeft, sutRight;
        ASSERT_EQ(interleaveStereo(left, right, order, raw), FrameStatus::kOk);
        ASSERT_EQ(raw.total() * raw.elemSize(), rawStereoFrameBytes(kCols, kRows));
        ASSERT_EQ(deinterlaceStereo(raw.ptr<uint8_t>(0), kCols, kRows, order, sutLeft, sutRight),
                  FrameStatus::kOk);
        EXPECT_EQ(cv::norm(sutLeft, left, cv::NORM_INF), 0.0) << toString(order);
        EXPECT_EQ(cv::norm(sutRight, right, cv::NORM_INF), 0.0) << toString(order);
    }
}

TEST(BumblebeeRaw, RightFirstPutsTheRightImageInEvenBytes) {
    const cv::Mat left(1, 2, CV_8UC1, cv::Scalar(kRed));
    const cv::Mat right(1, 2, CV_8UC1, cv::Scalar(kBlue));
    cv::Mat sut;
    ASSERT_EQ(interleaveStereo(left, right, StereoOrder::kRightFirst, sut), FrameStatus::kOk);
    const uint8_t* bytes = sut.ptr<uint8_t>(0);
    EXPECT_EQ(bytes[0], kBlue);
    EXPECT_EQ(bytes[1], kRed);
    EXPECT_EQ(bytes[2], kBlue);
}

TEST(BumblebeeRaw, DeinterlaceReusesPreallocatedOutputs) {
    constexpr int kRows = 4;
    constexpr int kCols = 4;
    const std::vector<uint8_t> raw(rawStereoFrameBytes(kCols, kRows), 7);
    cv::Mat left(kRows, kCols, CV_8UC1), right(kRows, kCols, CV_8UC1);
    const uint8_t* leftData = left.data;
    const uint8_t* rightData = right.data;
    ASSERT_EQ(deinterlaceStereo(raw.data(), kCols, kRows, StereoOrder::kLeftFirst, left, right),
              FrameStatus::kOk);
    EXPECT_EQ(left.data, leftData);
    EXPECT_EQ(right.data, rightData);
}

TEST(BumblebeeRaw, RejectsMismatchedSizes) {
    const cv::Mat left(4, 4, CV_8UC1, cv::Scalar(0));
    const cv::Mat right(4, 6, CV_8UC1, cv::Scalar(0));
    cv::Mat raw;
    EXPECT_EQ(interleaveStereo(left, right, StereoOrder::kLeftFirst, raw), FrameStatus::kBadInput);
    EXPECT_EQ(deinterlaceStereo(nullptr, 4, 4, StereoOrder::kLeftFirst, raw, raw),
              FrameStatus::kBadInput);
}

TEST(BumblebeeRaw, ParsesPatternNamesOrdersAndRegisterValues) {
    EXPECT_EQ(parseBayerPattern("GBRG").value(), BayerPattern::kGbrg);
    EXPECT_FALSE(parseBayerPattern("RGBG").ok());
    EXPECT_EQ(parseStereoOrder("right-first").value(), StereoOrder::kRightFirst);
    EXPECT_FALSE(parseStereoOrder("left").ok());
    constexpr uint32_t kRggbRegister = 0x52474742U;
    constexpr uint32_t kMonoRegister = 0x59595959U;
    EXPECT_EQ(bayerPatternFromRegister(kRggbRegister).value(), BayerPattern::kRggb);
    EXPECT_FALSE(bayerPatternFromRegister(kMonoRegister).ok());
}

TEST(BumblebeeRaw, FrameInfoRoundTripsCounterAndTimestamp) {
    constexpr int64_t kCaptureUs = 123'456'789;  // inside the first 128 s cycle
    constexpr uint32_t kCounter = 0xA1B2C3D4U;
    constexpr double kTickUs = 1.0 / 24.576;
    std::vector<uint8_t> raw(rawStereoFrameBytes(4, 2), 0);
    const EmbeddedFrameInfo written{cycleTimeFromUs(kCaptureUs), kCounter};
    ASSERT_EQ(embedFrameInfo(written, raw.data(), raw.size()), FrameStatus::kOk);
    EmbeddedFrameInfo sut;
    ASSERT_EQ(readFrameInfo(raw.data(), raw.size(), sut), FrameStatus::kOk);
    EXPECT_EQ(sut.frameCounter, kCounter);
    EXPECT_EQ(raw[4], 0xA1);  // big-endian counter in bytes 4..7
    EXPECT_NEAR(cycleTimeToUs(sut.cycleTime), static_cast<double>(kCaptureUs), kTickUs);
}

TEST(BumblebeeRaw, CycleTimeDeltaHandlesTheWrap) {
    constexpr int64_t kWrapUs = 128'000'000;
    constexpr int64_t kHalfPeriodUs = 33'333;
    constexpr double kTickUs = 1.0 / 24.576;
    const uint32_t before = cycleTimeFromUs(kWrapUs - kHalfPeriodUs);
    const uint32_t after = cycleTimeFromUs(kWrapUs + kHalfPeriodUs);
    EXPECT_LT(cycleTimeToUs(after), cycleTimeToUs(before));  // the counter did wrap
    EXPECT_NEAR(cycleTimeDeltaUs(after, before), static_cast<double>(2 * kHalfPeriodUs),
                2 * kTickUs);
}

class SimRawOutput : public ::testing::Test {
  protected:
    static constexpr int kWidthPx = 160;
    static constexpr int kHeightPx = 120;
    sim::SimConfig config() const {
        sim::SimConfig c;
        c.preset = "moderate";
        c.seed = 5;
        c.widthPx = kWidthPx;
        c.heightPx = kHeightPx;
        return c;
    }
};

TEST_F(SimRawOutput, MosaicThenDebayerReproducesTheRenderedPair) {
    // Bilinear demosaicing of a textured scene: small mean error, stated here.
    constexpr double kMaxMeanAbsError = 8.0;
    auto renderer = sim::Renderer::create(config());
    ASSERT_TRUE(renderer.ok()) << renderer.error().message;
    sim::RenderedFrame frame;
    renderer->render(0, frame);
    cv::Mat leftBayer, rightBayer, raw, sutLeftBayer, sutRightBayer, sutLeft, sutRight;
    ASSERT_EQ(mosaic(frame.left, BayerPattern::kGbrg, leftBayer), FrameStatus::kOk);
    ASSERT_EQ(mosaic(frame.right, BayerPattern::kGbrg, rightBayer), FrameStatus::kOk);
    ASSERT_EQ(interleaveStereo(leftBayer, rightBayer, StereoOrder::kRightFirst, raw),
              FrameStatus::kOk);
    ASSERT_EQ(deinterlaceStereo(raw.ptr<uint8_t>(0), kWidthPx, kHeightPx, StereoOrder::kRightFirst,
                                sutLeftBayer, sutRightBayer),
              FrameStatus::kOk);
    ASSERT_EQ(debayer(sutLeftBayer, BayerPattern::kGbrg, sutLeft), FrameStatus::kOk);
    ASSERT_EQ(debayer(sutRightBayer, BayerPattern::kGbrg, sutRight), FrameStatus::kOk);
    const double errLeft =
        cv::norm(sutLeft, frame.left, cv::NORM_L1) / static_cast<double>(frame.left.total() * 3);
    const double errRight =
        cv::norm(sutRight, frame.right, cv::NORM_L1) / static_cast<double>(frame.right.total() * 3);
    std::printf("mosaic->debayer mean abs error: left %.2f right %.2f (8-bit levels)\n", errLeft,
                errRight);
    EXPECT_LT(errLeft, kMaxMeanAbsError);
    EXPECT_LT(errRight, kMaxMeanAbsError);
}

TEST_F(SimRawOutput, WrittenSequenceReadsBackAndRawFramesCarryTheirCounter) {
    constexpr int kFrames = 2;
    const auto dir =
        std::filesystem::temp_directory_path() / ("canopy_sim_raw_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    auto renderer = sim::Renderer::create(config());
    ASSERT_TRUE(renderer.ok());
    sim::RawOutputOptions options;
    options.enabled = true;
    options.frameInfo = true;
    options.order = StereoOrder::kLeftFirst;
    const Status written = sim::writeSimSequence(renderer.value(), kFrames, dir, options);
    ASSERT_TRUE(written.ok()) << written.error().message;
    for (int i = 0; i < kFrames; ++i) {
        std::ifstream in(sim::rawFramePath(dir, i), std::ios::binary);
        std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
        ASSERT_EQ(bytes.size(), rawStereoFrameBytes(kWidthPx, kHeightPx));
        EmbeddedFrameInfo sut;
        ASSERT_EQ(readFrameInfo(bytes.data(), bytes.size(), sut), FrameStatus::kOk);
        EXPECT_EQ(sut.frameCounter, static_cast<uint32_t>(i));
    }
    auto sequence = readSequenceInfo(dir);  // the terrain-sequence/1 part reads back
    ASSERT_TRUE(sequence.ok()) << sequence.error().message;
    EXPECT_EQ(sequence->frameCount, kFrames);
    auto stamps = readTimestamps(dir);
    ASSERT_TRUE(stamps.ok());
    EXPECT_EQ(stamps->size(), static_cast<size_t>(kFrames));
    EXPECT_TRUE(
        readFrameImage(framePath(dir, SequenceStream::kDisparity, 1), kWidthPx, kHeightPx, CV_16UC1)
            .ok());
    cv::FileStorage info((dir / "raw" / "raw.yaml").string(), cv::FileStorage::READ);
    ASSERT_TRUE(info.isOpened());
    EXPECT_EQ(static_cast<int>(info["width"]), kWidthPx);
    EXPECT_EQ(static_cast<std::string>(info["image_order"]), "left-first");
    EXPECT_EQ(static_cast<int>(info["frame_info"]), 1);
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace canopy::drivers
