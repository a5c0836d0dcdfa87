// Pipeline::process() makes no heap allocation after one warm-up frame.
// Runs with libosrf_memory_tools_interpose.so preloaded (see CMakeLists.txt),
// OpenCV sequential (cv::setNumThreads(0)) as in the daemon's pipeline thread.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <osrf_testing_tools_cpp/memory_tools/memory_tools.hpp>

#include "canopy/algo/pipeline.h"
#include "synthetic_scene.h"

namespace canopy::algo {
namespace {

namespace mt = osrf_testing_tools_cpp::memory_tools;

constexpr int kFrames = 50;
constexpr int kMaxBacktraces = 3;  // printed for the first offenders, to find them
constexpr uint32_t kTextureSeed = 5;

struct AllocationCounter {
    int count = 0;
    void operator()(mt::MemoryToolsService& service) {
        if (++count <= kMaxBacktraces && std::getenv("CANOPY_ALLOC_BACKTRACE") != nullptr)
            service.print_backtrace();
        service.ignore();
    }
};

struct StereoPair {
    cv::Mat left, right;
};

test::SceneSpec scene() {
    test::SceneSpec s;
    s.camera = test::scaledCamera(320, 240);
    return s;
}

StereoPair renderPair() {
    StereoPair p;
    test::renderStereoPair(scene(), kTextureSeed, p.left, p.right);
    return p;
}

class Allocations : public ::testing::Test {
  protected:
    void SetUp() override {
        cv::setNumThreads(0);
        mt::initialize();
        mt::enable_monitoring();
        const bool working = mt::is_working();
        mt::disable_monitoring();
        ASSERT_TRUE(working) << "run with LD_PRELOAD=libosrf_memory_tools_interpose.so";
        static const StereoPair pair = renderPair();  // once per binary: rendering dominates
        left_ = pair.left;
        right_ = pair.right;
        config_.camera = scene().camera;
        config_.disparity.numDisparities = 32;
    }
    void TearDown() override { mt::uninitialize(); }

    void addIdentityCalibration() {
        const CameraModel& c = config_.camera;
        const cv::Mat k =
            (cv::Mat_<double>(3, 3) << c.focalPx, 0, c.cxPx, 0, c.focalPx, c.cyPx, 0, 0, 1);
        config_.calibration = {k,
                               cv::Mat::zeros(1, 5, CV_64F),
                               k.clone(),
                               cv::Mat::zeros(1, 5, CV_64F),
                               cv::Mat::eye(3, 3, CV_64F),
                               (cv::Mat_<double>(3, 1) << -c.baselineM, 0, 0)};
    }

    // Counts malloc/realloc/calloc while `work` runs kFrames times.
    template <typename Work>
    static int countAllocations(Work&& work) {
        AllocationCounter counter;
        auto callback = [&counter](mt::MemoryToolsService& service) { counter(service); };
        mt::on_malloc(callback);
        mt::on_realloc(callback);
        mt::on_calloc(callback);
        mt::enable_monitoring();
        for (int i = 0; i < kFrames; ++i) work();
        mt::disable_monitoring();
        mt::on_malloc(nullptr);
        mt::on_realloc(nullptr);
        mt::on_calloc(nullptr);
        return counter.count;
    }

    // Allocations of kFrames process() calls after one warm-up frame.
    int processAllocations() {
        auto created = Pipeline::create(config_);
        EXPECT_TRUE(created.ok());
        if (!created.ok()) return -1;
        auto& sut = *created;
        FrameResult result;
        sut->prepareResult(result);
        EXPECT_EQ(sut->process(left_, right_, result), FrameStatus::kOk);  // warm-up
        int failures = 0;
        const int count = countAllocations(
            [&] { failures += sut->process(left_, right_, result) != FrameStatus::kOk; });
        EXPECT_EQ(failures, 0);
        // The scene's box becomes obstacle cells: the map's grouping ran under the count.
        EXPECT_GT(result.obstacles.count, 0);
        return count;
    }

    cv::Mat left_, right_;
    PipelineConfig config_;
};

TEST_F(Allocations, BlockMatchingProcessAllocatesNothing) {
    config_.disparity.algorithm = DisparityAlgorithm::kBlockMatching;

    EXPECT_EQ(processAllocations(), 0) << "allocations in " << kFrames << " frames";
}

TEST_F(Allocations, BlockMatchingWithRectificationAllocatesNothing) {
    config_.disparity.algorithm = DisparityAlgorithm::kBlockMatching;
    addIdentityCalibration();

    EXPECT_EQ(processAllocations(), 0) << "allocations in " << kFrames << " frames";
}

TEST_F(Allocations, KmeansGroundMethodWithRectificationAllocatesNothing) {
    config_.ground.method = GroundMethod::kKmeans;
    addIdentityCalibration();

    EXPECT_EQ(processAllocations(), 0) << "allocations in " << kFrames << " frames";
}

// OpenCV 4.6's StereoSGBM allocates its work area (cv::utils::BufferArea)
// inside every compute(). The pipeline must add nothing on top: process()
// allocates exactly as often as the bare matcher does.
class SgbmAllocations : public Allocations,
                        public ::testing::WithParamInterface<DisparityAlgorithm> {};

TEST_P(SgbmAllocations, OnlyOpenCvsMatcherAllocates) {
    config_.disparity.algorithm = GetParam();
    const DisparityParams& p = config_.disparity;
    const int area = p.blockSizePx * p.blockSizePx;
    auto bare = cv::StereoSGBM::create(0, p.numDisparities, p.blockSizePx, 8 * area, 32 * area,
                                       p.lrMaxDiffPx, 31, p.uniquenessRatioPct, 0, 0,
                                       GetParam() == DisparityAlgorithm::kSgbm
                                           ? cv::StereoSGBM::MODE_SGBM
                                           : cv::StereoSGBM::MODE_SGBM_3WAY);
    cv::Mat leftGray, rightGray, disp16;
    cv::cvtColor(left_, leftGray, cv::COLOR_BGR2GRAY);
    cv::cvtColor(right_, rightGray, cv::COLOR_BGR2GRAY);
    bare->compute(leftGray, rightGray, disp16);  // warm-up
    const int bareCount = countAllocations([&] { bare->compute(leftGray, rightGray, disp16); });

    const int processCount = processAllocations();

    EXPECT_GT(bareCount, 0) << "OpenCV's SGBM stopped allocating: make this test expect zero";
    EXPECT_EQ(processCount, bareCount);
    std::printf("[ info ] %s: %d allocations per frame, all inside cv::StereoSGBM::compute\n",
                GetParam() == DisparityAlgorithm::kSgbm ? "SGBM" : "SGBM_3WAY",
                processCount / kFrames);
}

INSTANTIATE_TEST_SUITE_P(Modes, SgbmAllocations,
                         ::testing::Values(DisparityAlgorithm::kSgbm,
                                           DisparityAlgorithm::kSgbm3Way));

}  // namespace
}  // namespace canopy::algo
