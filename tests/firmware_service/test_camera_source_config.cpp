// The daemon's [source.camera] keys and makeSource() for kind = "sim" and
// "dc1394": parsing, errors naming the key, and a sim camera made from a
// canopy-sim --raw folder written at test time, delivering frames whose
// pixels match the folder's rendered left/right PNGs.
#include <gtest/gtest.h>

#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "canopy/common/clock.h"
#include "canopy/drivers/sequence.h"
#include "canopy/service/config.h"
#include "canopy/service/pipeline_factory.h"
#include "canopy/sim/sim_sequence.h"

namespace canopy::service {
namespace {

constexpr int kWidthPx = 96;
constexpr int kHeightPx = 64;
constexpr int kFrames = 2;
constexpr int64_t kReadTimeoutNs = 2 * kNsPerS;
constexpr double kDemosaicToleranceLevels = 12.0;

std::filesystem::path writeRawSequence() {
    const auto dir = std::filesystem::temp_directory_path() /
                     ("canopy_camera_config_" + std::to_string(getpid()));
    std::filesystem::remove_all(dir);
    sim::SimConfig config;
    config.preset = "simple";
    config.seed = 4;
    config.widthPx = kWidthPx;
    config.heightPx = kHeightPx;
    auto renderer = sim::Renderer::create(config);
    EXPECT_TRUE(renderer.ok());
    sim::RawOutputOptions raw;
    raw.enabled = true;
    raw.frameInfo = true;
    EXPECT_TRUE(sim::writeSimSequence(*renderer, kFrames, dir, raw).ok());
    return dir;
}

std::string simConfigText(const std::filesystem::path& dir, const std::string& extra) {
    return "[camera]\nimage_width = " + std::to_string(kWidthPx) +
           "\nimage_height = " + std::to_string(kHeightPx) +
           "\n[source]\nkind = \"sim\"\n[source.camera]\nsim_path = \"" + dir.string() +
           "\"\nfps = 30.0\ndma_buffers = 3\n" + extra;
}

TEST(CameraSourceConfig, ParsesEveryCameraKey) {
    const std::string text = simConfigText("/x", R"(guid = "0x00b09d0100c0ffee"
polarizer_0deg_side = "right"
image_order = "right-first"
byte_order = "swapped"
frame_info = false
gain_mode = "one-push"
gain_db = 3.5
shutter_mode = "manual"
shutter_ms = 7.5
shutter_raw = 300
lost_after_ms = 400
max_consecutive_faults = 7
bandwidth_retries = 2
backoff_initial_ms = 5
backoff_max_ms = 50
recovery_timeout_ms = 2000
sim_max_frames = 3
auto_exposure = true
ae_meter_side = "polarized"
ae_target_level = 90.0
ae_max_shutter_ms = 20.0
ae_region_y0 = 0.6
)");

    auto sut = parseConfig(text, "cam.toml");

    ASSERT_TRUE(sut.ok()) << sut.error().message;
    const drivers::Bumblebee2Config& b = sut->camera.bumblebee;
    EXPECT_EQ(sut->sourceKind, SourceKind::kSim);
    EXPECT_EQ(b.guid, 0x00B09D0100C0FFEEULL);
    EXPECT_EQ(b.widthPx, kWidthPx);
    EXPECT_DOUBLE_EQ(b.fps, 30.0);
    EXPECT_EQ(b.dmaBuffers, 3);
    EXPECT_FALSE(b.polarizer0degLeft);
    EXPECT_EQ(b.imageOrder, drivers::StereoOrder::kRightFirst);
    EXPECT_EQ(b.byteOrder, 0x80000000U);
    EXPECT_FALSE(b.frameInfo);
    EXPECT_EQ(b.exposure.gain.mode, drivers::FeatureMode::kOnePush);
    EXPECT_FLOAT_EQ(b.exposure.gain.value, 3.5F);
    EXPECT_FLOAT_EQ(b.exposure.shutter.value, 7.5F);
    EXPECT_EQ(b.exposure.shutter.raw, 300);
    EXPECT_EQ(b.lostAfterMs, 400);
    EXPECT_EQ(b.maxConsecutiveFaults, 7);
    EXPECT_EQ(b.bandwidthRetries, 2);
    EXPECT_EQ(b.recoveryTimeoutMs, 2000);
    EXPECT_EQ(sut->camera.simMaxFrames, 3);
    EXPECT_TRUE(b.autoExposure.enabled);
    EXPECT_FALSE(b.autoExposure.meterReference);
    EXPECT_DOUBLE_EQ(b.autoExposure.targetLevel, 90.0);
    EXPECT_FLOAT_EQ(b.autoExposure.maxShutterMs, 20.0F);
    EXPECT_DOUBLE_EQ(b.autoExposure.regionY0, 0.6);
}

TEST(CameraSourceConfig, BadValuesNameTheKey) {
    auto sut =
        parseConfig(simConfigText("/x", "polarizer_0deg_side = \"up\"\nguid = \"zz\"\nbogus = 1\n"),
                    "cam.toml");

    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find("source.camera.polarizer_0deg_side"), std::string::npos);
    EXPECT_NE(sut.error().message.find("source.camera.guid"), std::string::npos);
    EXPECT_NE(sut.error().message.find("source.camera.bogus': unknown key"), std::string::npos);
}

TEST(CameraSourceConfig, ExposureChangeIsLiveOtherCameraKeysNeedRestart) {
    auto a = parseConfig(simConfigText("/x", ""), "a.toml");
    auto exposure =
        parseConfig(simConfigText("/x",
                                  "shutter_ms = 3.0\ngain_mode = \"auto\"\nauto_exposure = true\n"
                                  "ae_max_gain_db = 6.0\nae_region_x0 = 0.1\nae_meter_side = "
                                  "\"polarized\"\n"),
                    "b.toml");
    auto other = parseConfig(simConfigText("/x", "max_consecutive_faults = 7\n"), "c.toml");
    ASSERT_TRUE(a.ok() && exposure.ok() && other.ok());

    EXPECT_EQ(keysNeedingRestart(*a, *exposure), "");
    EXPECT_TRUE(cameraExposureChanged(*a, *exposure));
    EXPECT_FLOAT_EQ(cameraExposure(*exposure).exposure.shutter.value, 3.0F);
    EXPECT_EQ(keysNeedingRestart(*a, *other), "source.camera.max_consecutive_faults");
    EXPECT_FALSE(cameraExposureChanged(*a, *other));
}

TEST(CameraSourceConfig, SimWithoutPathIsAnError) {
    auto config = parseConfig("[source]\nkind = \"sim\"\n", "cam.toml");
    ASSERT_TRUE(config.ok());

    auto sut = makeSource(*config);

    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find("source.camera.sim_path"), std::string::npos);
}

