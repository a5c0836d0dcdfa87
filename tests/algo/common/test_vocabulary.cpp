// The bottom layer's shared vocabulary (canopy/common/): the one stage
// table, the source state and the health sample the wire is filled from.
#include <gtest/gtest.h>

#include <array>
#include <cstring>

#include "canopy/common/health.h"
#include "canopy/common/source_state.h"
#include "canopy/common/stages.h"

namespace canopy {
namespace {

// The one stage table (canopy/common/stages.h) the wire, the report and
// algo all index by.
TEST(StageTable, NamesAreUniqueAndFitTheWire) {
    constexpr size_t kWireNameCapacity = 16;  // canopy.idl STAGE_NAME_CAPACITY
    for (size_t i = 0; i < kStages.size(); ++i) {
        EXPECT_LT(std::strlen(kStages[i].name), kWireNameCapacity) << kStages[i].name;
        for (size_t j = i + 1; j < kStages.size(); ++j) {
            EXPECT_STRNE(kStages[i].name, kStages[j].name);
        }
    }
}

TEST(StageTable, KeepsTheWireOrder) {
    // Health.stages and DeadlineMiss.stage_us order (canopy.idl, version 1).
    const std::array<const char*, 15> wireOrder = {
        "capture", "queue_wait", "rectify",      "disparity", "vdisparity",
        "ground",  "labels",     "trunks",       "water",     "fill",
        "map",     "obstacles",  "publish_wait", "publish",   "end_to_end"};
    ASSERT_EQ(kStages.size(), wireOrder.size());
    for (size_t i = 0; i < wireOrder.size(); ++i) {
        EXPECT_STREQ(kStages[i].name, wireOrder[i]) << "index " << i;
    }
}

TEST(StageTable, KindsRunSourceAlgoPublishThenTheWhole) {
    // Each kind is one run, in frame-path order: the parts add up to the whole.
    const std::array<StageKind, 4> order = {StageKind::kSource, StageKind::kAlgo,
                                            StageKind::kPublish, StageKind::kWhole};
    size_t k = 0;
    for (const StageInfo& stage : kStages) {
        while (k < order.size() && stage.kind != order[k]) ++k;
        ASSERT_LT(k, order.size()) << stage.name << " is out of kind order";
    }
    EXPECT_EQ(stageCountOf(StageKind::kWhole), 1);
    EXPECT_EQ(stagesOf<StageKind::kWhole>()[0], Stage::kEndToEnd);
    EXPECT_STREQ(stageName(Stage::kCount), "unknown");
}

TEST(SourceStateNames, FollowTheWireEnumOrder) {
    // canopy.idl SourceState: SOURCE_STARTING .. SOURCE_ENDED.
    EXPECT_STREQ(toString(SourceState::kStarting), "starting");
    EXPECT_STREQ(toString(SourceState::kRunning), "running");
    EXPECT_STREQ(toString(SourceState::kLost), "lost");
    EXPECT_STREQ(toString(SourceState::kRecovering), "recovering");
    EXPECT_STREQ(toString(SourceState::kEnded), "ended");
    EXPECT_EQ(kSourceStateCount, 5);
}

TEST(SourceStateNames, AValueOffTheEnumIsUnknown) {
    const auto sut = static_cast<SourceState>(kSourceStateCount);
    EXPECT_STREQ(toString(sut), "unknown");
}

TEST(Health, DropsRingFullIsTheSumOfTheRingsAndStaleDropsAreApart) {
    Health sut;
    sut.dropsNoFrameSlot = 1;
    sut.dropsNoMapSlot = 2;
    sut.dropsStale = 4;
    EXPECT_EQ(sut.dropsRingFull(), 3u);  // a stale drop is not a full ring
    EXPECT_EQ(sut.dropsTotal(), 7u);
}

}  // namespace
}  // namespace canopy
