// Which part of the frame path a deadline miss is blamed on (issue 19):
// the part most over its share of the deadline, never "end_to_end".
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace canopy::service