TEST(CameraSourceConfig, Dc1394WithoutCalibrationIsAnError) {
    auto config = parseConfig("[source]\nkind = \"dc1394\"\n", "cam.toml");
    ASSERT_TRUE(config.ok());

    auto sut = makeSource(*config);

    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find("perception.calibration_file"), std::string::npos);
}

TEST(CameraSourceConfig, SimSourceDeliversTheRenderedFrames) {
    const auto dir = writeRawSequence();
    auto config = parseConfig(simConfigText(dir, ""), "cam.toml");
    ASSERT_TRUE(config.ok()) << config.error().message;
    auto made = makeSource(*config);
    ASSERT_TRUE(made.ok()) << made.error().message;
    drivers::FrameSource& sut = *made.value();
    drivers::StereoFrame frame;
    frame.allocate(kWidthPx, kHeightPx);
    ASSERT_TRUE(sut.start().ok());

    FrameStatus st = FrameStatus::kTimeout;
    for (int i = 0; i < 3 && st != FrameStatus::kOk; ++i) st = sut.read(frame, kReadTimeoutNs);
    sut.stop();

    ASSERT_EQ(st, FrameStatus::kOk);
    EXPECT_STREQ(sut.kind(), "sim");
    EXPECT_TRUE(sut.geometry().rectified);
    EXPECT_GT(sut.geometry().focalPx, 0.0);
    // The sim serves scene frame (tick % frames); which one came first depends
    // on timing, so accept the best-matching frame of the folder.
    double best = 1e9;
    for (int f = 0; f < kFrames; ++f) {
        const cv::Mat left =
            cv::imread(drivers::framePath(dir, drivers::SequenceStream::kLeft, f).string());
        best = std::min(
            best, cv::norm(frame.left, left, cv::NORM_L1) / static_cast<double>(left.total() * 3));
    }
    EXPECT_LT(best, kDemosaicToleranceLevels);
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace canopy::service
