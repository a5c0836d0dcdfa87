// Text tables and JSON for canopy-eval (report.h).
#include "canopy/eval/report.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

namespace canopy::eval {

namespace {

constexpr double kPercent = 100.0;

// "12.3" or "   -" for NaN, in percent.
std::string pct(double fraction) {
    char text[16];
    if (std::isnan(fraction)) return "     -";
    std::snprintf(text, sizeof(text), "%6.1f", fraction * kPercent);
    return text;
}

std::string binName(int bin) {
    if (bin == kBeyondBin) return ">=" + std::to_string(kRangeBinCount) + " m";
    if (bin == kNoRangeBin) return "no range";
    return std::to_string(bin) + "-" + std::to_string(bin + 1) + " m";
}

std::string countsRow(const std::string& name, const ConfusionCounts& c) {
    const ClassRates r = ratesOf(c);
    char text[256];
    std::snprintf(text, sizeof(text), "  %-9s %10lld %10lld %10lld %10lld %s %s %s %s %s %s\n",
                  name.c_str(), static_cast<long long>(c.tp), static_cast<long long>(c.fp),
                  static_cast<long long>(c.fn), static_cast<long long>(c.tn), pct(r.tpr).c_str(),
                  pct(r.fpr).c_str(), pct(r.fnr).c_str(), pct(r.tnr).c_str(),
                  pct(r.accuracy).c_str(), pct(r.iou).c_str());
    return text;
}

std::string countsHeader(const char* firstColumn) {
    char text[256];
    std::snprintf(text, sizeof(text),
                  "  %-9s         TP         FP         FN         TN   TPR%%   FPR%%   FNR%%   "
                  "TNR%%   Acc%%   IoU%%\n",
                  firstColumn);
    return text;
}

void printClassBins(std::ostream& out, const LabelScorer& labels) {
    for (size_t k = 0; k < kScoredClasses.size(); ++k) {
        out << "Class " << className(kScoredClasses[k]) << " (one vs rest), per GT range bin\n";
        out << countsHeader("range");
        for (int bin = 0; bin < kAllBinCount; ++bin) {
            const auto& c = labels.binCounts(static_cast<int>(k), bin);
            if (c.total() > 0) out << countsRow(binName(bin), c);
        }
        out << '\n';
    }
}

void printSummaries(std::ostream& out, const LabelScorer& labels) {
    char text[256];
    for (size_t s = 0; s < labels.summaryRangesM().size(); ++s) {
        std::snprintf(text, sizeof(text), "Summary within %.1f m\n", labels.summaryRangesM()[s]);
        out << text;
        out << countsHeader("class");
        for (size_t k = 0; k < kScoredClasses.size(); ++k) {
            out << countsRow(className(kScoredClasses[k]), labels.summaryCounts(s)[k]);
        }
        out << '\n';
    }
}

std::string hazardRow(const std::string& name, const ConfusionMatrix& m) {
    const HazardFigures h = hazardFiguresOf(m);
    char text[256];
    std::snprintf(text, sizeof(text), "  %-9s %12lld %s %s %s %s\n", name.c_str(),
                  static_cast<long long>(m.total()), pct(h.hazardRecall).c_str(),
                  pct(h.obstacleAsTrunk).c_str(), pct(h.obstacleAsObstacle).c_str(),
                  pct(h.groundAsHazard).c_str());
    return text;
}

constexpr const char* kHazardHeader =
    "  %-9s       pixels  hazR%%  O>T%%   O>O%%   G>H%%\n"
    "  (hazR: truth trunk|obstacle labelled trunk|obstacle; O>T, O>O: truth obstacle labelled\n"
    "   trunk, obstacle; G>H: truth ground labelled trunk|obstacle)\n";

void printHazards(std::ostream& out, const LabelScorer& labels) {
    char text[512];
    out << "Hazard figures (from the confusion matrix), per GT range bin\n";
    std::snprintf(text, sizeof(text), kHazardHeader, "range");
    out << text;
    for (int bin = 0; bin < kAllBinCount; ++bin) {
        if (labels.binMatrix(bin).total() > 0)
            out << hazardRow(binName(bin), labels.binMatrix(bin));
    }
    for (size_t s = 0; s < labels.summaryRangesM().size(); ++s) {
        std::snprintf(text, sizeof(text), "< %.1f m", labels.summaryRangesM()[s]);
        out << hazardRow(text, labels.summaryMatrix(s));
    }
    out << hazardRow("overall", labels.overallMatrix()) << '\n';
}

void printMatrix(std::ostream& out, const std::string& title, const ConfusionMatrix& m) {
    out << title << " (rows: truth, columns: predicted; pixels)\n  truth\\pred";
    char text[64];
    for (ClassId predicted : kMatrixClasses) {
        std::snprintf(text, sizeof(text), " %10s", className(predicted));
        out << text;
    }
    out << '\n';
    for (ClassId truth : kMatrixClasses) {
        std::snprintf(text, sizeof(text), "  %-10s", className(truth));
        out << text;
        for (ClassId predicted : kMatrixClasses) {
            std::snprintf(text, sizeof(text), " %10lld",
                          static_cast<long long>(m.at(truth, predicted)));
            out << text;
        }
        out << '\n';
    }
    out << '\n';
}

void printMatrices(std::ostream& out, const LabelScorer& labels) {
    char text[64];
    for (size_t s = 0; s < labels.summaryRangesM().size(); ++s) {
        std::snprintf(text, sizeof(text), "Confusion matrix within %.1f m",
                      labels.summaryRangesM()[s]);
        printMatrix(out, text, labels.summaryMatrix(s));
    }
}

void printTrunks(std::ostream& out, const TrunkScorer& trunks) {
    const auto& c = trunks.counts();
    const TrunkRates r = ratesOf(c);
    char text[768];
    std::snprintf(
        text, sizeof(text),
        "Trunk objects within %.1f m (column IoU >= %.2f, range within %.0f %%, min %d px)\n"
        "  GT trunks %lld, matched %lld, recall %s %%\n"
        "  of them seen narrower than %.2f m: %lld, matched %lld; recall without them %s %%\n"
        "  detections %lld, matched %lld, precision %s %%\n"
        "  false trunks %lld (%.3f per frame over %d frames)\n"
        "  median relative diameter error %s %% (%zu pairs)\n\n",
        trunks.config().maxRangeM, trunks.config().minColumnIou,
        trunks.config().rangeToleranceFraction * kPercent, trunks.config().minComponentPixels,
        static_cast<long long>(c.truthObjects), static_cast<long long>(c.matchedTruth),
        pct(r.recall).c_str(), trunks.config().narrowDiameterM,
        static_cast<long long>(c.narrowTruth), static_cast<long long>(c.narrowMatchedTruth),
        pct(r.recallWithoutNarrow).c_str(), static_cast<long long>(c.detections),
        static_cast<long long>(c.matchedDetections), pct(r.precision).c_str(),
        static_cast<long long>(c.falseTrunks()), r.falseTrunksPerFrame, c.frames,
        pct(r.medianDiameterRelError).c_str(), c.diameterRelErrors.size());
    out << text;
}

constexpr size_t kMissesPrinted = 20;

void printObstacles(std::ostream& out, const SequenceEvaluator& evaluator) {
    if (!evaluator.hasSceneObjects()) {
        out << "Obstacle objects: no scene.json in the truth, not scored\n\n";
        return;
    }
    const ObstacleScorer& scorer = evaluator.obstacles();
    const ObstacleRule& rule = scorer.rule();
    char text[512];
    std::snprintf(text, sizeof(text),
                  "Obstacle objects (scene.json; found = >= %.0f %% of its >= %d visible truth "
                  "pixels labelled trunk|obstacle)\n",
                  rule.foundShare * kPercent, rule.minVisiblePixels);
    out << text;
    const auto printGroup = [&out](const std::string& name,
                                   const std::vector<ObjectRecall>& group) {
        char line[512];
        for (const auto& recall : group) {
            std::snprintf(line, sizeof(line),
                          "  %s within %.1f m: %lld of %lld found, recall %s %%\n", name.c_str(),
                          recall.maxRangeM, static_cast<long long>(recall.found),
                          static_cast<long long>(recall.instances), pct(recall.recall()).c_str());
            out << line;
        }
    };
    std::snprintf(text, sizeof(text), "obstacles >= %.2f m tall", rule.minHeightM);
    printGroup(text, scorer.positive());
    std::snprintf(text, sizeof(text), "negative obstacles >= %.2f m deep, >= %.2f m wide",
                  rule.minNegativeDepthM, rule.minNegativeWidthM);
    printGroup(text, scorer.negative());
    out << "  misses: " << scorer.misses().size() << '\n';
    for (size_t i = 0; i < std::min(kMissesPrinted, scorer.misses().size()); ++i) {
        const ObstacleMiss& m = scorer.misses()[i];
        std::snprintf(text, sizeof(text),
                      "    %s frame %d: %s #%d %.2fx%.2fx%.2f m at %.2f m, %d px, %s %% hazard\n",
                      m.sequence.c_str(), m.frame, m.obstacle.kind.c_str(), m.obstacleIndex,
                      m.obstacle.sizeXM, m.obstacle.sizeYM, m.obstacle.sizeZM, m.rangeM,
                      m.visiblePixels, pct(m.hazardShare).c_str());
        out << text;
    }
    if (scorer.misses().size() > kMissesPrinted) out << "    ... (all in the JSON)\n";
    out << '\n';
}

std::string ratesRow(const std::string& name, const std::string& truthValid,
                     const DisparityRates& r) {
    char text[256];
    std::snprintf(text, sizeof(text), "  %-16s %10s %s %s %s %s %s\n", name.c_str(),
                  truthValid.c_str(), pct(r.badAll[0]).c_str(), pct(r.badAll[1]).c_str(),
                  pct(r.badValid[0]).c_str(), pct(r.badValid[1]).c_str(), pct(r.density).c_str());
    return text;
}

std::string disparityRow(const std::string& name, const DisparityCounts& c) {
    return ratesRow(name, std::to_string(c.truthValid), ratesOf(c));
}

// Mean over scenes of each rate in one region (the benchmark averages
// per-scene percentages, not pooled pixels).
DisparityRates meanRates(const std::vector<MiddleburyEntry>& entries, MiddleburyRegion region) {
    DisparityRates mean;
    const double n = static_cast<double>(entries.size());
    for (const auto& entry : entries) {
        const DisparityRates r = ratesOf(entry.score.region(region));
        for (size_t t = 0; t < kBadThresholdsPx.size(); ++t) {
            mean.badAll[t] += r.badAll[t] / n;
            mean.badValid[t] += r.badValid[t] / n;
        }
        mean.density += r.density / n;
    }
    return mean;
}

std::string disparityHeader(const char* firstColumn) {
    char text[256];
    std::snprintf(
        text, sizeof(text),
        "  %-16s   GT valid bad1a%% bad2a%% bad1v%% bad2v%%  dens%%\n"
        "  (a: invalid counted as bad; v: valid estimates only; bad = |error| > 1 or 2 px)\n",
        firstColumn);
    return text;
}

void printDisparity(std::ostream& out, const SequenceEvaluator& evaluator) {
    if (!evaluator.hasDisparity()) {
        out << "Disparity: no result disparity folder, not scored\n";
        return;
    }
    char text[256];
    out << "Disparity against GT\n";
    out << disparityHeader("region") << disparityRow("all GT-valid", evaluator.disparityAll());
    std::snprintf(text, sizeof(text), "within %.1f m", evaluator.config().maxRangeM);
    out << disparityRow(text, evaluator.disparityWithinRange());
}

using Json = nlohmann::ordered_json;  // keys in the order written here

// A rate or length as canopy-eval/1 writes it: 10 significant digits, a
// whole number without a fraction ("6", not "6.0"), null when not finite
// (an undefined rate).
Json number(double value) {
    if (!std::isfinite(value)) return nullptr;
    char text[32];
    std::snprintf(text, sizeof(text), "%.10g", value);
    const double rounded = std::strtod(text, nullptr);
    constexpr double kExactIntegerLimit = 9007199254740992.0;  // 2^53
    if (rounded == std::floor(rounded) && std::fabs(rounded) < kExactIntegerLimit) {
        return static_cast<int64_t>(rounded);
    }
    return rounded;
}

void addCounts(Json& out, const ConfusionCounts& c) {
    const ClassRates r = ratesOf(c);
    out["tp"] = c.tp;
    out["fp"] = c.fp;
    out["fn"] = c.fn;
    out["tn"] = c.tn;
    out["tpr"] = number(r.tpr);
    out["fpr"] = number(r.fpr);
    out["fnr"] = number(r.fnr);
    out["tnr"] = number(r.tnr);
    out["accuracy"] = number(r.accuracy);
    out["iou"] = number(r.iou);
}

Json classJson(const LabelScorer& labels, int k) {
    Json out{{"id", toByte(kScoredClasses[static_cast<size_t>(k)])}};
    Json bins = Json::array();
    for (int bin = 0; bin < kRangeBinCount; ++bin) {
        Json entry{{"min_m", number(bin * kRangeBinWidthM)},
                   {"max_m", number((bin + 1) * kRangeBinWidthM)}};
        addCounts(entry, labels.binCounts(k, bin));
        bins.push_back(std::move(entry));
    }
    out["bins"] = std::move(bins);
    Json beyond{{"min_m", number(kRangeBinCount * kRangeBinWidthM)}};
    addCounts(beyond, labels.binCounts(k, kBeyondBin));
    out["beyond"] = std::move(beyond);
    Json noRange = Json::object();
    addCounts(noRange, labels.binCounts(k, kNoRangeBin));
    out["no_range"] = std::move(noRange);
    Json within = Json::array();
    for (size_t s = 0; s < labels.summaryRangesM().size(); ++s) {
        Json entry{{"max_range_m", number(labels.summaryRangesM()[s])}};
        addCounts(entry, labels.summaryCounts(s)[static_cast<size_t>(k)]);
        within.push_back(std::move(entry));
    }
    out["within"] = std::move(within);
    Json overall = Json::object();
    addCounts(overall, labels.overallCounts()[static_cast<size_t>(k)]);
    out["overall"] = std::move(overall);
    return out;
}

void addMatrix(Json& out, const ConfusionMatrix& m) {
    Json rows = Json::array();
    for (ClassId truth : kMatrixClasses) {
        Json row = Json::array();
        for (ClassId predicted : kMatrixClasses) row.push_back(m.at(truth, predicted));
        rows.push_back(std::move(row));
    }
    out["matrix"] = std::move(rows);
    const HazardFigures h = hazardFiguresOf(m);
    out["hazard_recall"] = number(h.hazardRecall);
    out["obstacle_as_trunk"] = number(h.obstacleAsTrunk);
    out["obstacle_as_obstacle"] = number(h.obstacleAsObstacle);
    out["ground_as_hazard"] = number(h.groundAsHazard);
}

Json confusionJson(const LabelScorer& labels) {
    Json classes = Json::array();
    for (ClassId id : kMatrixClasses) classes.push_back(className(id));
    Json out{{"classes", std::move(classes)}};
    Json bins = Json::array();
    for (int bin = 0; bin < kRangeBinCount; ++bin) {
        Json entry{{"min_m", number(bin * kRangeBinWidthM)},
                   {"max_m", number((bin + 1) * kRangeBinWidthM)}};
        addMatrix(entry, labels.binMatrix(bin));
        bins.push_back(std::move(entry));
    }
    out["bins"] = std::move(bins);
    Json beyond{{"min_m", number(kRangeBinCount * kRangeBinWidthM)}};
    addMatrix(beyond, labels.binMatrix(kBeyondBin));
    out["beyond"] = std::move(beyond);
    Json noRange = Json::object();
    addMatrix(noRange, labels.binMatrix(kNoRangeBin));
    out["no_range"] = std::move(noRange);
    Json within = Json::array();
    for (size_t s = 0; s < labels.summaryRangesM().size(); ++s) {
        Json entry{{"max_range_m", number(labels.summaryRangesM()[s])}};
        addMatrix(entry, labels.summaryMatrix(s));
        within.push_back(std::move(entry));
    }
    out["within"] = std::move(within);
    Json overall = Json::object();
    addMatrix(overall, labels.overallMatrix());
    out["overall"] = std::move(overall);
    return out;
}

Json trunksJson(const TrunkScorer& trunks) {
    const auto& c = trunks.counts();
    const auto& config = trunks.config();
    const TrunkRates r = ratesOf(c);
    return Json{{"max_range_m", number(config.maxRangeM)},
                {"min_column_iou", number(config.minColumnIou)},
                {"range_tolerance_fraction", number(config.rangeToleranceFraction)},
                {"min_component_px", config.minComponentPixels},
                {"truth_objects", c.truthObjects},
                {"matched_truth", c.matchedTruth},
                {"narrow_diameter_m", number(config.narrowDiameterM)},
                {"narrow_truth_objects", c.narrowTruth},
                {"narrow_matched_truth", c.narrowMatchedTruth},
                {"detections", c.detections},
                {"matched_detections", c.matchedDetections},
                {"false_trunks", c.falseTrunks()},
                {"frames", c.frames},
                {"recall", number(r.recall)},
                {"precision", number(r.precision)},
                {"recall_without_narrow", number(r.recallWithoutNarrow)},
                {"false_trunks_per_frame", number(r.falseTrunksPerFrame)},
                {"median_diameter_rel_error", number(r.medianDiameterRelError)},
                {"diameter_pairs", c.diameterRelErrors.size()}};
}

Json recallJson(const std::vector<ObjectRecall>& group) {
    Json out = Json::array();
    for (const auto& recall : group) {
        out.push_back(Json{{"max_range_m", number(recall.maxRangeM)},
                           {"instances", recall.instances},
                           {"found", recall.found},
                           {"recall", number(recall.recall())}});
    }
    return out;
}

Json obstaclesJson(const ObstacleScorer& scorer) {
    const ObstacleRule& rule = scorer.rule();
    Json misses = Json::array();
    for (const auto& m : scorer.misses()) {
        misses.push_back(Json{{"sequence", m.sequence},
                              {"frame", m.frame},
                              {"obstacle", m.obstacleIndex},
                              {"kind", m.obstacle.kind},
                              {"negative", m.obstacle.isNegative()},
                              {"size_x_m", number(m.obstacle.sizeXM)},
                              {"size_y_m", number(m.obstacle.sizeYM)},
                              {"size_z_m", number(m.obstacle.sizeZM)},
                              {"range_m", number(m.rangeM)},
                              {"visible_px", m.visiblePixels},
                              {"hazard_share", number(m.hazardShare)}});
    }
    return Json{{"box_margin_m", number(rule.boxMarginM)},
                {"min_visible_px", rule.minVisiblePixels},
                {"found_share", number(rule.foundShare)},
                {"min_height_m", number(rule.minHeightM)},
                {"min_negative_depth_m", number(rule.minNegativeDepthM)},
                {"min_negative_width_m", number(rule.minNegativeWidthM)},
                {"frames", scorer.frames()},
                {"obstacles", recallJson(scorer.positive())},
                {"negative_obstacles", recallJson(scorer.negative())},
                {"misses", std::move(misses)}};
}

void addRates(Json& out, const DisparityRates& r) {
    out["bad1_all"] = number(r.badAll[0]);
    out["bad2_all"] = number(r.badAll[1]);
    out["bad1_valid"] = number(r.badValid[0]);
    out["bad2_valid"] = number(r.badValid[1]);
    out["density"] = number(r.density);
}

Json disparityJson(const DisparityCounts& c) {
    Json out{{"truth_valid", c.truthValid}, {"estimated", c.estimated}};
    addRates(out, ratesOf(c));
    return out;
}

// Indented by 2, one value per line; a path that is not UTF-8 is written
// with U+FFFD in place of the bad bytes.
Status saveJson(const std::filesystem::path& path, const Json& json) {
    constexpr int kIndent = 2;
    std::ofstream file(path);
    if (!file) return Error{path.string() + ": cannot write"};
    file << json.dump(kIndent, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    if (!file) return Error{path.string() + ": write failed"};
    return Status::success();
}

}  // namespace

void printSequenceReport(std::ostream& out, const SequenceEvaluator& evaluator) {
    const auto& labels = evaluator.labels();
    out << "canopy-eval: " << evaluator.pairs().size() << " sequence(s), " << labels.frameCount()
        << " frame(s), " << labels.ignoredPixels() << " ignored pixel(s)\n";
    for (const auto& pair : evaluator.pairs()) {
        out << "  " << pair.truthDir << " <- " << pair.resultDir << " (" << pair.frames
            << " frames, trunks from " << (pair.trunksFromCsv ? kTrunksCsvName : "labels") << ")\n";
    }
    out << "Rates in %; range Z = f*B/d from GT disparity; '-' = undefined (empty denominator)\n\n";
    printClassBins(out, labels);
    printSummaries(out, labels);
    printHazards(out, labels);
    printMatrices(out, labels);
    printTrunks(out, evaluator.trunks());
    printObstacles(out, evaluator);
    printDisparity(out, evaluator);
}

Status writeSequenceJson(const std::filesystem::path& path, const SequenceEvaluator& evaluator) {
    const auto& labels = evaluator.labels();
    Json json{{"schema", "canopy-eval/1"},
              {"mode", "sequence"},
              {"max_range_m", number(evaluator.config().maxRangeM)},
              {"frames", labels.frameCount()},
              {"ignored_pixels", labels.ignoredPixels()}};
    Json inputs = Json::array();
    for (const auto& pair : evaluator.pairs()) {
        inputs.push_back(
            Json{{"truth", pair.truthDir},
                 {"result", pair.resultDir},
                 {"frames", pair.frames},
                 {"result_disparity", pair.hasResultDisparity},
                 {"trunks_source", pair.trunksFromCsv ? kTrunksCsvName : "labels"},
                 {"truth_objects", pair.objectsFromScene ? kSceneJsonName : "labels"}});
    }
    json["inputs"] = std::move(inputs);
    Json classes = Json::object();
    for (size_t k = 0; k < kScoredClasses.size(); ++k) {
        classes[className(kScoredClasses[k])] = classJson(labels, static_cast<int>(k));
    }
    json["classes"] = std::move(classes);
    json["confusion"] = confusionJson(labels);
    json["trunks"] = trunksJson(evaluator.trunks());
    json["objects"] = nullptr;
    if (evaluator.hasSceneObjects()) json["objects"] = obstaclesJson(evaluator.obstacles());
    json["disparity"] = nullptr;
    if (evaluator.hasDisparity()) {
        json["disparity"] =
            Json{{"all", disparityJson(evaluator.disparityAll())},
                 {"within_max_range", disparityJson(evaluator.disparityWithinRange())}};
    }
    return saveJson(path, json);
}

void printMiddleburyReport(std::ostream& out, const std::vector<MiddleburyEntry>& entries) {
    out << "canopy-eval: Middlebury v2, " << entries.size() << " scene(s); rates in %\n";
    out << disparityHeader("scene/region");
    for (const auto& entry : entries) {
        for (auto region : kMiddleburyRegions) {
            out << disparityRow(entry.score.scene + "/" + regionName(region),
                                entry.score.region(region));
        }
    }
    for (auto region : kMiddleburyRegions) {
        out << ratesRow(std::string("mean/") + regionName(region), "-", meanRates(entries, region));
    }
}

Status writeMiddleburyJson(const std::filesystem::path& path, const std::filesystem::path& root,
                           const std::vector<MiddleburyEntry>& entries) {
    Json json{{"schema", "canopy-eval/1"}, {"mode", "middlebury"}, {"root", root.string()}};
    Json scenes = Json::array();
    for (const auto& entry : entries) {
        Json regions = Json::object();
        for (auto region : kMiddleburyRegions) {
            regions[regionName(region)] = disparityJson(entry.score.region(region));
        }
        scenes.push_back(Json{{"name", entry.score.scene},
                              {"scale", number(entry.scale)},
                              {"max_disparity_px", entry.maxDisparityPx},
                              {"regions", std::move(regions)}});
    }
    json["scenes"] = std::move(scenes);
    Json mean = Json::object();
    for (auto region : kMiddleburyRegions) {
        Json rates = Json::object();
        addRates(rates, meanRates(entries, region));
        mean[regionName(region)] = std::move(rates);
    }
    json["mean"] = std::move(mean);
    return saveJson(path, json);
}

}  // namespace canopy::eval
