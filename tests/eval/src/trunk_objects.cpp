// Trunk object extraction, trunks.csv reading and matching (trunk_objects.h).
#include "canopy/eval/trunk_objects.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <tuple>

#include <opencv2/imgproc.hpp>

#include "canopy/eval/stats.h"

namespace canopy::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Two 8-neighbours of one class belong to the same object unless their
// disparities jump: trunks that overlap in the image at different depths are
// distinct objects. A pixel without disparity joins any neighbour.
constexpr double kJoinDisparityFraction = 0.05;  // of the larger disparity
constexpr double kJoinDisparityPx = 0.5;         // plus this, for quantisation

bool sameSurface(float a, float b) {
    if (!(a > 0.0F) || !(b > 0.0F)) return true;
    const auto larger = static_cast<double>(std::max(a, b));
    return std::abs(static_cast<double>(a) - static_cast<double>(b)) <=
           kJoinDisparityFraction * larger + kJoinDisparityPx;
}

// One object: bounding columns, area, valid disparities and pixels per row.
struct ComponentPixels {
    int uMin = std::numeric_limits<int>::max();
    int uMax = -1;
    int area = 0;
    std::vector<double> disparitiesPx;  // valid (> 0) disparities only
    std::map<int, double> rowCounts;    // pixels per image row
};

// Depth-aware 8-connected components of `mask` (breadth-first flood fill).
std::vector<ComponentPixels> depthComponents(const cv::Mat& mask, const cv::Mat& disparityPx) {
    cv::Mat visited = cv::Mat::zeros(mask.size(), CV_8UC1);
    std::vector<ComponentPixels> parts;
    std::vector<cv::Point> queue;
    auto disparityAt = [&disparityPx](cv::Point p) {
        return disparityPx.empty() ? 0.0F : disparityPx.at<float>(p);
    };
    for (int r = 0; r < mask.rows; ++r) {
        for (int c = 0; c < mask.cols; ++c) {
            if (mask.at<uint8_t>(r, c) == 0 || visited.at<uint8_t>(r, c) != 0) continue;
            ComponentPixels part;
            queue.assign(1, cv::Point(c, r));
            visited.at<uint8_t>(r, c) = 1;
            for (size_t head = 0; head < queue.size(); ++head) {
                const cv::Point p = queue[head];
                const float d = disparityAt(p);
                part.uMin = std::min(part.uMin, p.x);
                part.uMax = std::max(part.uMax, p.x);
                ++part.area;
                part.rowCounts[p.y] += 1.0;
                if (d > 0.0F) part.disparitiesPx.push_back(d);
                for (int dr = -1; dr <= 1; ++dr) {
                    for (int dc = -1; dc <= 1; ++dc) {
                        const cv::Point q(p.x + dc, p.y + dr);
                        if ((dr == 0 && dc == 0) || q.x < 0 || q.y < 0 || q.x >= mask.cols ||
                            q.y >= mask.rows)
                            continue;
                        if (mask.at<uint8_t>(q) == 0 || visited.at<uint8_t>(q) != 0) continue;
                        if (!sameSurface(d, disparityAt(q))) continue;
                        visited.at<uint8_t>(q) = 1;
                        queue.push_back(q);
                    }
                }
            }
            parts.push_back(std::move(part));
        }
    }
    return parts;
}

// Splits one CSV line on commas (no quoting in trunks.csv).
std::vector<std::string> splitCsv(const std::string& line) {
    std::vector<std::string> fields;
    std::stringstream stream(line);
    std::string field;
    while (std::getline(stream, field, ',')) fields.push_back(field);
    if (!line.empty() && line.back() == ',') fields.emplace_back();
    return fields;
}

// Parses a number; empty or "nan" -> NaN. False if not a number.
bool parseNumber(const std::string& text, double& value) {
    std::string trimmed = text;
    trimmed.erase(std::remove_if(trimmed.begin(), trimmed.end(),
                                 [](char ch) { return ch == ' ' || ch == '\r' || ch == '\t'; }),
                  trimmed.end());
    if (trimmed.empty()) {
        value = kNaN;
        return true;
    }
    char* end = nullptr;
    value = std::strtod(trimmed.c_str(), &end);
    return end != nullptr && *end == '\0';
}

}  // namespace

