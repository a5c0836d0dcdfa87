// Pipeline::process() makes no heap allocation after one warm-up frame.
// Runs with libosrf_memory_tools_interpose.so preloaded (see CMakeLists.txt),
// OpenCV sequential (cv::setNumThreads(0)) as in the daemon's pipeline thread.
#include <gtest/gtest.h>

#include <cstdlib>

#include <opencv2/core.hpp>
#include <osrf_testing_tools_cpp/memory_tools/memory_tools.hpp>

#include "canopy/algo/pipeline.h"
#include "synthetic_scene.h"

namespace canopy::algo {
namespace {

namespace mt = osrf_testing_tools_cpp::memory_tools;

constexpr int kFrames = 50;
constexpr int kMaxBacktraces = 40;  // printed for the first offenders, to find them
constexpr uint32_t kTextureSeed = 5;

struct AllocationCounter {
    int count = 0;
    void operator()(mt::MemoryToolsService& service) {
        if (++count <= kMaxBacktraces && std::getenv("CANOPY_ALLOC_BACKTRACE") != nullptr) service.print_backtrace();
        service.ignore();
    }
};

class ProcessAllocations : public ::testing::TestWithParam<std::pair<DisparityAlgorithm, bool>> {
protected:
    void SetUp() override {
        cv::setNumThreads(0);
        mt::initialize();
        mt::enable_monitoring();
        const bool working = mt::is_working();
        mt::disable_monitoring();
        ASSERT_TRUE(working) << "run with LD_PRELOAD=libosrf_memory_tools_interpose.so";
    }
    void TearDown() override { mt::uninitialize(); }
};

TEST_P(ProcessAllocations, NoneAfterWarmUp) {
    const auto [algorithm, withCalibration] = GetParam();
    test::SceneSpec scene;
    scene.camera = test::scaledCamera(320, 240);
    cv::Mat left, right;
    test::renderStereoPair(scene, kTextureSeed, left, right);
    PipelineConfig config;
    config.camera = scene.camera;
    config.disparity.algorithm = algorithm;
    config.disparity.numDisparities = 32;
    if (withCalibration) {
        const cv::Mat k = (cv::Mat_<double>(3, 3) << config.camera.focalPx, 0, config.camera.cxPx, 0,
                           config.camera.focalPx, config.camera.cyPx, 0, 0, 1);
        config.calibration = {k, cv::Mat::zeros(1, 5, CV_64F), k.clone(), cv::Mat::zeros(1, 5, CV_64F),
                              cv::Mat::eye(3, 3, CV_64F), (cv::Mat_<double>(3, 1) << -config.camera.baselineM, 0, 0)};
    }
    auto created = Pipeline::create(config);
    ASSERT_TRUE(created.ok());
    auto& sut = *created;
    FrameResult result;
    sut->prepareResult(result);
    ASSERT_EQ(sut->process(left, right, result), FrameStatus::kOk);  // warm-up
    AllocationCounter counter;
    auto callback = [&counter](mt::MemoryToolsService& service) { counter(service); };
    mt::on_malloc(callback);
    mt::on_realloc(callback);
    mt::on_calloc(callback);
    int failures = 0;

    mt::enable_monitoring();
    for (int i = 0; i < kFrames; ++i) failures += sut->process(left, right, result) != FrameStatus::kOk;
    mt::disable_monitoring();

    mt::on_malloc(nullptr);
    mt::on_realloc(nullptr);
    mt::on_calloc(nullptr);
    EXPECT_EQ(failures, 0);
    EXPECT_EQ(counter.count, 0) << "allocations in " << kFrames << " frames";
}

INSTANTIATE_TEST_SUITE_P(Matchers, ProcessAllocations,
                         ::testing::Values(std::pair{DisparityAlgorithm::kBlockMatching, false},
                                           std::pair{DisparityAlgorithm::kSgbm, false},
                                           std::pair{DisparityAlgorithm::kSgbm3Way, false},
                                           std::pair{DisparityAlgorithm::kBlockMatching, true}));

}  // namespace
}  // namespace canopy::algo
