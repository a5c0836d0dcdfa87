// ReplaySource against hand-made sequences, including broken files.
#include <gtest/gtest.h>

#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "../firmware_service/process_harness.h"
#include "canopy/common/clock.h"
#include "canopy/drivers/opencv_text.h"
#include "canopy/drivers/replay_source.h"
#include "canopy/drivers/sequence.h"

namespace canopy::drivers {
namespace {

constexpr int kWidthPx = 64;
constexpr int kHeightPx = 48;
constexpr int64_t kTimeoutNs = 2 * kNsPerS;

SequenceInfo smallInfo(int frames, double fps) {
    SequenceInfo info;
    info.imageWidthPx = kWidthPx;
    info.imageHeightPx = kHeightPx;
    info.fps = fps;
    info.focalPx = 50.0;
    info.cxPx = kWidthPx / 2.0;
    info.cyPx = kHeightPx / 2.0;
    info.baselineM = 0.12;
    info.mountHeightM = 1.3;
    info.mountPitchDeg = -15.0;
    info.polarizerLeftDeg = 90.0;  // right lens is the 0 deg reference here
    info.polarizerRightDeg = 0.0;
    info.frameCount = frames;
    return info;
}

// Frame f is filled with grey level f*10 so the test can tell frames apart.
void writeFrames(const std::filesystem::path& dir, int frames) {
    for (int f = 0; f < frames; ++f) {
        const cv::Mat img(kHeightPx, kWidthPx, CV_8UC3, cv::Scalar::all(f * 10));
        cv::imwrite(framePath(dir, SequenceStream::kLeft, f).string(), img);
        cv::imwrite(framePath(dir, SequenceStream::kRight, f).string(), img);
    }
}

std::vector<int64_t> drain(ReplaySource& sut, StereoFrame& frame) {
    std::vector<int64_t> indices;
    for (;;) {
        const FrameStatus st = sut.read(frame, kTimeoutNs);
        if (st == FrameStatus::kEndOfStream) break;
        EXPECT_EQ(st, FrameStatus::kOk);
        if (st != FrameStatus::kOk) break;
        indices.push_back(frame.sourceIndex);
    }
    return indices;
}

TEST(ReplaySource, DeliversEveryFrameInOrderThenEnds) {
    test::TempDir dir;
    constexpr int kFrames = 6;
    ASSERT_TRUE(writeSequenceInfo(dir.path(), smallInfo(kFrames, 15.0)).ok());
    writeFrames(dir.path(), kFrames);
    ReplayConfig cfg{dir.path(), ReplayPacing::kAsFastAsConsumed, false};
    auto sut = ReplaySource::create(cfg);
    ASSERT_TRUE(sut.ok()) << sut.error().message;
    ASSERT_TRUE((*sut)->start().ok());
    StereoFrame frame;
    frame.allocate(kWidthPx, kHeightPx);
    const auto indices = drain(**sut, frame);
    EXPECT_EQ(indices, (std::vector<int64_t>{0, 1, 2, 3, 4, 5}));
    EXPECT_FALSE(frame.referenceIsLeft);  // polarizer_right_deg = 0
    EXPECT_EQ(frame.left.at<cv::Vec3b>(0, 0)[0], 50);
    EXPECT_EQ((*sut)->state(), SourceState::kEnded);
    EXPECT_EQ((*sut)->counters().faults.load(), 0u);
}

TEST(ReplaySource, BrokenFilesAreCountedSkippedAndReplayGoesOn) {
    test::TempDir dir;
    constexpr int kFrames = 6;
    ASSERT_TRUE(writeSequenceInfo(dir.path(), smallInfo(kFrames, 200.0)).ok());
    writeFrames(dir.path(), kFrames);
    std::filesystem::remove(framePath(dir.path(), SequenceStream::kLeft, 1));        // missing
    test::writeFile(framePath(dir.path(), SequenceStream::kRight, 2), "not a png");  // corrupt
    cv::imwrite(framePath(dir.path(), SequenceStream::kLeft, 3).string(),
                cv::Mat(kHeightPx / 2, kWidthPx, CV_8UC3, cv::Scalar::all(1)));  // mis-sized
    ReplayConfig cfg{dir.path(), ReplayPacing::kAsFastAsConsumed, false};
    auto sut = ReplaySource::create(cfg);
    ASSERT_TRUE(sut.ok()) << sut.error().message;
    ASSERT_TRUE((*sut)->start().ok());
    StereoFrame frame;
    frame.allocate(kWidthPx, kHeightPx);
    const auto indices = drain(**sut, frame);
    EXPECT_EQ(indices, (std::vector<int64_t>{0, 4, 5}));
    EXPECT_EQ((*sut)->counters().faults.load(), 3u);
}

TEST(ReplaySource, LoopsAndStopsAtMaxFrames) {
    test::TempDir dir;
    constexpr int kFrames = 3;
    constexpr int kMaxFrames = 7;
    ASSERT_TRUE(writeSequenceInfo(dir.path(), smallInfo(kFrames, 15.0)).ok());
    writeFrames(dir.path(), kFrames);
    ReplayConfig cfg{dir.path(), ReplayPacing::kAsFastAsConsumed, true};
    cfg.maxFrames = kMaxFrames;
    auto sut = ReplaySource::create(cfg);
    ASSERT_TRUE(sut.ok());
    ASSERT_TRUE((*sut)->start().ok());
    StereoFrame frame;
    frame.allocate(kWidthPx, kHeightPx);
    EXPECT_EQ(drain(**sut, frame), (std::vector<int64_t>{0, 1, 2, 0, 1, 2, 0}));
    EXPECT_EQ(frame.sequence, static_cast<uint64_t>(kMaxFrames - 1));
}

TEST(ReplaySource, RealTimePacingSpacesFramesByThePeriod) {
    test::TempDir dir;
    constexpr int kFrames = 10;
    constexpr double kFps = 100.0;
    ASSERT_TRUE(writeSequenceInfo(dir.path(), smallInfo(kFrames, kFps)).ok());
    writeFrames(dir.path(), kFrames);
    ReplayConfig cfg{dir.path(), ReplayPacing::kRealTime, false};
    auto sut = ReplaySource::create(cfg);
    ASSERT_TRUE(sut.ok());
    ASSERT_TRUE((*sut)->start().ok());
    StereoFrame frame;
    frame.allocate(kWidthPx, kHeightPx);
    ASSERT_EQ((*sut)->read(frame, kTimeoutNs), FrameStatus::kOk);
    const int64_t first = frame.captureMonoNs;
    int delivered = 1;
    while ((*sut)->read(frame, kTimeoutNs) == FrameStatus::kOk) ++delivered;
    const int64_t periodNs = static_cast<int64_t>(kNsPerS / kFps);
    // Pacing never delivers early: n frames span at least (n - 1) periods.
    EXPECT_GE(frame.captureMonoNs - first, (delivered - 1) * periodNs);
    EXPECT_EQ(delivered + static_cast<int>((*sut)->counters().skipped.load()), kFrames);
}

TEST(ReplaySource, CreateNamesTheBadFile) {
    test::TempDir dir;
    auto missing = ReplaySource::create({dir.path() / "nothing"});
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.error().message.find("sequence.yaml"), std::string::npos);

