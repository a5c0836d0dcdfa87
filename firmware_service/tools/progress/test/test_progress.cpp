// ProgressMeter and formatProgress with an injected clock and sink: the
// text, the rate limit (kProgressIntervalNs), the final newline and silence
// when disabled or when a run ends before the first interval.
#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "canopy/tools/progress.h"

namespace {

using canopy::tools::formatProgress;
using canopy::tools::kProgressIntervalNs;
using canopy::tools::ProgressMeter;

constexpr int64_t kNsPerS = 1'000'000'000;
constexpr int kTotal = 1000;

struct FakeTerminal {
    int64_t nowNs = 0;
    std::vector<std::string> writes;
    ProgressMeter meter(bool enabled = true) {
        return ProgressMeter(
            "frames", kTotal, enabled, [this] { return nowNs; },
            [this](const std::string& text) { writes.push_back(text); });
    }
};

TEST(FormatProgress, RateAndEtaFromTheAverageSinceStart) {
    constexpr int kDone = 120;
    constexpr int64_t kElapsedNs = 10 * kNsPerS;  // 12.0/s, 880 left: 73.3 s
    EXPECT_EQ(formatProgress("frames", kDone, kTotal, kElapsedNs),
              "frames 120/1000 12.0/s ETA 73 s");
}

TEST(FormatProgress, UnknownRateHasNoEta) {
    EXPECT_EQ(formatProgress("frames", 0, kTotal, kNsPerS), "frames 0/1000 0.0/s ETA ? s");
    EXPECT_EQ(formatProgress("frames", 0, kTotal, 0), "frames 0/1000 0.0/s ETA ? s");
}

TEST(FormatProgress, DoneShowsEtaZero) {
    EXPECT_EQ(formatProgress("scenes", 4, 4, 2 * kNsPerS), "scenes 4/4 2.0/s ETA 0 s");
}

TEST(ProgressMeter, DrawsAtMostOncePerInterval) {
    FakeTerminal term;
    auto sut = term.meter();
    constexpr int64_t kStepNs = kProgressIntervalNs / 10;
    constexpr int kSteps = 100;  // 10 intervals
    for (int i = 1; i <= kSteps; ++i) {
        term.nowNs += kStepNs;
        sut.update(i);
    }
    EXPECT_EQ(term.writes.size(), 10u);
    EXPECT_EQ(term.writes.front(), "\rframes 10/1000 40.0/s ETA 25 s\033[K");
}

TEST(ProgressMeter, FinishDrawsTheLastFiguresAndOneNewline) {
    FakeTerminal term;
    auto sut = term.meter();
    term.nowNs = kProgressIntervalNs;
    sut.update(1);
    term.nowNs += kProgressIntervalNs / 2;  // inside the interval: not drawn by update
    sut.update(2);
    sut.finish();
    sut.finish();
    ASSERT_EQ(term.writes.size(), 3u);
    EXPECT_EQ(term.writes[1], "\rframes 2/1000 5.3/s ETA 187 s\033[K");
    EXPECT_EQ(term.writes[2], "\n");
}

TEST(ProgressMeter, ShortRunStaysQuiet) {
    FakeTerminal term;
    {
        auto sut = term.meter();
        term.nowNs = kProgressIntervalNs - 1;
        sut.update(kTotal);
    }  // the destructor finishes
    EXPECT_TRUE(term.writes.empty());
}

TEST(ProgressMeter, DisabledNeverWritesNorReadsTheClock) {
    FakeTerminal term;
    int clockReads = 0;
    {
        ProgressMeter sut(
            "frames", kTotal, false,
            [&] {
                ++clockReads;
                return term.nowNs += kNsPerS;
            },
            [&](const std::string& text) { term.writes.push_back(text); });
        sut.update(1);
        sut.finish();
    }
    EXPECT_TRUE(term.writes.empty());
    EXPECT_EQ(clockReads, 0);
}

TEST(ProgressMeter, DestructorEndsADrawnLine) {
    FakeTerminal term;
    {
        auto sut = term.meter();
        term.nowNs = kProgressIntervalNs;
        sut.update(1);
    }
    ASSERT_FALSE(term.writes.empty());
    EXPECT_EQ(term.writes.back(), "\n");
}

}  // namespace