std::vector<TrunkObject> extractObjects(const cv::Mat& labels, const cv::Mat& disparityPx,
                                        const StereoGeometry& geometry, int minPixels,
                                        ClassId classId) {
    CV_Assert(labels.type() == CV_8UC1);
    CV_Assert(disparityPx.empty() ||
              (disparityPx.type() == CV_32FC1 && disparityPx.size() == labels.size()));
    const cv::Mat mask = labels == toByte(classId);
    std::vector<TrunkObject> objects;
    for (const auto& part : depthComponents(mask, disparityPx)) {
        if (part.area < minPixels) continue;
        TrunkObject object;
        object.uMinPx = part.uMin;
        object.uMaxPx = part.uMax;
        object.pixelCount = part.area;
        object.depthM =
            part.disparitiesPx.empty() ? kNaN : geometry.rangeM(median(part.disparitiesPx));
        std::vector<double> rowCounts;
        rowCounts.reserve(part.rowCounts.size());
        for (const auto& [row, count] : part.rowCounts) rowCounts.push_back(count);
        object.diameterM = median(rowCounts) * object.depthM / geometry.focalPx;
        objects.push_back(object);
    }
    return objects;
}

double columnIou(const TrunkObject& a, const TrunkObject& b) {
    const int intersection =
        std::max(0, std::min(a.uMaxPx, b.uMaxPx) - std::max(a.uMinPx, b.uMinPx) + 1);
    const int unionPx = (a.uMaxPx - a.uMinPx + 1) + (b.uMaxPx - b.uMinPx + 1) - intersection;
    if (unionPx <= 0) return 0.0;
    return static_cast<double>(intersection) / unionPx;
}

Result<TrunkDetections> readTrunksCsv(const std::filesystem::path& path) {
    std::ifstream file(path);
    if (!file) return Error{path.string() + ": cannot open"};
    std::string line;
    if (!std::getline(file, line)) return Error{path.string() + ": empty (no header line)"};
    const auto header = splitCsv(line);
    const std::vector<std::string> names = {"frame",   "u_min",      "u_max",
                                            "depth_m", "diameter_m", "confidence"};
    const auto columnOf = [&header](const std::string& wanted) {
        for (size_t h = 0; h < header.size(); ++h) {
            std::string name = header[h];
            std::erase_if(name, [](char ch) { return ch == ' ' || ch == '\r'; });
            if (name == wanted) return static_cast<int>(h);
        }
        return -1;
    };
    std::vector<int> column(names.size(), -1);
    for (size_t n = 0; n < names.size(); ++n) {
        column[n] = columnOf(names[n]);
        if (column[n] < 0 && n < 3)
            return Error{path.string() + ": header lacks column '" + names[n] + "'"};
    }
    if (column[3] < 0 && columnOf("range_m") >= 0)
        return Error{path.string() +
                     ": header has range_m but no depth_m: the depth scored is depth_m (range_m "
                     "is the distance to the trunk axis; before depth_m, range_m held the depth)"};
    TrunkDetections detections;
    for (int lineNumber = 2; std::getline(file, line); ++lineNumber) {
        if (line.empty() || line == "\r") continue;
        const auto fields = splitCsv(line);
        std::array<double, 6> values{};
        for (size_t n = 0; n < names.size(); ++n) {
            values[n] = n == 5 ? 1.0 : kNaN;
            if (column[n] < 0) continue;
            const auto index = static_cast<size_t>(column[n]);
            if (index >= fields.size() || !parseNumber(fields[index], values[n]) ||
                (n < 3 && !std::isfinite(values[n]))) {
                return Error{path.string() + ":" + std::to_string(lineNumber) +
                             ": bad value in column '" + names[n] + "'"};
            }
        }
        TrunkObject object;
        object.uMinPx = static_cast<int>(values[1]);
        object.uMaxPx = static_cast<int>(values[2]);
        object.depthM = values[3];
        object.diameterM = values[4];
        object.confidence = values[5];
        detections[static_cast<int>(values[0])].push_back(object);
    }
    return detections;
}

