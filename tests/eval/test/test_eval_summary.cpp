// Unit tests of the acceptance summary: figures read from canopy-eval/1
// documents, median, nearest-rank 10th percentile from the bad end, worst.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "canopy/eval/summary.h"

namespace canopy::eval {
namespace {

namespace fs = std::filesystem;

constexpr double kTol = 1e-12;

size_t figureIndex(const std::string& name) {
    const auto& figures = acceptanceFigures();
    for (size_t i = 0; i < figures.size(); ++i) {
        if (name == figures[i].name) return i;
    }
    ADD_FAILURE() << "no figure " << name;
    return 0;
}

// A document whose every figure is NaN except ground TPR and FPR within 10 m.
ScoredDocument document(const std::string& label, double groundTpr, double groundFpr) {
    ScoredDocument d{label, label + ".json",
                     std::vector<double>(acceptanceFigures().size(), std::nan(""))};
    d.values[figureIndex("ground.tpr@10m")] = groundTpr;
    d.values[figureIndex("ground.fpr@10m")] = groundFpr;
    return d;
}

TEST(Summary, medianP10AndWorstFromTheBadEnd) {
    std::vector<ScoredDocument> sequences;
    for (int i = 1; i <= 20; ++i)  // TPR 0.81 .. 1.00, FPR 0.001 .. 0.020
        sequences.push_back(document("s" + std::to_string(i), 0.8 + 0.01 * i, 0.001 * i));
    const ScoredDocument pooled = document("pooled", 0.95, 0.01);

    const auto sut = summarize(sequences, &pooled);

    const FigureSummary& tpr = sut[figureIndex("ground.tpr@10m")];
    EXPECT_NEAR(tpr.pooled, 0.95, kTol);
    EXPECT_NEAR(tpr.median, 0.905, kTol);
    EXPECT_NEAR(tpr.worst, 0.81, kTol);
    EXPECT_EQ(tpr.worstLabel, "s1");
    EXPECT_NEAR(tpr.p10, 0.82, kTol);  // rank ceil(0.1 * 20) = 2 from the bottom
    EXPECT_EQ(tpr.p10Label, "s2");
    const FigureSummary& fpr = sut[figureIndex("ground.fpr@10m")];  // lower is better
    EXPECT_NEAR(fpr.worst, 0.020, kTol);
    EXPECT_EQ(fpr.worstLabel, "s20");
    EXPECT_EQ(fpr.p10Label, "s19");
}

TEST(Summary, undefinedValuesAreLeftOut) {
    std::vector<ScoredDocument> sequences = {document("a", 0.9, 0.01),
                                             document("b", std::nan(""), 0.02)};

    const auto sut = summarize(sequences, nullptr);

    EXPECT_EQ(sut[figureIndex("ground.tpr@10m")].sequences, 1);
    EXPECT_EQ(sut[figureIndex("ground.tpr@10m")].worstLabel, "a");
    EXPECT_TRUE(std::isnan(sut[figureIndex("ground.tpr@10m")].pooled));
    EXPECT_EQ(sut[figureIndex("water.tpr@7m")].sequences, 0);
    EXPECT_TRUE(std::isnan(sut[figureIndex("water.tpr@7m")].median));
}

TEST(Summary, readsFiguresByRangeNotByPosition) {
    const fs::path path = fs::path(::testing::TempDir()) / "canopy_eval_summary.json";
    std::ofstream(path) << R"({"schema": "canopy-eval/1", "mode": "sequence",
      "classes": {"ground": {"within": [{"max_range_m": 10, "tpr": 0.5},
                                        {"max_range_m": 7, "tpr": 0.25}]}},
      "confusion": {"within": [{"max_range_m": 7, "hazard_recall": 0.75}]},
      "objects": {"negative_obstacles": [{"max_range_m": 5, "recall": null}]}})";

    auto sut = readScoredDocument(path, "x");

    ASSERT_TRUE(sut.ok()) << sut.error().message;
    EXPECT_NEAR(sut->values[figureIndex("ground.tpr@10m")], 0.5, kTol);
    EXPECT_NEAR(sut->values[figureIndex("hazard_recall@7m")], 0.75, kTol);
    EXPECT_TRUE(std::isnan(sut->values[figureIndex("negative.recall@5m")]));
    EXPECT_TRUE(std::isnan(sut->values[figureIndex("trunk.tpr@7m")]));
    fs::remove(path);
}

TEST(Summary, otherDocumentIsRefused) {
    const fs::path path = fs::path(::testing::TempDir()) / "canopy_eval_summary_bad.json";
    std::ofstream(path) << R"({"schema": "canopy-eval/1", "mode": "middlebury"})";

    auto sut = readScoredDocument(path, "x");

    ASSERT_FALSE(sut.ok());
    EXPECT_NE(sut.error().message.find("not a canopy-eval/1 sequence document"), std::string::npos);
    fs::remove(path);
}

}  // namespace
}  // namespace canopy::eval
