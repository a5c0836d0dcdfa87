// Text tables and JSON for canopy-eval (report.h).
#include "canopy/eval/report.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "canopy/eval/json_writer.h"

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

void writeCounts(JsonWriter& json, const ConfusionCounts& c) {
    const ClassRates r = ratesOf(c);
    json.key("tp").value(c.tp).key("fp").value(c.fp).key("fn").value(c.fn).key("tn").value(c.tn);
    json.key("tpr").value(r.tpr).key("fpr").value(r.fpr).key("fnr").value(r.fnr).key("tnr").value(
        r.tnr);
    json.key("accuracy").value(r.accuracy).key("iou").value(r.iou);
}

void writeClass(JsonWriter& json, const LabelScorer& labels, int k) {
    json.beginObject();
    json.key("id").value(static_cast<int64_t>(toByte(kScoredClasses[static_cast<size_t>(k)])));
    json.key("bins").beginArray();
    for (int bin = 0; bin < kRangeBinCount; ++bin) {
        json.beginObject()
            .key("min_m")
            .value(bin * kRangeBinWidthM)
            .key("max_m")
            .value((bin + 1) * kRangeBinWidthM);
        writeCounts(json, labels.binCounts(k, bin));
        json.endObject();
    }
    json.endArray();
    json.key("beyond").beginObject().key("min_m").value(kRangeBinCount * kRangeBinWidthM);
    writeCounts(json, labels.binCounts(k, kBeyondBin));
    json.endObject();
    json.key("no_range").beginObject();
    writeCounts(json, labels.binCounts(k, kNoRangeBin));
    json.endObject();
    json.key("within").beginArray();
    for (size_t s = 0; s < labels.summaryRangesM().size(); ++s) {
        json.beginObject().key("max_range_m").value(labels.summaryRangesM()[s]);
        writeCounts(json, labels.summaryCounts(s)[static_cast<size_t>(k)]);
        json.endObject();
    }
    json.endArray();
    json.key("overall").beginObject();
    writeCounts(json, labels.overallCounts()[static_cast<size_t>(k)]);
    json.endObject();
    json.endObject();
}

void writeTrunks(JsonWriter& json, const TrunkScorer& trunks) {
    const auto& c = trunks.counts();
    const auto& config = trunks.config();
    const TrunkRates r = ratesOf(c);
    json.beginObject();
    json.key("max_range_m")
        .value(config.maxRangeM)
        .key("min_column_iou")
        .value(config.minColumnIou);
    json.key("range_tolerance_fraction").value(config.rangeToleranceFraction);
    json.key("min_component_px").value(static_cast<int64_t>(config.minComponentPixels));
    json.key("truth_objects").value(c.truthObjects).key("matched_truth").value(c.matchedTruth);
    json.key("narrow_diameter_m").value(config.narrowDiameterM);
    json.key("narrow_truth_objects").value(c.narrowTruth);
    json.key("narrow_matched_truth").value(c.narrowMatchedTruth);
    json.key("detections").value(c.detections).key("matched_detections").value(c.matchedDetections);
    json.key("false_trunks")
        .value(c.falseTrunks())
        .key("frames")
        .value(static_cast<int64_t>(c.frames));
    json.key("recall").value(r.recall).key("precision").value(r.precision);
    json.key("recall_without_narrow").value(r.recallWithoutNarrow);
    json.key("false_trunks_per_frame").value(r.falseTrunksPerFrame);
    json.key("median_diameter_rel_error").value(r.medianDiameterRelError);
    json.key("diameter_pairs").value(static_cast<int64_t>(c.diameterRelErrors.size()));
    json.endObject();
}

void writeRates(JsonWriter& json, const DisparityRates& r) {
    json.key("bad1_all").value(r.badAll[0]).key("bad2_all").value(r.badAll[1]);
    json.key("bad1_valid").value(r.badValid[0]).key("bad2_valid").value(r.badValid[1]);
    json.key("density").value(r.density);
}

void writeDisparity(JsonWriter& json, const DisparityCounts& c) {
    json.beginObject().key("truth_valid").value(c.truthValid).key("estimated").value(c.estimated);
    writeRates(json, ratesOf(c));
    json.endObject();
}

Status saveJson(const std::filesystem::path& path, const JsonWriter& json) {
    std::ofstream file(path);
    if (!file) return Error{path.string() + ": cannot write"};
    file << json.text() << '\n';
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
    printTrunks(out, evaluator.trunks());
    printDisparity(out, evaluator);
}

Status writeSequenceJson(const std::filesystem::path& path, const SequenceEvaluator& evaluator) {
    const auto& labels = evaluator.labels();
    JsonWriter json;
    json.beginObject().key("schema").value("canopy-eval/1").key("mode").value("sequence");
    json.key("max_range_m").value(evaluator.config().maxRangeM);
    json.key("frames").value(static_cast<int64_t>(labels.frameCount()));
    json.key("ignored_pixels").value(labels.ignoredPixels());
    json.key("inputs").beginArray();
    for (const auto& pair : evaluator.pairs()) {
        json.beginObject().key("truth").value(pair.truthDir).key("result").value(pair.resultDir);
        json.key("frames").value(static_cast<int64_t>(pair.frames));
        json.key("result_disparity").value(pair.hasResultDisparity);
        json.key("trunks_source").value(pair.trunksFromCsv ? kTrunksCsvName : "labels").endObject();
    }
    json.endArray();
    json.key("classes").beginObject();
    for (size_t k = 0; k < kScoredClasses.size(); ++k) {
        json.key(className(kScoredClasses[k]));
        writeClass(json, labels, static_cast<int>(k));
    }
    json.endObject();
    json.key("trunks");
    writeTrunks(json, evaluator.trunks());
    json.key("disparity");
    if (evaluator.hasDisparity()) {
        json.beginObject().key("all");
        writeDisparity(json, evaluator.disparityAll());
        json.key("within_max_range");
        writeDisparity(json, evaluator.disparityWithinRange());
        json.endObject();
    } else {
        json.null();
    }
    json.endObject();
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
    JsonWriter json;
    json.beginObject().key("schema").value("canopy-eval/1").key("mode").value("middlebury");
    json.key("root").value(root.string());
    json.key("scenes").beginArray();
    for (const auto& entry : entries) {
        json.beginObject().key("name").value(entry.score.scene).key("scale").value(entry.scale);
        json.key("max_disparity_px").value(static_cast<int64_t>(entry.maxDisparityPx));
        json.key("regions").beginObject();
        for (auto region : kMiddleburyRegions) {
            json.key(regionName(region));
            writeDisparity(json, entry.score.region(region));
        }
        json.endObject().endObject();
    }
    json.endArray();
    json.key("mean").beginObject();
    for (auto region : kMiddleburyRegions) {
        json.key(regionName(region)).beginObject();
        writeRates(json, meanRates(entries, region));
        json.endObject();
    }
    json.endObject().endObject();
    return saveJson(path, json);
}

}  // namespace canopy::eval
