// Which part of the frame path a deadline miss is blamed on (issue 19):
// the part most over its share of the deadline, never "end_to_end".
#include <gtest/gtest.h>

#include <array>
#include <cstring>

#include "canopy/service/health.h"

namespace canopy::service {
namespace {

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kDeadlineNs = 66 * kMs;

// Every part at exactly its share: the frame just meets its deadline.
StageTimes atShare() {
    StageTimes parts{};
    for (size_t p = 0; p < parts.size(); ++p) {
        parts[p] = static_cast<int64_t>(kDeadlineShare[p] * static_cast<double>(kDeadlineNs));
    }
    return parts;
}

size_t at(Stage stage) {
    return stageIndex(stage);
}

TEST(DeadlineBlame, SharesOfThePartsSumToTheWhole) {
    double sum = 0.0;
    for (const StageInfo& part : kStages) {
        if (part.kind != StageKind::kWhole) sum += kDeadlineShare[at(part.stage)];
    }
    EXPECT_NEAR(sum, 1.0, 1e-9);
    EXPECT_DOUBLE_EQ(kDeadlineShare[at(Stage::kEndToEnd)], 1.0);
}

TEST(DeadlineBlame, ASlowTransferIsBlamedOnCapture) {
    StageTimes sut = atShare();
    sut[at(Stage::kCapture)] = kDeadlineNs;  // a whole period on the bus
    EXPECT_EQ(blamedPart(sut, kDeadlineNs), Stage::kCapture);
}

TEST(DeadlineBlame, AStalledStageIsBlamedOnThatStage) {
    StageTimes sut = atShare();
    sut[at(Stage::kRectify)] += 1500 * kMs;
    EXPECT_EQ(blamedPart(sut, kDeadlineNs), Stage::kRectify);
}

TEST(DeadlineBlame, AQueueBehindASlowFrameIsBlamedOnTheWait) {
    StageTimes sut = atShare();
    sut[at(Stage::kQueueWait)] += 40 * kMs;
    sut[at(Stage::kDisparity)] += 5 * kMs;
    EXPECT_EQ(blamedPart(sut, kDeadlineNs), Stage::kQueueWait);
}

TEST(DeadlineBlame, TheOverrunIsMeasuredAgainstTheShareNotTheRawTime) {
    // Disparity takes the longest time but stays inside its share; publish
    // is short but three times its share.
    StageTimes sut = atShare();
    const int64_t publishShare = sut[at(Stage::kPublish)];
    sut[at(Stage::kPublish)] = 3 * publishShare;
    EXPECT_GT(sut[at(Stage::kDisparity)], sut[at(Stage::kPublish)]);
    EXPECT_EQ(blamedPart(sut, kDeadlineNs), Stage::kPublish);
}

TEST(DeadlineBlame, EndToEndItselfIsNeverBlamed) {
    StageTimes sut{};
    sut[at(Stage::kEndToEnd)] = 10 * kDeadlineNs;
    EXPECT_NE(blamedPart(sut, kDeadlineNs), Stage::kEndToEnd);
}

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
    const std::array<const char*, 11> wireOrder = {
        "capture", "queue_wait", "rectify",      "disparity", "vdisparity", "ground",
        "labels",  "map",        "publish_wait", "publish",   "end_to_end"};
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

}  // namespace
}  // namespace canopy::service
