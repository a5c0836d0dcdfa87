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
    for (int p = 0; p < kMetricStageCount; ++p) {
        parts[static_cast<size_t>(p)] = static_cast<int64_t>(
            kDeadlineShare[static_cast<size_t>(p)] * static_cast<double>(kDeadlineNs));
    }
    return parts;
}

size_t at(MetricStage stage) {
    return static_cast<size_t>(stage);
}

TEST(DeadlineBlame, SharesOfThePartsSumToTheWhole) {
    double sum = 0.0;
    for (int p = 0; p < kMetricStageCount; ++p) {
        if (static_cast<MetricStage>(p) != MetricStage::kEndToEnd) {
            sum += kDeadlineShare[static_cast<size_t>(p)];
        }
    }
    EXPECT_NEAR(sum, 1.0, 1e-9);
    EXPECT_DOUBLE_EQ(kDeadlineShare[at(MetricStage::kEndToEnd)], 1.0);
}

TEST(DeadlineBlame, ASlowTransferIsBlamedOnCapture) {
    StageTimes sut = atShare();
    sut[at(MetricStage::kCapture)] = kDeadlineNs;  // a whole period on the bus
    EXPECT_EQ(blamedPart(sut, kDeadlineNs), MetricStage::kCapture);
}

TEST(DeadlineBlame, AStalledStageIsBlamedOnThatStage) {
    StageTimes sut = atShare();
    sut[at(MetricStage::kRectify)] += 1500 * kMs;
    EXPECT_EQ(blamedPart(sut, kDeadlineNs), MetricStage::kRectify);
}

TEST(DeadlineBlame, AQueueBehindASlowFrameIsBlamedOnTheWait) {
    StageTimes sut = atShare();
    sut[at(MetricStage::kQueueWait)] += 40 * kMs;
    sut[at(MetricStage::kDisparity)] += 5 * kMs;
    EXPECT_EQ(blamedPart(sut, kDeadlineNs), MetricStage::kQueueWait);
}

TEST(DeadlineBlame, TheOverrunIsMeasuredAgainstTheShareNotTheRawTime) {
    // Disparity takes the longest time but stays inside its share; publish
    // is short but three times its share.
    StageTimes sut = atShare();
    const int64_t publishShare = sut[at(MetricStage::kPublish)];
    sut[at(MetricStage::kPublish)] = 3 * publishShare;
    EXPECT_GT(sut[at(MetricStage::kDisparity)], sut[at(MetricStage::kPublish)]);
    EXPECT_EQ(blamedPart(sut, kDeadlineNs), MetricStage::kPublish);
}

TEST(DeadlineBlame, EndToEndItselfIsNeverBlamed) {
    StageTimes sut{};
    sut[at(MetricStage::kEndToEnd)] = 10 * kDeadlineNs;
    EXPECT_NE(blamedPart(sut, kDeadlineNs), MetricStage::kEndToEnd);
}

}  // namespace
}  // namespace canopy::service
