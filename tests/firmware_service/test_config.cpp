// Config validation: every bad-input case names file, line and key.
#include <gtest/gtest.h>

#include <set>

#include "canopy/service/config.h"

namespace canopy::service {
namespace {

constexpr const char* kName = "test.toml";

std::string errorOf(const std::string& text) {
    auto r = parseConfig(text, kName);
    EXPECT_FALSE(r.ok()) << "accepted:\n" << text;
    return r.ok() ? std::string() : r.error().message;
}

TEST(Config, EmptyFileGivesDefaults) {
    auto sut = parseConfig("", kName);
    ASSERT_TRUE(sut.ok()) << sut.error().message;
    EXPECT_EQ(sut->poolFrames, 4);
    EXPECT_DOUBLE_EQ(sut->deadlineMs, kDefaultDeadlineMs);
    EXPECT_EQ(sut->pipeline.disparity.numDisparities, 64);
    EXPECT_EQ(sut->threads[0].policy, SchedPolicy::kFifo);
}

// canopyd on the vehicle runs deploy/config/canopyd.toml, while the accuracy
// figures (tests/eval/run_acceptance.sh) are measured with the defaults: the
// shipped file must not run other perception parameters. (It did: a ground
// tolerance of 0.15 m against the measured 0.12 m default.)
TEST(Config, ShippedConfigRunsThePerceptionTheAcceptanceMeasures) {
    auto sut = loadConfig(CANOPY_SHIPPED_CONFIG);
    ASSERT_TRUE(sut.ok()) << sut.error().message;
    const algo::PipelineConfig defaults;
    EXPECT_TRUE(sut->pipeline.disparity == defaults.disparity) << "[perception.disparity]";
    EXPECT_TRUE(sut->pipeline.ground == defaults.ground) << "[perception.ground]";
    EXPECT_TRUE(sut->pipeline.trunk == defaults.trunk) << "[perception.trunk]";
    EXPECT_TRUE(sut->pipeline.water == defaults.water) << "[perception.water]";
    EXPECT_TRUE(sut->pipeline.grid == defaults.grid) << "[perception.grid]";
}

TEST(Config, ReadsEveryTable) {
    auto sut = parseConfig(R"(
[service]
sensor_id = 7
deadline_ms = 100
pool_frames = 6
[camera]
image_width = 320
image_height = 240
[source.replay]
path = "/data/seq"
pace = "fast"
loop = false
max_frames = 12
[perception.disparity]
algorithm = "sgbm"
num_disparities = 32
block_size_px = 5
[perception.ground]
max_height_above_ground_m = 0.2
[dds]
domain_id = 3
topic_prefix = "head1"
[threads.perception]
policy = "other"
cpu = -1
[test]
stall_frame = 5
stall_ms = 100
)",
                           kName, LoadOptions{true});
    ASSERT_TRUE(sut.ok()) << sut.error().message;
    EXPECT_EQ(sut->sensorId, 7u);
    EXPECT_DOUBLE_EQ(sut->deadlineMs, 100.0);
    EXPECT_EQ(sut->poolFrames, 6);
    EXPECT_EQ(sut->imageWidthPx, 320);
    EXPECT_EQ(sut->pipeline.camera.widthPx, 320);
    EXPECT_EQ(sut->replay.sequenceDir, "/data/seq");
    EXPECT_EQ(sut->replay.pacing, drivers::ReplayPacing::kAsFastAsConsumed);
    EXPECT_FALSE(sut->replay.loop);
    EXPECT_EQ(sut->replay.maxFrames, 12);
    EXPECT_EQ(sut->pipeline.disparity.algorithm, algo::DisparityAlgorithm::kSgbm);
    EXPECT_EQ(sut->pipeline.disparity.numDisparities, 32);
    EXPECT_DOUBLE_EQ(sut->pipeline.ground.maxHeightAboveGroundM, 0.2);
    EXPECT_EQ(sut->dds.domainId, 3u);
    EXPECT_EQ(sut->dds.topicPrefix, "head1");
    EXPECT_EQ(sut->threads[static_cast<size_t>(ThreadRole::kPerception)].policy,
              SchedPolicy::kOther);
    EXPECT_EQ(sut->test.stallFrame, 5);
}

TEST(Config, SyntaxErrorNamesFileAndLine) {
    const std::string e = errorOf("[service]\npool_frames = = 3\n");
    EXPECT_NE(e.find("test.toml:2:"), std::string::npos) << e;
    EXPECT_NE(e.find("syntax"), std::string::npos) << e;
}

TEST(Config, UnknownKeyNamesLineAndQualifiedKey) {
    const std::string e = errorOf("[service]\n\npool_framez = 3\n");
    EXPECT_NE(e.find("test.toml:3:1: key 'service.pool_framez': unknown key"), std::string::npos)
        << e;
}

TEST(Config, UnknownTableIsAnError) {
    const std::string e = errorOf("[servic]\nx = 1\n");
    EXPECT_NE(e.find("key 'servic': unknown key"), std::string::npos) << e;
}

TEST(Config, WrongTypeNamesKey) {
    const std::string e = errorOf("[service]\npool_frames = \"four\"\n");
    EXPECT_NE(e.find("test.toml:2:15: key 'service.pool_frames': must be an integer"),
              std::string::npos)
        << e;
}

TEST(Config, FloatForIntegerIsAnError) {
    const std::string e = errorOf("[service]\npool_frames = 4.5\n");
    EXPECT_NE(e.find("must be an integer"), std::string::npos) << e;
}

TEST(Config, OutOfRangeNamesRange) {
    const std::string e = errorOf("[service]\ndeadline_ms = 0.0\n");
    EXPECT_NE(e.find("key 'service.deadline_ms': value 0 out of range"), std::string::npos) << e;
    const std::string old = errorOf("[service]\nframe_rate_hz = 15.0\n");
    EXPECT_NE(old.find("key 'service.frame_rate_hz': replaced by service.deadline_ms"),
              std::string::npos)
        << old;
}

TEST(Config, BadChoiceListsOptions) {
    const std::string e = errorOf("[source.replay]\npace = \"warp\"\n");
    EXPECT_NE(e.find("key 'source.replay.pace': must be one of \"realtime\", \"fast\""),
              std::string::npos)
        << e;
}

TEST(Config, DisparityConstraints) {
    EXPECT_NE(errorOf("[perception.disparity]\nnum_disparities = 40\n").find("multiple of 16"),
              std::string::npos);
    EXPECT_NE(errorOf("[perception.disparity]\nblock_size_px = 8\n").find("must be odd"),
              std::string::npos);
}

TEST(Config, WaterWindowIsOddWithinItsRange) {
    EXPECT_NE(errorOf("[perception.water]\nwindow_px = 4\n")
                  .find("key 'perception.water.window_px': must be odd"),
              std::string::npos);
    EXPECT_NE(errorOf("[perception.water]\nwindow_px = 17\n")
                  .find("key 'perception.water.window_px': value 17 out of range [3, 15]"),
              std::string::npos);
}

TEST(Config, TestKeysNeedAllowTestKeys) {
    const std::string text = "[test]\nstall_ms = 100\n";
    const std::string e = errorOf(text);
    EXPECT_NE(e.find("key 'test': [test] keys inject faults"), std::string::npos) << e;
    EXPECT_NE(e.find("--allow-test-keys"), std::string::npos) << e;
    auto sut = parseConfig(text, kName, LoadOptions{true});
    ASSERT_TRUE(sut.ok()) << sut.error().message;
    EXPECT_EQ(sut->test.stallMs, 100);
}

// Two entries for one key would let the second silently win.
TEST(Config, EveryKeyHasOneTableEntry) {
    std::set<std::string> seen;
    for (const auto& k : configKeys()) {
        EXPECT_TRUE(seen.insert(k.name).second) << k.name << " has two entries";
    }
    ASSERT_EQ(seen.count("service.frame_rate_hz"), 1u);
    EXPECT_GT(seen.size(), 100u);
}

TEST(Config, GridExtentMustBePositive) {
    const std::string e = errorOf("[perception.grid]\nx_min_m = 5.0\nx_max_m = 1.0\n");
    EXPECT_NE(e.find("max > min"), std::string::npos) << e;
}

TEST(Config, RealtimePolicyNeedsPriority) {
    const std::string e = errorOf("[threads.capture]\npolicy = \"fifo\"\npriority = 0\n");
    EXPECT_NE(e.find("threads.capture.priority"), std::string::npos) << e;
}

TEST(Config, TableWhereValueExpected) {
    const std::string e = errorOf("service = 3\n");
    EXPECT_NE(e.find("key 'service': must be a table"), std::string::npos) << e;
}

TEST(Config, ReportsAllErrorsAtOnce) {
    const std::string e = errorOf("[service]\npool_frames = 0\npool_results = 0\n");
    EXPECT_NE(e.find("service.pool_frames"), std::string::npos);
    EXPECT_NE(e.find("service.pool_results"), std::string::npos);
}

TEST(Config, MissingFileIsAnError) {
    auto sut = loadConfig("/nonexistent/canopyd.toml");
    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find("/nonexistent/canopyd.toml"), std::string::npos);
}