    ASSERT_TRUE(writeSequenceInfo(dir.path(), smallInfo(2, 15.0)).ok());
    ReplayConfig cfg{dir.path()};
    cfg.expectedWidthPx = 640;
    cfg.expectedHeightPx = 480;
    auto wrongSize = ReplaySource::create(cfg);
    ASSERT_FALSE(wrongSize.ok());
    EXPECT_NE(wrongSize.error().message.find("does not match the configured 640x480"),
              std::string::npos)
        << wrongSize.error().message;
}

TEST(Sequence, BadYamlKeysAreNamed) {
    test::TempDir dir;
    std::filesystem::create_directories(dir.path());
    test::writeFile(dir.path() / "sequence.yaml",
                    "%YAML:1.0\n---\nformat: terrain-sequence/1\nimage_width: 64\n");
    auto info = readSequenceInfo(dir.path());
    ASSERT_FALSE(info.ok());
    EXPECT_NE(info.error().message.find("key 'image_height': missing"), std::string::npos)
        << info.error().message;
    test::writeFile(dir.path() / "sequence.yaml", "%YAML:1.0\n---\nformat: other/2\n");
    auto wrongFormat = readSequenceInfo(dir.path());
    ASSERT_FALSE(wrongFormat.ok());
    EXPECT_NE(wrongFormat.error().message.find("expected 'terrain-sequence/1'"), std::string::npos);
}

TEST(Sequence, InfoRoundTrips) {
    test::TempDir dir;
    const SequenceInfo in = smallInfo(5, 12.5);
    ASSERT_TRUE(writeSequenceInfo(dir.path(), in).ok());
    auto out = readSequenceInfo(dir.path());
    ASSERT_TRUE(out.ok()) << out.error().message;
    EXPECT_EQ(out->imageWidthPx, in.imageWidthPx);
    EXPECT_DOUBLE_EQ(out->fps, in.fps);
    EXPECT_DOUBLE_EQ(out->baselineM, in.baselineM);
    EXPECT_EQ(out->frameCount, in.frameCount);
    EXPECT_FALSE(out->referenceIsLeft());
}

TEST(Sequence, DisparityPngRoundTripsWithinQuantisation) {
    cv::Mat d(2, 3, CV_32FC1);
    d.at<float>(0, 0) = 0.0f;
    d.at<float>(0, 1) = 12.34f;
    d.at<float>(0, 2) = -1.0f;
    d.at<float>(1, 0) = 63.9f;
    d.at<float>(1, 1) = 0.001f;  // tiny but valid: must not become "none"
    d.at<float>(1, 2) = std::numeric_limits<float>::quiet_NaN();
    cv::Mat enc;
    cv::Mat dec;
    encodeDisparityPng(d, enc);
    decodeDisparityPng(enc, dec);
    EXPECT_EQ(enc.at<uint16_t>(0, 0), 0);
    EXPECT_NEAR(dec.at<float>(0, 1), 12.34f, 0.5 / kDisparityPngScale);
    EXPECT_EQ(enc.at<uint16_t>(0, 2), 0);
    EXPECT_NEAR(dec.at<float>(1, 0), 63.9f, 0.5 / kDisparityPngScale);
    EXPECT_GT(enc.at<uint16_t>(1, 1), 0);
    EXPECT_EQ(enc.at<uint16_t>(1, 2), 0);
}

TEST(Sequence, TimestampsRejectBadLines) {
    test::TempDir dir;
    std::filesystem::create_directories(dir.path());
    test::writeFile(dir.path() / "timestamps.txt", "0 100\n1 166\n3 200\n");
    auto ts = readTimestamps(dir.path());
    ASSERT_FALSE(ts.ok());
    EXPECT_NE(ts.error().message.find("timestamps.txt:3"), std::string::npos);
}

// A frame whose PNG header claims a huge size is refused before decoding
// (OpenCV would allocate and fill up to 2^30 pixels), and non-PNG is refused.
TEST(Sequence, FrameHeaderIsCheckedBeforeDecoding) {
    std::vector<uint8_t> png;
    ASSERT_TRUE(
        cv::imencode(".png", cv::Mat(kHeightPx, kWidthPx, CV_8UC3, cv::Scalar::all(9)), png));
    ASSERT_TRUE(decodeFrameImage(png, "f.png", kWidthPx, kHeightPx, CV_8UC3).ok());
    png[18] = 0x4E;  // IHDR width 0x00004E20 = 20000 px
    png[19] = 0x20;
    png[22] = 0x4E;  // IHDR height 20000 px
    png[23] = 0x20;
    std::vector<uint8_t> jpeg;
    ASSERT_TRUE(cv::imencode(".jpg", cv::Mat(kHeightPx, kWidthPx, CV_8UC3), jpeg));

    auto huge = decodeFrameImage(png, "f.png", kWidthPx, kHeightPx, CV_8UC3);
    auto notPng = decodeFrameImage(jpeg, "f.png", kWidthPx, kHeightPx, CV_8UC3);

    ASSERT_FALSE(huge.ok());
    EXPECT_NE(huge.error().message.find("f.png: size 20000x20000, expected 64x48"),
              std::string::npos)
        << huge.error().message;
    ASSERT_FALSE(notPng.ok());
    EXPECT_NE(notPng.error().message.find("not a PNG"), std::string::npos);
}

// Inputs tests/fuzz found that crashed the reader (OpenCV 4.6 asserts, null
// dereferences, huge allocations): each must be a named error instead.
TEST(Sequence, FuzzFoundYamlIsAnErrorNotACrash) {
    const std::string kMatrixTooBig =
        "%YAML:1.0\nformat: terrain-sequence/1\nimage_width: 32\nimage_height: 24\nfps: 15\n"
        "rectified: 0\nfocal_px: 400\ncx: 16\ncy: 12\nbaseline_m: 0.1\nmount_height_m: 1\n"
        "mount_pitch_deg: 0\npolarizer_left_deg: 0\npolarizer_right_deg: 90\nframe_count: 1\n"
        "K1: !!opencv-matrix\n  rows: 100000\n  cols: 100000\n  dt: d\n  data: [ 1 ]\n";
    const std::pair<std::string, const char*> cases[] = {
        {"%YAML:1.0\n- format: terrain-sequence/1\n", "expected a map of keys"},
        {std::string("%YAML:1.0\nformat: terrain-\0sequence/1\n", 38), "NUL byte at offset 26"},
        {"<?xml version=", "truncated or malformed XML"},
        {"<?xml version=\"1.0\"?><?xml vn=", "truncated or malformed XML"},
        {kMatrixTooBig, "key 'K1': matrix 100000x100000 is not a calibration matrix"},
        {"%YAML:1.0\nformat: terrain-sequence/1\nimage_width: 1.0e30\n",
         "key 'image_width': out of range"},
        // OpenCV 4.6 never returns from open() on these (document start with text after it).
        {"%YAML:1.\n---%:1\n-\n-", "line 2: text after the YAML document start '---'"},
        {"%YAML:1.0\n--- /:/\ng: -\np", "line 2: text after the YAML document start '---'"},
        // ... nor on this (a first key indented, then a dedent), so text is
        // held to the block YAML that FileStorage writes:
        {"%YAML:1.\n a:]\n2: -\nf", "line 2: the top-level keys must start in column 1"},
        {"%YAML:1.0\nformat: x\nK1: !!opencv-matrix\n   rows: 1\n  cols: 1\n",
         "line 5: indentation that matches no enclosing key"},
        {"%YAML:1.0\nformat: &anchor x\n", "line 2: a value form FileStorage does not write"},
        {"%YAML:1.0\nformat: *alias\n", "line 2: a value form FileStorage does not write"},
        {"%YAML:1.0\nK1: [ 1, 2,\n   3\n", "line 4: a '[' or '{' list is not closed"},
        {"%YAML:1.0\nformat: x\n\tfps: 15\n", "line 3: a tab in the indentation"},
        {"%YAML:1.0\nformat: x\n%YAML:1.0\n", "line 3: a directive other than"},
        {"%YAML:1.0\nformat: x\nlist:\n  - 1\n  key: 2\n", "line 5: a key among '- ' list items"},
        {"%YAML:1.0\nformat: x\nfps\n", "line 3: expected 'key: value'"},
        {"%YAML:1.0\nformat: a]b\n", "line 2: unbalanced brackets or quotes"},
    };
    for (const auto& [text, expected] : cases) {
        auto sut = parseSequenceInfo(text, "fuzz/sequence.yaml");

        ASSERT_FALSE(sut.ok()) << text;
        EXPECT_NE(sut.error().message.find("fuzz/sequence.yaml: "), std::string::npos);
        EXPECT_NE(sut.error().message.find(expected), std::string::npos) << sut.error().message;
    }
}

// Everything FileStorage writes (and hand edits of it) passes the check.
TEST(Sequence, YamlThatFileStorageWritesIsAccepted) {
    const std::string text =
        "%YAML:1.0\r\n---\r\n# a comment\n\nformat: terrain-sequence/1   # trailing\n"
        "name: \"quoted ] [ # text\"\nother: 'single'\nfps: 15.\npitch: -1.5e+01\n"
        "K1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
        "   data: [ 5.0000000000000000e+02, 0., 3.1950000000000000e+02, 0.,\n"
        "       5.0000000000000000e+02, 2.3950000000000000e+02, 0., 0., 1. ]\n"
        "list:\n   - 1\n   - { x: 1, y: [ 2, 3 ] }\nnested:\n   inner:\n      deep: 1\n"
        "   back: 2\nempty:\nlast: 1";
    EXPECT_TRUE(checkOpenCvText(text, "ok/sequence.yaml").ok())
        << checkOpenCvText(text, "ok/sequence.yaml").error().message;
    const std::string json = "{\n  \"format\": \"terrain-sequence/1\"\n}\n";
    EXPECT_TRUE(checkOpenCvText(json, "ok/sequence.json").ok());
}

}  // namespace
}  // namespace canopy::drivers