TrunkRates ratesOf(const TrunkCounts& counts) {
    TrunkRates rates;
    rates.recall = counts.truthObjects == 0 ? kNaN
                                            : static_cast<double>(counts.matchedTruth) /
                                                  static_cast<double>(counts.truthObjects);
    const int64_t wide = counts.truthObjects - counts.narrowTruth;
    rates.recallWithoutNarrow =
        wide == 0 ? kNaN
                  : static_cast<double>(counts.matchedTruth - counts.narrowMatchedTruth) /
                        static_cast<double>(wide);
    rates.precision = counts.detections == 0 ? kNaN
                                             : static_cast<double>(counts.matchedDetections) /
                                                   static_cast<double>(counts.detections);
    rates.falseTrunksPerFrame =
        counts.frames == 0 ? kNaN : static_cast<double>(counts.falseTrunks()) / counts.frames;
    rates.medianDiameterRelError = median(counts.diameterRelErrors);
    return rates;
}

bool TrunkScorer::compatible(const TrunkObject& truth, const TrunkObject& detected) const {
    if (columnIou(truth, detected) < config_.minColumnIou) return false;
    if (std::isnan(detected.depthM) || std::isnan(truth.depthM)) return true;
    return std::abs(detected.depthM - truth.depthM) <=
           config_.rangeToleranceFraction * truth.depthM;
}

bool TrunkScorer::inRange(const TrunkObject& object) const {
    return std::isnan(object.depthM) || object.depthM < config_.maxRangeM;
}

void TrunkScorer::addFrame(const std::vector<TrunkObject>& truth,
                           const std::vector<TrunkObject>& detected) {
    // Candidate pairs, best column overlap first (ties: lower indices first).
    std::vector<std::tuple<double, size_t, size_t>> pairs;
    for (size_t t = 0; t < truth.size(); ++t) {
        for (size_t d = 0; d < detected.size(); ++d) {
            if (compatible(truth[t], detected[d]))
                pairs.emplace_back(-columnIou(truth[t], detected[d]), t, d);
        }
    }
    std::sort(pairs.begin(), pairs.end());
    std::vector<bool> truthMatched(truth.size(), false);
    std::vector<bool> detectedMatched(detected.size(), false);
    for (const auto& [negIou, t, d] : pairs) {
        if (truthMatched[t] || detectedMatched[d]) continue;
        truthMatched[t] = detectedMatched[d] = true;
        const double truthD = truth[t].diameterM;
        const double detD = detected[d].diameterM;
        if (truth[t].scored && inRange(truth[t]) && std::isfinite(truthD) && std::isfinite(detD) &&
            truthD > 0.0) {
            counts_.diameterRelErrors.push_back(std::abs(detD - truthD) / truthD);
        }
    }
    for (size_t t = 0; t < truth.size(); ++t) {
        // A GT trunk of unknown range cannot be placed in or out of range: not scored.
        if (!truth[t].scored || std::isnan(truth[t].depthM) || !inRange(truth[t])) continue;
        ++counts_.truthObjects;
        if (truthMatched[t]) ++counts_.matchedTruth;
        const double seenM =
            std::isnan(truth[t].seenWidthM) ? truth[t].diameterM : truth[t].seenWidthM;
        if (seenM < config_.narrowDiameterM) {
            ++counts_.narrowTruth;
            if (truthMatched[t]) ++counts_.narrowMatchedTruth;
        }
    }
    for (size_t d = 0; d < detected.size(); ++d) {
        if (!inRange(detected[d])) continue;
        ++counts_.detections;
        if (detectedMatched[d]) ++counts_.matchedDetections;
    }
    ++counts_.frames;
}

}  // namespace canopy::eval