TEST(Config, ReloadAllowsPerceptionChangesOnly) {
    auto a = parseConfig("", kName);
    auto b = parseConfig("[perception.ground]\nmax_height_above_ground_m = 0.3\n", kName);
    auto c = parseConfig("[service]\npool_frames = 8\n[dds]\ndomain_id = 4\n", kName);
    ASSERT_TRUE(a.ok() && b.ok() && c.ok());
    EXPECT_EQ(keysNeedingRestart(*a, *b), "");
    const std::string keys = keysNeedingRestart(*a, *c);
    EXPECT_NE(keys.find("service.pool_frames"), std::string::npos) << keys;
    EXPECT_NE(keys.find("dds.domain_id"), std::string::npos) << keys;
    // Read once by the engine at start: a reload cannot apply them.
    auto d = parseConfig("[service]\ncapture_timeout_ms = 300\nmax_miss_events = 10\n", kName);
    ASSERT_TRUE(d.ok());
    const std::string engineKeys = keysNeedingRestart(*a, *d);
    EXPECT_NE(engineKeys.find("service.capture_timeout_ms"), std::string::npos) << engineKeys;
    EXPECT_NE(engineKeys.find("service.max_miss_events"), std::string::npos) << engineKeys;
    // Read by the supervisor itself: applied live.
    auto e = parseConfig("[service]\nrun_duration_s = 5\nstatus_interval_ms = 500\n", kName);
    ASSERT_TRUE(e.ok());
    EXPECT_EQ(keysNeedingRestart(*a, *e), "");
}

// The diff names each restart-only key that changed, from the tables.
TEST(Config, ReloadNamesEveryChangedRestartKey) {
    auto a = parseConfig("", kName);
    auto b = parseConfig(R"([perception.grid]
cell_m = 0.2
[perception.disparity]
num_disparities = 32
block_size_px = 7
[threads.capture]
priority = 60
)",
                         kName);
    ASSERT_TRUE(a.ok() && b.ok()) << b.error().message;

    const std::string keys = keysNeedingRestart(*a, *b);

    EXPECT_EQ(keys,
              "perception.disparity.num_disparities, perception.grid.cell_m, "
              "threads.capture.priority");
}

}  // namespace
}  // namespace canopy::service
