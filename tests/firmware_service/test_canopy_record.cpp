// canopy-record as a child process: records a replay source to a new
// terrain-sequence/1 folder that reads back frame for frame; records the
// simulated Bumblebee2 with --keep-raw and converts the raw frames back
// (--from-raw) to exactly the recorded pair.
#include <gtest/gtest.h>

#include <fstream>

#include <opencv2/core.hpp>

#include "canopy/drivers/sequence.h"
#include "process_harness.h"

namespace canopy::test {
namespace {

using drivers::SequenceStream;
constexpr int64_t kExitTimeoutNs = 60'000'000'000;
constexpr int kFrames = 5;

TEST(CanopyRecord, RecordsAReplaySourceFrameForFrame) {
    TempDir dir;
    const auto config = dir.path() / "record.toml";
    writeFile(config,
              "[camera]\nimage_width = 320\nimage_height = 240\n[source.replay]\npath = \"" +
                  testSequence() + "\"\npace = \"fast\"\nloop = false\n");
    const auto out = dir.path() / "recorded";
    ChildProcess sut({binPath("canopy-record"), "--config", config.string(), "--output",
                      out.string(), "--frames", std::to_string(kFrames)},
                     {}, dir.path() / "record.log");
    ASSERT_EQ(sut.waitExit(kExitTimeoutNs), 0) << sut.log();
    auto info = drivers::readSequenceInfo(out);
    ASSERT_TRUE(info.ok()) << info.error().message;
    auto original = drivers::readSequenceInfo(testSequence());
    ASSERT_TRUE(original.ok());
    EXPECT_EQ(info->frameCount, kFrames);
    EXPECT_DOUBLE_EQ(info->focalPx, original->focalPx);
    EXPECT_DOUBLE_EQ(info->baselineM, original->baselineM);
    EXPECT_EQ(info->referenceIsLeft(), original->referenceIsLeft());
    for (int f = 0; f < kFrames; ++f) {
        for (auto stream : {SequenceStream::kLeft, SequenceStream::kRight}) {
            auto a = drivers::readFrameImage(drivers::framePath(out, stream, f), 320, 240, CV_8UC3);
            auto b = drivers::readFrameImage(drivers::framePath(testSequence(), stream, f), 320,
                                             240, CV_8UC3);
            ASSERT_TRUE(a.ok() && b.ok());
            EXPECT_EQ(cv::norm(*a, *b, cv::NORM_INF), 0.0) << "frame " << f;
        }
    }
    auto stamps = drivers::readTimestamps(out);
    ASSERT_TRUE(stamps.ok());
    EXPECT_EQ(stamps->size(), static_cast<size_t>(kFrames));
}

constexpr int kRawWidthPx = 96;
constexpr int kRawHeightPx = 64;

// A canopy-sim --raw folder the sim camera serves, and a config opening it.
std::filesystem::path simCameraConfig(const TempDir& dir) {
    const auto simSeq = dir.path() / "sim";
    ChildProcess sim(
        {binPath("canopy-sim"), "--preset", "simple", "--seed", "3", "--frames", "2", "--width",
         std::to_string(kRawWidthPx), "--height", std::to_string(kRawHeightPx), "--raw",
         "--frame-info", "--output", simSeq.string()},
        {}, dir.path() / "sim.log");
    EXPECT_EQ(sim.waitExit(kExitTimeoutNs), 0) << sim.log();
    const auto config = dir.path() / "sim.toml";
    writeFile(config, "[camera]\nimage_width = " + std::to_string(kRawWidthPx) +
                          "\nimage_height = " + std::to_string(kRawHeightPx) +
                          "\n[source]\nkind = \"sim\"\n[source.camera]\nsim_path = \"" +
                          simSeq.string() + "\"\nfps = 30.0\ngain_db = 2.0\n");
    return config;
}

TEST(CanopyRecord, KeptRawFramesReconvertToTheRecordedPair) {
    TempDir dir;
    const auto config = simCameraConfig(dir);
    const auto recorded = dir.path() / "recorded";
    const auto reconverted = dir.path() / "reconverted";

    ChildProcess record({binPath("canopy-record"), "--config", config.string(), "--output",
                         recorded.string(), "--frames", std::to_string(kFrames), "--keep-raw"},
                        {}, dir.path() / "record.log");
    ASSERT_EQ(record.waitExit(kExitTimeoutNs), 0) << record.log();
    ChildProcess back({binPath("canopy-record"), "--from-raw", recorded.string(), "--output",
                       reconverted.string()},
                      {}, dir.path() / "back.log");
    ASSERT_EQ(back.waitExit(kExitTimeoutNs), 0) << back.log();

    // The extension folder: one raw frame per recorded frame, as delivered.
    const auto rawBytes = static_cast<uintmax_t>(kRawWidthPx * kRawHeightPx * 2);
    EXPECT_TRUE(std::filesystem::exists(recorded / "raw" / "raw.yaml"));
    for (int f = 0; f < kFrames; ++f) {
        char name[16];
        std::snprintf(name, sizeof(name), "%06d.raw", f);
        EXPECT_EQ(std::filesystem::file_size(recorded / "raw" / name), rawBytes) << name;
    }
    // FRAME_INFO: counters increase, gain is the configured one.
    std::ifstream infoLog(recorded / "raw" / "frame_info.txt");
    std::string header;
    std::getline(infoLog, header);
    long lastCounter = -1;
    for (int f = 0; f < kFrames; ++f) {
        int index = -1;
        long counter = -1;
        std::string cycle;
        double gainDb = 0.0;
        double shutterMs = 0.0;
        ASSERT_TRUE(infoLog >> index >> counter >> cycle >> gainDb >> shutterMs) << "line " << f;
        EXPECT_EQ(index, f);
        EXPECT_GT(counter, lastCounter);
        EXPECT_DOUBLE_EQ(gainDb, 2.0);
        lastCounter = counter;
    }
    // The reconverted pair is the recorded pair, bit for bit.
    auto info = drivers::readSequenceInfo(reconverted);
    ASSERT_TRUE(info.ok()) << info.error().message;
    EXPECT_EQ(info->frameCount, kFrames);
    for (int f = 0; f < kFrames; ++f) {
        for (auto stream : {SequenceStream::kLeft, SequenceStream::kRight}) {
            auto a = drivers::readFrameImage(drivers::framePath(recorded, stream, f), kRawWidthPx,
                                             kRawHeightPx, CV_8UC3);
            auto b = drivers::readFrameImage(drivers::framePath(reconverted, stream, f),
                                             kRawWidthPx, kRawHeightPx, CV_8UC3);
            ASSERT_TRUE(a.ok() && b.ok());
            EXPECT_EQ(cv::norm(*a, *b, cv::NORM_INF), 0.0) << "frame " << f;
        }
    }
    auto stamps = drivers::readTimestamps(reconverted);
    ASSERT_TRUE(stamps.ok());
    EXPECT_EQ(stamps->size(), static_cast<size_t>(kFrames));
}

TEST(CanopyRecord, KeepRawOnAReplaySourceIsAClearError) {
    TempDir dir;
    const auto config = dir.path() / "record.toml";
    writeFile(config,
              "[camera]\nimage_width = 320\nimage_height = 240\n[source.replay]\npath = \"" +
                  testSequence() + "\"\n");
    ChildProcess sut({binPath("canopy-record"), "--config", config.string(), "--output",
                      (dir.path() / "x").string(), "--keep-raw"},
                     {}, dir.path() / "keep.log");

    EXPECT_EQ(sut.waitExit(kExitTimeoutNs), 1);
    EXPECT_NE(sut.log().find("--keep-raw: source kind 'replay'"), std::string::npos) << sut.log();
}

TEST(CanopyRecord, FromRawWithoutRawFramesNamesTheFile) {
    TempDir dir;
    ChildProcess sut({binPath("canopy-record"), "--from-raw", testSequence(), "--output",
                      (dir.path() / "x").string()},
                     {}, dir.path() / "from.log");

    EXPECT_EQ(sut.waitExit(kExitTimeoutNs), 1);
    EXPECT_NE(sut.log().find("raw/raw.yaml"), std::string::npos) << sut.log();
}

TEST(CanopyRecord, BadConfigIsAnErrorNamingTheKey) {
    TempDir dir;
    const auto config = dir.path() / "bad.toml";
    writeFile(config, "[source.replay]\npath = 3\n");
    ChildProcess sut({binPath("canopy-record"), "--config", config.string(), "--output",
                      (dir.path() / "x").string()},
                     {}, dir.path() / "bad.log");
    EXPECT_EQ(sut.waitExit(kExitTimeoutNs), 1);
    EXPECT_NE(sut.log().find("source.replay.path"), std::string::npos) << sut.log();
}

}  // namespace
}  // namespace canopy::test
