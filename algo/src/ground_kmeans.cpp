// KMeans and KmeansGroundFitter (see ground_kmeans.h).
#include "canopy/algo/ground_kmeans.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "canopy/algo/ground_geometry.h"
#include "canopy/algo/vdisparity.h"

namespace canopy::algo {

namespace {

constexpr int kMaxClusters = 16;
constexpr int kMaxIterations = 100;
constexpr int kMinClusterPoints = 30;    // fewer points give no usable line
constexpr float kFeatureScale = 255.0f;  // disparity mapped to 0-255 like the thesis's 8-bit image
constexpr int kHueDegPerUnit = 2;        // OpenCV 8-bit hue: degrees / 2
constexpr int kDegPerSector = 60;

// splitmix64 (as the RANSAC fit): portable and fully determined by the seed.
uint64_t nextRandom(uint64_t& state) {
    state += 0x9E3779B97F4A7C15ULL;
    uint64_t z = state;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

// Uniform in [0, 1) from the top 53 bits.
double nextUnit(uint64_t& state) {
    constexpr double kTwoPow53 = 9007199254740992.0;
    return static_cast<double>(nextRandom(state) >> 11) / kTwoPow53;
}

double distance2(const float* a, const float* b) {
    double sum = 0.0;
    for (int i = 0; i < KMeans::kDims; ++i) {
        const double diff = static_cast<double>(a[i]) - static_cast<double>(b[i]);
        sum += diff * diff;
    }
    return sum;
}

// OpenCV's 8-bit HSV hue (0-179) and saturation (0-255) of one BGR pixel.
void hueSaturation(const uint8_t* bgr, float& hue, float& saturation) {
    const int b = bgr[0], g = bgr[1], r = bgr[2];
    const int maxC = std::max({b, g, r}), minC = std::min({b, g, r});
    const int range = maxC - minC;
    saturation =
        maxC > 0 ? kFeatureScale * static_cast<float>(range) / static_cast<float>(maxC) : 0.0f;
    if (range == 0) {
        hue = 0.0f;
        return;
    }
    double deg = 0.0;
    if (maxC == r)
        deg = kDegPerSector * static_cast<double>(g - b) / range;
    else if (maxC == g)
        deg = 2 * kDegPerSector + kDegPerSector * static_cast<double>(b - r) / range;
    else
        deg = 4 * kDegPerSector + kDegPerSector * static_cast<double>(r - g) / range;
    if (deg < 0.0) deg += 6 * kDegPerSector;
    hue = static_cast<float>(deg / kHueDegPerUnit);
}

}  // namespace

void KMeans::allocate(int maxPoints, int maxClusters) {
    const auto k = static_cast<size_t>(maxClusters);
    const auto n = static_cast<size_t>(maxPoints);
    centres_.assign(k * kDims, 0.0f);
    sums_.assign(k * kDims, 0.0);
    counts_.assign(k, 0);
    assignment_.assign(n, 0);
    nearestD2_.assign(n, 0.0);
}

// k-means++: the first centre uniformly, each next one with probability
// proportional to the squared distance to the nearest chosen centre.
void KMeans::seedPlusPlus(const float* points, int n, int k, uint64_t& rng) {
    const auto first = static_cast<int>(nextRandom(rng) % static_cast<uint64_t>(n));
    std::copy_n(points + static_cast<ptrdiff_t>(first) * kDims, kDims, centres_.begin());
    for (int i = 0; i < n; ++i)
        nearestD2_[static_cast<size_t>(i)] =
            distance2(points + static_cast<ptrdiff_t>(i) * kDims, centres_.data());
    for (int c = 1; c < k; ++c) {
        double total = 0.0;
        for (int i = 0; i < n; ++i) total += nearestD2_[static_cast<size_t>(i)];
        int pick = n - 1;
        double target = nextUnit(rng) * total;
        for (int i = 0; i < n; ++i) {
            target -= nearestD2_[static_cast<size_t>(i)];
            if (target < 0.0) {
                pick = i;
                break;
            }
        }
        float* centre = &centres_[static_cast<size_t>(c) * kDims];
        std::copy_n(points + static_cast<ptrdiff_t>(pick) * kDims, kDims, centre);
        for (int i = 0; i < n; ++i) {
            auto& nearest = nearestD2_[static_cast<size_t>(i)];
            nearest =
                std::min(nearest, distance2(points + static_cast<ptrdiff_t>(i) * kDims, centre));
        }
    }
}

// Assigns every point to its nearest centre; true when any assignment changed.
bool KMeans::assign(const float* points, int n, int k) {
    bool changed = false;
    for (int i = 0; i < n; ++i) {
        const float* p = points + static_cast<ptrdiff_t>(i) * kDims;
        int best = 0;
        double bestD2 = std::numeric_limits<double>::max();
        for (int c = 0; c < k; ++c) {
            const double d2 = distance2(p, &centres_[static_cast<size_t>(c) * kDims]);
            if (d2 < bestD2) {
                bestD2 = d2;
                best = c;
            }
        }
        auto& a = assignment_[static_cast<size_t>(i)];
        changed = changed || a != best;
        a = best;
    }
    return changed;
}

// Moves each centre to its points' mean (an empty cluster keeps its centre);
// returns the largest centre shift.
double KMeans::update(const float* points, int n, int k) {
    std::fill_n(sums_.begin(), static_cast<size_t>(k) * kDims, 0.0);
    std::fill_n(counts_.begin(), static_cast<size_t>(k), 0);
    for (int i = 0; i < n; ++i) {
        const auto c = static_cast<size_t>(assignment_[static_cast<size_t>(i)]);
        ++counts_[c];
        for (int j = 0; j < kDims; ++j)
            sums_[c * kDims + static_cast<size_t>(j)] +=
                static_cast<double>(points[static_cast<ptrdiff_t>(i) * kDims + j]);
    }
    double maxShift = 0.0;
    for (int c = 0; c < k; ++c) {
        const auto cc = static_cast<size_t>(c);
        if (counts_[cc] == 0) continue;
        float moved[kDims];
        for (int j = 0; j < kDims; ++j)
            moved[j] = static_cast<float>(sums_[cc * kDims + static_cast<size_t>(j)] / counts_[cc]);
        maxShift = std::max(maxShift, std::sqrt(distance2(moved, &centres_[cc * kDims])));
        std::copy_n(moved, kDims, &centres_[cc * kDims]);
    }
    return maxShift;
}

int KMeans::run(const float* points, int n, int k, int maxIterations, double epsilon,
                uint64_t seed) {
    k = std::min(k, static_cast<int>(counts_.size()));
    n = std::min(n, static_cast<int>(assignment_.size()));
    if (n < k || k <= 0) return 0;
    uint64_t rng = seed;
    seedPlusPlus(points, n, k, rng);
    std::fill_n(assignment_.begin(), static_cast<size_t>(n), -1);
    int iterations = 0;
    while (iterations < maxIterations) {
        ++iterations;
        const bool changed = assign(points, n, k);
        const double shift = update(points, n, k);
        if (!changed || shift < epsilon) break;
    }
    return iterations;
}

Result<KmeansGroundFitter> KmeansGroundFitter::create(const GroundParams& params,
                                                      const CameraModel& camera,
                                                      int numDisparities) {
    if (params.kmeansClusters < 2 || params.kmeansClusters > kMaxClusters)
        return Error{"ground.kmeans_clusters: must be in [2, 16]"};
    if (params.kmeansIterations < 1 || params.kmeansIterations > kMaxIterations)
        return Error{"ground.kmeans_iterations: must be in [1, 100]"};
    if (!(params.kmeansEpsilon >= 0.0)) return Error{"ground.kmeans_epsilon: must be >= 0"};
    if (params.kmeansSampleStep < 1) return Error{"ground.kmeans_sample_step: must be >= 1"};
    if (params.uDispObstacleCount < 1) return Error{"ground.udisp_obstacle_count: must be >= 1"};
    KmeansGroundFitter fitter;
    fitter.params_ = params;
    fitter.numDisparities_ = numDisparities;
    fitter.priorSlope_ = GroundGeometry::fromPrior(camera).line().slope;
    const int step = params.kmeansSampleStep;
    const int lowerRows = camera.heightPx - camera.heightPx / 2;
    const int maxPoints = ((lowerRows + step - 1) / step) * ((camera.widthPx + step - 1) / step);
    fitter.kmeans_.allocate(maxPoints, params.kmeansClusters);
    fitter.features_.assign(static_cast<size_t>(maxPoints) * KMeans::kDims, 0.0f);
    fitter.rows_.assign(static_cast<size_t>(maxPoints), 0);
    return fitter;
}

void KmeansGroundFitter::collect(const cv::Mat& leftBgr, const cv::Mat& disparityPx,
                                 const cv::Mat& udisp) {
    const bool colour = leftBgr.type() == CV_8UC3 && leftBgr.size() == disparityPx.size();
    const float dScale = kFeatureScale / static_cast<float>(numDisparities_);
    const int step = params_.kmeansSampleStep;
    const auto capacity = static_cast<int>(rows_.size());
    count_ = 0;
    for (int v = disparityPx.rows / 2; v < disparityPx.rows; v += step) {
        const float* d = disparityPx.ptr<float>(v);
        const uint8_t* bgr = colour ? leftBgr.ptr<uint8_t>(v) : nullptr;
        for (int u = 0; u < disparityPx.cols && count_ < capacity; u += step) {
            const int bin = disparityBin(d[u], numDisparities_);
            if (bin == 0 || udisp.ptr<int>(bin)[u] > params_.uDispObstacleCount) continue;
            float* f = &features_[static_cast<size_t>(count_) * KMeans::kDims];
            f[0] = f[1] = 0.0f;
            if (colour) hueSaturation(bgr + static_cast<ptrdiff_t>(u) * 3, f[0], f[1]);
            f[2] = d[u] * dScale;
            rows_[static_cast<size_t>(count_)] = v;
            ++count_;
        }
    }
}

// Least squares d = a*v + b over the cluster (v exact), inverted to v = m*d + c.
bool KmeansGroundFitter::clusterLine(int cluster, VDisparityLine& line) const {
    const double dUnscale =
        static_cast<double>(numDisparities_) / static_cast<double>(kFeatureScale);
    double n = 0, sv = 0, sd = 0, svv = 0, svd = 0;
    for (int i = 0; i < count_; ++i) {
        if (kmeans_.assignment(i) != cluster) continue;
        const double v = rows_[static_cast<size_t>(i)];
        const double d =
            static_cast<double>(features_[static_cast<size_t>(i) * KMeans::kDims + 2]) * dUnscale;
        n += 1;
        sv += v;
        sd += d;
        svv += v * v;
        svd += v * d;
    }
    const double det = n * svv - sv * sv;
    if (n < kMinClusterPoints || std::abs(det) < 1e-9) return false;
    const double a = (n * svd - sv * sd) / det;
    if (!(a > 0.0)) return false;
    const double b = (sd - a * sv) / n;
    line = {1.0 / a, -b / a};
    return true;
}

GroundEstimate KmeansGroundFitter::fit(const cv::Mat& leftBgr, const cv::Mat& disparityPx,
                                       const cv::Mat& vdisp, const cv::Mat& udisp,
                                       GroundFitter& refiner) {
    collect(leftBgr, disparityPx, udisp);
    const int k = params_.kmeansClusters;
    if (kmeans_.run(features_.data(), count_, k, params_.kmeansIterations, params_.kmeansEpsilon,
                    params_.kmeansSeed) == 0)
        return GroundEstimate{};
    // Candidates by decreasing cluster size; the first that the prior and
    // the band validation accept is the ground.
    std::array<bool, kMaxClusters> tried{};
    VDisparityLine thesisPick;  // largest slope: the thesis's own rule
    for (int c = 0; c < k; ++c) {
        VDisparityLine line;
        if (clusterLine(c, line) && line.slope > thesisPick.slope) thesisPick = line;
    }
    for (int round = 0; round < k; ++round) {
        int best = -1;
        for (int c = 0; c < k; ++c)
            if (!tried[static_cast<size_t>(c)] &&
                (best < 0 || kmeans_.clusterSize(c) > kmeans_.clusterSize(best)))
                best = c;
        tried[static_cast<size_t>(best)] = true;
        VDisparityLine line;
        if (!clusterLine(best, line) ||
            std::abs(line.slope - priorSlope_) > params_.maxSlopeDeviation * priorSlope_)
            continue;
        const GroundEstimate estimate = refiner.fromCandidate(vdisp, line);
        if (estimate.valid) return estimate;
    }
    if (thesisPick.slope > 0.0) return refiner.fromCandidate(vdisp, thesisPick);
    return GroundEstimate{};
}

}  // namespace canopy::algo
