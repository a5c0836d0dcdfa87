// canopy-record as a child process: records a replay source to a new
// terrain-sequence/1 folder that reads back frame for frame.
#include <gtest/gtest.h>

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
