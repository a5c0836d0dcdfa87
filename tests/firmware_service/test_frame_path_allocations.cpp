// The frame path makes zero heap allocations after warm-up: canopyd runs
// for real (replay source, perception, map building, Cyclone DDS) over
// more than 300 frames with osrf_testing_tools_cpp's malloc interposer
// preloaded and --count-allocations; its report gives the per-thread counts.
// dds_write's allocations on the publish thread are measured and printed
// separately (they are Cyclone's, outside the real-time path). Once per
// allocation-free matcher: the block matcher (default) and "sgm".
#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "canopy/test/dds_domains.h"
#include "process_harness.h"

namespace canopy::test {
namespace {

constexpr int kFrames = 330;
constexpr int64_t kRunTimeoutNs = 300LL * 1'000'000'000;

class FramePathAllocations : public ::testing::TestWithParam<const char*> {};

TEST_P(FramePathAllocations, ZeroAfterWarmupOver300Frames) {
    useLoopbackDds();
    TempDir dir;
    const auto state = dir.path() / "state";
    const auto config = dir.path() / "alloc.toml";
    writeFile(config, "[service]\nstate_dir = \"" + state.string() +
                          "\"\nlock_memory = false\n"
                          "[camera]\nimage_width = 320\nimage_height = 240\n"
                          "[source.replay]\npath = \"" +
                          testSequence() +
                          "\"\nloop = true\npace = \"fast\"\nexit_at_end = true\nmax_frames = " +
                          std::to_string(kFrames) + "\n[dds]\ndomain_id = " +
                          std::to_string(canopy::test::domain::kFramePathAllocations) +
                          "\n"
                          "[threads.capture]\npolicy = \"other\"\n"
                          "[threads.perception]\npolicy = \"other\"\n"
                          "[perception.disparity]\nalgorithm = \"" +
                          GetParam() + "\"\n");
    ChildProcess daemon({binPath("canopyd"), "--config", config.string(), "--count-allocations"},
                        {{"LD_PRELOAD", osrfInterposer()}}, dir.path() / "canopyd.log");
    ASSERT_TRUE(daemon.spawned());
    ASSERT_EQ(daemon.waitExit(kRunTimeoutNs), 0) << daemon.log();
    const auto reportFile = state / "deadline-report-latest.json";
    ASSERT_TRUE(std::filesystem::exists(reportFile)) << daemon.log();
    const auto report = nlohmann::json::parse(readFile(reportFile));
    const auto& allocs = report.at("allocations_after_warmup");
    ASSERT_TRUE(allocs.at("measured").get<bool>()) << daemon.log();
    const uint64_t published = report.at("frames").at("published").get<uint64_t>();
    EXPECT_EQ(published, static_cast<uint64_t>(kFrames));
    EXPECT_EQ(allocs.at("capture").get<uint64_t>(), 0u);
    EXPECT_EQ(allocs.at("perception").get<uint64_t>(), 0u);
    std::printf("frames published: %llu\n", static_cast<unsigned long long>(published));
    std::printf("allocations after warm-up: capture=%llu perception=%llu\n",
                static_cast<unsigned long long>(allocs.at("capture").get<uint64_t>()),
                static_cast<unsigned long long>(allocs.at("perception").get<uint64_t>()));
    std::printf("publish thread (dds_write, measured separately): %llu total, %.2f per map\n",
                static_cast<unsigned long long>(allocs.at("publish").get<uint64_t>()),
                allocs.at("publish_per_map").get<double>());
}

INSTANTIATE_TEST_SUITE_P(Matchers, FramePathAllocations, ::testing::Values("bm", "sgm"),
                         [](const ::testing::TestParamInfo<const char*>& param) {
                             return std::string(param.param);
                         });

}  // namespace
}  // namespace canopy::test
