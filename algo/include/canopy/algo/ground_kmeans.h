// The thesis's ground method (chapter 4) as a selectable variant
// (GroundParams::method = kKmeans), with its weaknesses fixed:
//  1. features of the lower image half: hue, saturation (OpenCV 8-bit HSV
//     scales, brightness left out on purpose) and disparity scaled to
//     0-255 like the thesis's 8-bit disparity image, sampled every
//     kmeansSampleStep rows/columns, without the pixels of U-disparity cells
//     counting more than uDispObstacleCount (upright surfaces);
//  2. K-means (K = 5, 10 iterations, eps 1.0) with k-means++ seeding from a
//     fixed seed, on buffers sized at configure time (cv::kmeans allocates);
//  3. a least-squares line v = m*d + c per cluster (float, not the
//     thesis's integer arithmetic);
//  4. the ground line: among the clusters whose line passes the slope prior,
//     the one with the most pixels, refined and validated on the V-disparity
//     band (GroundFitter::fromCandidate). Without any such cluster the
//     thesis's own rule (largest slope) gives the candidate.
//
// Frame path: create() sizes every buffer; fit() does not allocate.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "canopy/algo/ground_fit.h"
#include "canopy/algo/pipeline.h"
#include "canopy/common/result.h"

namespace canopy::algo {

// K-means on 3-D float points with k-means++ seeding (deterministic for a
// seed). allocate() at start-up; run() does not allocate.
class KMeans {
  public:
    static constexpr int kDims = 3;

    void allocate(int maxPoints, int maxClusters);

    // points: n x kDims floats, row-major. Returns the iterations run.
    int run(const float* points, int n, int k, int maxIterations, double epsilon, uint64_t seed);

    int assignment(int i) const { return assignment_[static_cast<size_t>(i)]; }
    int clusterSize(int c) const { return counts_[static_cast<size_t>(c)]; }
    const float* centre(int c) const { return &centres_[static_cast<size_t>(c) * kDims]; }

  private:
    void seedPlusPlus(const float* points, int n, int k, uint64_t& rng);
    bool assign(const float* points, int n, int k);
    double update(const float* points, int n, int k);

    std::vector<float> centres_;     // k x kDims
    std::vector<double> sums_;       // k x kDims
    std::vector<int> counts_;        // k
    std::vector<int> assignment_;    // n
    std::vector<double> nearestD2_;  // n, k-means++ seeding
};

class KmeansGroundFitter {
  public:
    static Result<KmeansGroundFitter> create(const GroundParams& params, const CameraModel& camera,
                                             int numDisparities);

    // leftBgr: rectified left colour CV_8UC3, or empty (then disparity
    // only). disparityPx CV_32FC1; vdisp/udisp from computeUVDisparity.
    // refiner: the RANSAC stage's fitter, for the band refinement.
    GroundEstimate fit(const cv::Mat& leftBgr, const cv::Mat& disparityPx, const cv::Mat& vdisp,
                       const cv::Mat& udisp, GroundFitter& refiner);

    int featureCount() const { return count_; }
    const KMeans& kmeans() const { return kmeans_; }

  private:
    KmeansGroundFitter() = default;
    void collect(const cv::Mat& leftBgr, const cv::Mat& disparityPx, const cv::Mat& udisp);
    bool clusterLine(int cluster, VDisparityLine& line) const;

    GroundParams params_;
    int numDisparities_ = 0;
    double priorSlope_ = 0.0;
    KMeans kmeans_;
    std::vector<float> features_;  // count_ x 3: hue, saturation, scaled disparity
    std::vector<int> rows_;        // row of each feature
    int count_ = 0;
};

}  // namespace canopy::algo
