// GroundFiller (see ground_fill.h).
#include "canopy/algo/ground_fill.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "canopy/common/class_ids.h"

namespace canopy::algo {

namespace {

constexpr uint8_t kBorder = 254;  // walk left the image (or reached the horizon): counts as ground
constexpr int kMaxSides = 4;
constexpr float kChromaScale = 255.0f;
constexpr float kChromaMeanWeight = 0.5f;  // weight of the newest ground pixel in a side's colour
constexpr double kMaxChromaDist = 255.0;
constexpr int kChromaBins = 16;           // per axis of the frame-wide colour histograms
constexpr int kChromaBinWidth = 16;       // 256 / kChromaBins
constexpr int kMinObstacleColours = 200;  // fewer obstacle pixels: no frame-wide gate
// A colour is refused when its share among obstacle pixels is this many
// times its share among ground pixels (shadowed ground is as grey as bark).
constexpr int64_t kObstacleColourDominance = 4;

bool isCandidate(uint8_t label, float dPx) {
    return label == toByte(ClassId::kUnknown) && !(dPx > 0.0f);
}

}  // namespace

Result<GroundFiller> GroundFiller::create(const GroundParams& params, cv::Size imageSizePx) {
    if (params.fillMinSides < 1 || params.fillMinSides > kMaxSides)
        return Error{"ground.fill_min_sides: must be in [1, 4]"};
    if (params.fillConfidence < 0 || params.fillConfidence > 255)
        return Error{"ground.fill_confidence: must be in [0, 255]"};
    if (!(params.fillMaxChromaDist >= 0.0 && params.fillMaxChromaDist <= kMaxChromaDist))
        return Error{"ground.fill_max_chroma_dist: must be in [0, 255]"};
    GroundFiller filler;
    filler.minSides_ = params.fillMinSides;
    filler.confidence_ = static_cast<uint8_t>(params.fillConfidence);
    filler.maxChromaDist_ = static_cast<float>(params.fillMaxChromaDist);
    filler.chroma_.create(imageSizePx, CV_32FC2);
    filler.leftSide_.create(imageSizePx, CV_8UC1);
    filler.upSide_.create(imageSizePx, CV_8UC1);
    filler.leftChroma_.create(imageSizePx, CV_32FC2);
    filler.upChroma_.create(imageSizePx, CV_32FC2);
    filler.colLast_.assign(static_cast<size_t>(imageSizePx.width), kBorder);
    filler.colChroma_.assign(static_cast<size_t>(imageSizePx.width), Chroma{});
    filler.groundHist_.assign(static_cast<size_t>(kChromaBins) * kChromaBins, 0);
    filler.obstacleHist_.assign(static_cast<size_t>(kChromaBins) * kChromaBins, 0);
    return filler;
}

// Running mean of a side's ground colour; fresh: the first ground pixel of a
// run. Called per ground pixel in both sweeps: inline, branch-free.
inline void GroundFiller::blendChroma(Chroma& mean, const Chroma& own, bool fresh) {
    mean.r = fresh ? own.r : mean.r + kChromaMeanWeight * (own.r - mean.r);
    mean.g = fresh ? own.g : mean.g + kChromaMeanWeight * (own.g - mean.g);
}

void GroundFiller::computeChroma(const cv::Mat& leftBgr, int firstRow) {
    for (int v = firstRow; v < leftBgr.rows; ++v) {
        const uint8_t* bgr = leftBgr.ptr<uint8_t>(v);
        auto* out = chroma_.ptr<cv::Vec2f>(v);
        for (int u = 0; u < leftBgr.cols; ++u, bgr += 3) {
            const float sum = static_cast<float>(bgr[0] + bgr[1] + bgr[2]) + 1.0f;
            out[u] = {kChromaScale * bgr[2] / sum, kChromaScale * bgr[1] / sum};
        }
    }
}

inline int GroundFiller::chromaBin(const Chroma& c) {
    const int r = std::clamp(static_cast<int>(c.r) / kChromaBinWidth, 0, kChromaBins - 1);
    const int g = std::clamp(static_cast<int>(c.g) / kChromaBinWidth, 0, kChromaBins - 1);
    return r * kChromaBins + g;
}

// Frame-wide chromaticity histograms of ground and of obstacle/trunk
// pixels that have a disparity (the measured labels), below the horizon.
void GroundFiller::countColours(const cv::Mat& labels, const cv::Mat& disparityPx, int firstRow) {
    std::fill(groundHist_.begin(), groundHist_.end(), 0);
    std::fill(obstacleHist_.begin(), obstacleHist_.end(), 0);
    groundTotal_ = obstacleTotal_ = 0;
    for (int v = firstRow; v < labels.rows; ++v) {
        const uint8_t* label = labels.ptr<uint8_t>(v);
        const float* d = disparityPx.ptr<float>(v);
        const auto* chroma = chroma_.ptr<cv::Vec2f>(v);
        for (int u = 0; u < labels.cols; ++u) {
            if (!(d[u] > 0.0f)) continue;
            const auto bin = static_cast<size_t>(chromaBin({chroma[u][0], chroma[u][1]}));
            if (label[u] == toByte(ClassId::kGround)) {
                ++groundHist_[bin];
                ++groundTotal_;
            } else if (label[u] == toByte(ClassId::kObstacle) ||
                       label[u] == toByte(ClassId::kTrunk)) {
                ++obstacleHist_[bin];
                ++obstacleTotal_;
            }
        }
    }
}

// The colour's share among obstacle pixels is not kObstacleColourDominance
// times its share among ground pixels (shares: normalised by class totals).
inline bool GroundFiller::colourIsGround(const Chroma& own) const {
    if (!colour_ || obstacleTotal_ < kMinObstacleColours || groundTotal_ == 0) return true;
    const auto bin = static_cast<size_t>(chromaBin(own));
    return kObstacleColourDominance * groundHist_[bin] * obstacleTotal_ >=
           static_cast<int64_t>(obstacleHist_[bin]) * groundTotal_;
}

// A side supports the fill when it met ground (or a border) whose colour
// is close to the candidate's.
inline bool GroundFiller::sideAgrees(uint8_t side, const Chroma& sideChroma,
                                     const Chroma& own) const {
    if (side == kBorder) return true;
    if (side != toByte(ClassId::kGround)) return false;
    if (!colour_) return true;
    const float dr = sideChroma.r - own.r, dg = sideChroma.g - own.g;
    return dr * dr + dg * dg <= maxChromaDist_ * maxChromaDist_;  // no sqrt per pixel
}

// Top to bottom from the horizon: records, for each candidate, the label
// (and ground colour) met walking up its column and walking left its row.
void GroundFiller::sweepDown(const cv::Mat& disparityPx, const cv::Mat& labels, int firstRow) {
    // Labels above the horizon (canopy, trunk tops) do not decide: the walk
    // up ends at the horizon, which counts as ground.
    std::fill(colLast_.begin(), colLast_.end(), kBorder);
    for (int v = firstRow; v < labels.rows; ++v) {
        const uint8_t* label = labels.ptr<uint8_t>(v);
        const float* d = disparityPx.ptr<float>(v);
        const auto* chroma = chroma_.ptr<cv::Vec2f>(v);
        uint8_t* left = leftSide_.ptr<uint8_t>(v);
        uint8_t* up = upSide_.ptr<uint8_t>(v);
        auto* leftChroma = leftChroma_.ptr<cv::Vec2f>(v);
        auto* upChroma = upChroma_.ptr<cv::Vec2f>(v);
        uint8_t lastLeft = kBorder;
        Chroma leftMean;
        for (int u = 0; u < labels.cols; ++u) {
            const auto col = static_cast<size_t>(u);
            if (isCandidate(label[u], d[u])) {
                left[u] = lastLeft;
                up[u] = colLast_[col];
                leftChroma[u] = {leftMean.r, leftMean.g};
                upChroma[u] = {colChroma_[col].r, colChroma_[col].g};
                continue;
            }
            if (label[u] == toByte(ClassId::kUnknown)) continue;
            if (colour_ && label[u] == toByte(ClassId::kGround)) {
                const Chroma own{chroma[u][0], chroma[u][1]};
                blendChroma(leftMean, own, lastLeft != toByte(ClassId::kGround));
                blendChroma(colChroma_[col], own, colLast_[col] != toByte(ClassId::kGround));
            }
            lastLeft = label[u];
            colLast_[col] = label[u];
        }
    }
}

// Bottom to top: walks right and down, decides and writes the fill.
int GroundFiller::sweepUp(const cv::Mat& disparityPx, int firstRow, cv::Mat& labels,
                          cv::Mat& confidence) {
    std::fill(colLast_.begin(), colLast_.end(), kBorder);
    int filled = 0;
    for (int v = labels.rows - 1; v >= firstRow; --v) {
        uint8_t* label = labels.ptr<uint8_t>(v);
        uint8_t* conf = confidence.ptr<uint8_t>(v);
        const float* d = disparityPx.ptr<float>(v);
        const auto* chroma = chroma_.ptr<cv::Vec2f>(v);
        const uint8_t* left = leftSide_.ptr<uint8_t>(v);
        const uint8_t* up = upSide_.ptr<uint8_t>(v);
        const auto* leftChroma = leftChroma_.ptr<cv::Vec2f>(v);
        const auto* upChroma = upChroma_.ptr<cv::Vec2f>(v);
        uint8_t lastRight = kBorder;
        Chroma rightMean;
        for (int u = labels.cols - 1; u >= 0; --u) {
            const auto col = static_cast<size_t>(u);
            const Chroma own = colour_ ? Chroma{chroma[u][0], chroma[u][1]} : Chroma{};
            if (!isCandidate(label[u], d[u])) {
                if (label[u] == toByte(ClassId::kUnknown)) continue;
                if (colour_ && label[u] == toByte(ClassId::kGround)) {
                    blendChroma(rightMean, own, lastRight != toByte(ClassId::kGround));
                    blendChroma(colChroma_[col], own, colLast_[col] != toByte(ClassId::kGround));
                }
                lastRight = label[u];
                colLast_[col] = label[u];
                continue;
            }
            const int sides =
                static_cast<int>(sideAgrees(left[u], {leftChroma[u][0], leftChroma[u][1]}, own)) +
                static_cast<int>(sideAgrees(lastRight, rightMean, own)) +
                static_cast<int>(sideAgrees(up[u], {upChroma[u][0], upChroma[u][1]}, own)) +
                static_cast<int>(sideAgrees(colLast_[col], colChroma_[col], own));
            if (sides < minSides_ || !colourIsGround(own)) continue;
            label[u] = toByte(ClassId::kGround);
            conf[u] = confidence_;
            ++filled;
        }
    }
    return filled;
}

int GroundFiller::fill(const cv::Mat& leftBgr, const cv::Mat& disparityPx, int horizonRow,
                       cv::Mat& labels, cv::Mat& confidence) {
    const int firstRow = std::clamp(horizonRow + 1, 0, labels.rows);
    colour_ = maxChromaDist_ > 0.0f && leftBgr.type() == CV_8UC3 && leftBgr.size() == labels.size();
    if (colour_) {
        computeChroma(leftBgr, firstRow);
        countColours(labels, disparityPx, firstRow);
    }
    sweepDown(disparityPx, labels, firstRow);
    return sweepUp(disparityPx, firstRow, labels, confidence);
}

}  // namespace canopy::algo
