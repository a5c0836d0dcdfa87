// canopy-bench: latency and accuracy of the perception pipeline at 640x480.
//
// Input (first that applies): --input SEQ (terrain-sequence/1 via
// canopy_sequence), --sim PRESET (canopy_sim renderer, when built), else a
// built-in synthetic textured ground scene with a box obstacle.
// Prints: matcher comparison (our BM, OpenCV StereoBM, SGBM, SGBM_3WAY) with
// accuracy against ground-truth disparity when available; per-stage and
// end-to-end p50/p99/p99.9 latency single-core (one pipeline,
// cv::setNumThreads(0)) and two-core (two pipelines on two threads taking
// alternate frames); OpenCV-only references of single steps; ground and
// label accuracy.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <map>
#include <numeric>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "block_matcher.h"  // algo/src: the matchers' kernels per instruction set
#include "canopy/algo/disparity.h"
#include "canopy/algo/ground_fill.h"
#include "canopy/algo/ground_fit.h"
#include "canopy/algo/ground_geometry.h"
#include "canopy/algo/ground_kmeans.h"
#include "canopy/algo/ground_profile.h"
#include "canopy/algo/labeler.h"
#include "canopy/algo/pipeline.h"
#include "canopy/algo/vdisparity.h"
#include "canopy/common/class_ids.h"
#include "canopy/common/clock.h"
#include "canopy/drivers/sequence.h"
#include "canopy/tools/cli.h"
#include "sgm_matcher.h"
#include "synthetic_scene.h"
#ifdef CANOPY_BENCH_HAVE_SIM
#include "canopy/sim/renderer.h"
#endif

namespace {

using namespace canopy;
using namespace canopy::algo;

constexpr int kDefaultFrames = 300;
constexpr int kDefaultDistinct = 10;  // distinct input frames, cycled
constexpr int kWidthPx = 640;
constexpr int kHeightPx = 480;
constexpr double kBadPx = 1.0;  // "bad pixel" threshold of the disparity error

struct Frame {
    cv::Mat left, right;       // CV_8UC3
    cv::Mat truthDisparityPx;  // CV_32FC1, <= 0 none; empty if unknown
    cv::Mat truthLabels;       // CV_8UC1; empty if unknown
};

struct Input {
    std::string description;
    CameraModel camera;
    double trueHeightM = std::nan("");
    double truePitchDeg = std::nan("");
    std::vector<Frame> frames;
};

struct Options {
    std::string inputDir;
    std::string simPreset;
    int frames = kDefaultFrames;
    int distinct = kDefaultDistinct;
    int numDisparities = 64;
    DisparityAlgorithm pipelineAlgorithm = DisparityAlgorithm::kBlockMatching;
    GroundMethod groundMethod = GroundMethod::kRansac;
};

constexpr const char* kSynopsis =
    "usage: canopy-bench [--input SEQ | --sim PRESET] [--frames N] [--distinct M]\n"
    "                    [--num-disparities D] [--algorithm bm|sgbm|sgbm3way|sgm]\n"
    "                    [--ground-method ransac|kmeans]\n";

constexpr const char* kDescription =
    "Pipeline latency and accuracy benchmark. Input: --input SEQ (a terrain-sequence/1\n"
    "folder, the first M frames loaded and cycled), --sim PRESET (M frames rendered with\n"
    "canopy_sim, if built in), or by default a built-in synthetic ground scene with a box.";

// Fills `o` from argv; nullopt to run, otherwise the exit code.
std::optional<int> parseOptions(int argc, char** argv, Options& o) {
    canopy::tools::CommandLine cli("canopy-bench", kSynopsis, kDescription);
    CLI::App& app = cli.app();
    const std::map<std::string, DisparityAlgorithm> algorithms{
        {"bm", DisparityAlgorithm::kBlockMatching},
        {"sgbm", DisparityAlgorithm::kSgbm},
        {"sgbm3way", DisparityAlgorithm::kSgbm3Way},
        {"sgm", DisparityAlgorithm::kSgm}};
    const std::map<std::string, GroundMethod> groundMethods{{"ransac", GroundMethod::kRansac},
                                                            {"kmeans", GroundMethod::kKmeans}};
    std::string algorithm;
    std::string groundMethod;
    app.add_option("--input", o.inputDir, "terrain-sequence/1 folder");
    app.add_option("--sim", o.simPreset, "canopy-sim preset to render");
    app.add_option("--frames", o.frames, "frames to time")->check(CLI::PositiveNumber);
    app.add_option("--distinct", o.distinct, "distinct input frames, cycled")
        ->check(CLI::PositiveNumber);
    app.add_option("--num-disparities", o.numDisparities, "disparity search range");
    app.add_option("--algorithm", algorithm, "the pipeline's matcher: bm, sgbm, sgbm3way or sgm")
        ->check(CLI::IsMember(algorithms));
    app.add_option("--ground-method", groundMethod, "ransac or kmeans")
        ->check(CLI::IsMember(groundMethods));
    if (auto exit = cli.parse(argc, argv)) return exit;
    if (!algorithm.empty()) o.pipelineAlgorithm = algorithms.at(algorithm);
    if (!groundMethod.empty()) o.groundMethod = groundMethods.at(groundMethod);
    return std::nullopt;
}

const char* algorithmName(DisparityAlgorithm a) {
    switch (a) {
        case DisparityAlgorithm::kBlockMatching:
            return "bm";
        case DisparityAlgorithm::kSgbm:
            return "sgbm";
        case DisparityAlgorithm::kSgbm3Way:
            return "sgbm3way";
        case DisparityAlgorithm::kSgm:
            return "sgm";
    }
    return "?";
}

// ---- inputs ---------------------------------------------------------------

bool loadSequence(const Options& o, Input& in) {
    auto info = drivers::readSequenceInfo(o.inputDir);
    if (!info) {
        std::fprintf(stderr, "canopy-bench: %s\n", info.error().message.c_str());
        return false;
    }
    in.camera.widthPx = info->imageWidthPx;
    in.camera.heightPx = info->imageHeightPx;
    in.camera.focalPx = info->focalPx;
    in.camera.cxPx = info->cxPx;
    in.camera.cyPx = info->cyPx;
    in.camera.baselineM = info->baselineM;
    in.camera.mountHeightM = info->mountHeightM;
    in.camera.mountPitchDeg = info->mountPitchDeg;
    const int count = std::min(o.distinct, info->frameCount);
    for (int i = 0; i < count; ++i) {
        Frame f;
        auto l = drivers::readFrameImage(
            drivers::framePath(o.inputDir, drivers::SequenceStream::kLeft, i), in.camera.widthPx,
            in.camera.heightPx, CV_8UC3);
        auto r = drivers::readFrameImage(
            drivers::framePath(o.inputDir, drivers::SequenceStream::kRight, i), in.camera.widthPx,
            in.camera.heightPx, CV_8UC3);
        if (!l || !r) {
            std::fprintf(stderr, "canopy-bench: %s\n",
                         (!l ? l.error() : r.error()).message.c_str());
            return false;
        }
        f.left = *l;
        f.right = *r;
        auto d = drivers::readFrameImage(
            drivers::framePath(o.inputDir, drivers::SequenceStream::kDisparity, i),
            in.camera.widthPx, in.camera.heightPx, CV_16UC1);
        if (d) drivers::decodeDisparityPng(*d, f.truthDisparityPx);
        auto lab = drivers::readFrameImage(
            drivers::framePath(o.inputDir, drivers::SequenceStream::kLabels, i), in.camera.widthPx,
            in.camera.heightPx, CV_8UC1);
        if (lab) f.truthLabels = *lab;
        in.frames.push_back(std::move(f));
    }
    in.description = "sequence " + o.inputDir + " (" + std::to_string(count) + " distinct frames)";
    if (!info->rectified)
        std::printf("note: sequence is raw; the bench feeds it without rectification\n");
    return !in.frames.empty();
}

#ifdef CANOPY_BENCH_HAVE_SIM
bool renderSim(const Options& o, Input& in) {
    sim::SimConfig config;
    config.preset = o.simPreset;
    auto renderer = sim::Renderer::create(config);
    if (!renderer) {
        std::fprintf(stderr, "canopy-bench: %s\n", renderer.error().message.c_str());
        return false;
    }
    const drivers::SequenceInfo info = renderer->sequenceInfo(o.distinct);
    in.camera.widthPx = info.imageWidthPx;
    in.camera.heightPx = info.imageHeightPx;
    in.camera.focalPx = info.focalPx;
    in.camera.cxPx = info.cxPx;
    in.camera.cyPx = info.cyPx;
    in.camera.baselineM = info.baselineM;
    in.camera.mountHeightM = info.mountHeightM;
    in.camera.mountPitchDeg = info.mountPitchDeg;
    // Truth from the rendered poses (mount plus jitter), in the world frame: on
    // sloped presets the fit measures pitch and height relative to the slope.
    double sumZ = 0, sumPitch = 0;
    for (int i = 0; i < o.distinct; ++i) {
        const sim::CameraPose pose = renderer->cameraPose(i);
        sumZ += pose.positionM[2];
        sumPitch += std::asin(std::clamp(pose.zAxis[2], -1.0, 1.0)) * 180.0 / M_PI;
    }
    in.trueHeightM = sumZ / o.distinct;
    in.truePitchDeg = sumPitch / o.distinct;
    for (int i = 0; i < o.distinct; ++i) {
        sim::RenderedFrame r;
        renderer->render(i, r);
        in.frames.push_back(
            {r.left.clone(), r.right.clone(), r.disparityPx.clone(), r.labels.clone()});
    }
    in.description = "canopy_sim preset '" + o.simPreset + "' (" + std::to_string(o.distinct) +
                     " distinct frames)";
    return true;
}
#endif

void makeSynthetic(const Options& o, Input& in) {
    test::SceneSpec scene;
    scene.camera = test::scaledCamera(kWidthPx, kHeightPx);
    in.camera = scene.camera;
    in.trueHeightM = scene.trueHeightM;
    in.truePitchDeg = scene.truePitchDeg;
    const int count = std::min(o.distinct, 3);  // rendering is slow-ish; texture seed varies
    for (int i = 0; i < count; ++i) {
        Frame f;
        test::renderStereoPair(scene, static_cast<uint32_t>(11 + i), f.left, f.right, 0.8);
        f.truthDisparityPx = test::analyticDisparity(scene);
        f.truthLabels = test::analyticLabels(scene);
        in.frames.push_back(std::move(f));
    }
    in.description = "synthetic flat ground + box, h 1.3 m, pitch -15 deg, right gain 0.8 (" +
                     std::to_string(count) + " distinct frames)";
}

// ---- statistics -------------------------------------------------------------

struct Percentiles {
    double p50 = 0, p99 = 0, p999 = 0, mean = 0, max = 0;
};

Percentiles percentilesMs(std::vector<int64_t> ns) {
    Percentiles p;
    if (ns.empty()) return p;
    std::sort(ns.begin(), ns.end());
    auto at = [&](double q) {
        const auto idx = static_cast<size_t>(std::ceil(q * static_cast<double>(ns.size()))) - 1;
        return static_cast<double>(ns[std::min(idx, ns.size() - 1)]) / kNsPerMs;
    };
    p.p50 = at(0.5);
    p.p99 = at(0.99);
    p.p999 = at(0.999);
    p.max = static_cast<double>(ns.back()) / kNsPerMs;
    p.mean = std::accumulate(ns.begin(), ns.end(), 0.0) / static_cast<double>(ns.size()) / kNsPerMs;
    return p;
}

void printRow(const char* name, const Percentiles& p) {
    std::printf("  %-28s %8.2f %8.2f %8.2f %8.2f %8.2f\n", name, p.mean, p.p50, p.p99, p.p999,
                p.max);
}

void printHeader() {
    std::printf("  %-28s %8s %8s %8s %8s %8s   (ms)\n", "step", "mean", "p50", "p99", "p99.9",
                "max");
}

template <typename F>
std::vector<int64_t> timeRuns(int runs, F&& f) {
    std::vector<int64_t> ns;
    ns.reserve(static_cast<size_t>(runs));
    for (int i = 0; i < runs; ++i) {
        const int64_t t0 = monotonicNs();
        f(i);
        ns.push_back(monotonicNs() - t0);
    }
    return ns;
}

struct DisparityAccuracy {
    double validFraction = 0;   // of pixels with truth
    double meanAbsErrorPx = 0;  // on valid pixels with truth
    double badFraction = 0;     // valid pixels with error > kBadPx
};

DisparityAccuracy disparityAccuracy(const cv::Mat& est, const cv::Mat& truth, int numDisparities) {
    DisparityAccuracy a;
    if (truth.empty()) return a;
    long withTruth = 0, valid = 0, bad = 0;
    double sumErr = 0;
    for (int v = 0; v < est.rows; ++v)
        for (int u = numDisparities; u < est.cols;
             ++u) {  // left border: no search range for any matcher
            const auto t = static_cast<double>(truth.at<float>(v, u));
            if (!(t > 0.0) || t >= numDisparities) continue;
            ++withTruth;
            const auto e = static_cast<double>(est.at<float>(v, u));
            if (!(e > 0.0)) continue;
            ++valid;
            sumErr += std::abs(e - t);
            bad += std::abs(e - t) > kBadPx;
        }
    a.validFraction = withTruth ? static_cast<double>(valid) / static_cast<double>(withTruth) : 0;
    a.meanAbsErrorPx = valid ? sumErr / static_cast<double>(valid) : 0;
    a.badFraction = valid ? static_cast<double>(bad) / static_cast<double>(valid) : 0;
    return a;
}

// ---- sections ---------------------------------------------------------------

void compareMatchers(const Input& in, const Options& o, const std::vector<cv::Mat>& leftGray,
                     const std::vector<cv::Mat>& rightGray) {
    const cv::Size size(in.camera.widthPx, in.camera.heightPx);
    const int runs = std::min(o.frames, 60);
    std::printf("\nDisparity matchers, %dx%d, %d disparities, %d runs each (single thread)\n",
                size.width, size.height, o.numDisparities, runs);
    std::printf("  %-34s %8s %8s %8s %9s %8s %8s\n", "matcher", "mean ms", "p50", "p99", "valid %",
                "MAE px", "bad1 %");
    auto report = [&](const char* name, const std::vector<int64_t>& ns,
                      const cv::Mat& lastDisparity, size_t lastFrame) {
        const Percentiles p = percentilesMs(ns);
        const DisparityAccuracy a = disparityAccuracy(
            lastDisparity, in.frames[lastFrame].truthDisparityPx, o.numDisparities);
        std::printf("  %-34s %8.2f %8.2f %8.2f %9.1f %8.3f %8.1f\n", name, p.mean, p.p50, p.p99,
                    100 * a.validFraction, a.meanAbsErrorPx, 100 * a.badFraction);
    };
    const size_t n = leftGray.size();
    // sgm: the block size is only the texture check's window (11: the default).
    for (auto algorithm : {DisparityAlgorithm::kBlockMatching, DisparityAlgorithm::kSgbm,
                           DisparityAlgorithm::kSgbm3Way, DisparityAlgorithm::kSgm}) {
        const bool sgbm =
            algorithm == DisparityAlgorithm::kSgbm || algorithm == DisparityAlgorithm::kSgbm3Way;
        for (int block : {sgbm ? 5 : 11, sgbm ? 7 : 15}) {
            DisparityParams p;
            p.algorithm = algorithm;
            p.numDisparities = o.numDisparities;
            p.blockSizePx = block;
            auto stage = DisparityStage::create(p, size);
            if (!stage) {
                std::printf("  %s: %s\n", algorithmName(algorithm), stage.error().message.c_str());
                continue;
            }
            cv::Mat disparity;
            stage->compute(leftGray[0], rightGray[0], disparity);
            const auto ns = timeRuns(runs, [&](int i) {
                stage->compute(leftGray[static_cast<size_t>(i) % n],
                               rightGray[static_cast<size_t>(i) % n], disparity);
            });
            const std::string name = std::string("DisparityStage ") + algorithmName(algorithm) +
                                     " block " + std::to_string(block);
            report(name.c_str(), ns, disparity, static_cast<size_t>(runs - 1) % n);
        }
    }
    // OpenCV-only reference: StereoBM alone (XSOBEL prefilter, no LR check) -> float px.
    auto bm = cv::StereoBM::create(o.numDisparities, 11);
    bm->setPreFilterType(cv::StereoBM::PREFILTER_XSOBEL);
    bm->setUniquenessRatio(10);
    bm->setSpeckleWindowSize(100);
    bm->setSpeckleRange(32);
    cv::Mat disp16, disparity;
    bm->compute(leftGray[0], rightGray[0], disp16);
    const auto ns = timeRuns(runs, [&](int i) {
        bm->compute(leftGray[static_cast<size_t>(i) % n], rightGray[static_cast<size_t>(i) % n],
                    disp16);
    });
    disp16.convertTo(disparity, CV_32F, 1.0 / 16.0);
    report("reference cv::StereoBM block 11", ns, disparity, static_cast<size_t>(runs - 1) % n);

    // Our matcher's row kernels alone (prefiltered input, the stage's default
    // rules), once per instruction set built and supported here; the stage
    // uses the best one.
    constexpr int kCap = 31, kBlockPx = 11;
    constexpr int16_t kInvalid16 = -16;
    const DisparityParams defaults;
    std::vector<cv::Mat> leftPre(n), rightPre(n);
    for (size_t i = 0; i < n; ++i) {
        leftPre[i].create(size, CV_8UC1);
        rightPre[i].create(size, CV_8UC1);
        detail::prefilterXSobel(leftGray[i], kCap, leftPre[i]);
        detail::prefilterXSobel(rightGray[i], kCap, rightPre[i]);
    }
    for (const auto isa : {detail::BmIsa::kBaseline, detail::BmIsa::kAvx2}) {
        detail::BlockMatcher matcher;
        if (!matcher.setIsa(isa)) continue;
        matcher.allocate(size, o.numDisparities, kBlockPx, kCap);
        cv::Mat out16(size, CV_16SC1);
        const auto runMatch = [&](int i) {
            matcher.match(leftPre[static_cast<size_t>(i) % n], rightPre[static_cast<size_t>(i) % n],
                          defaults.uniquenessRatioPct, defaults.lrMaxDiffPx, true, kInvalid16,
                          out16);
        };
        runMatch(0);
        const auto kernelNs = timeRuns(runs, runMatch);
        out16.convertTo(disparity, CV_32F, 1.0 / 16.0);
        disparity.setTo(0.0F, disparity < 0.0F);
        const std::string name = std::string("BlockMatcher kernels ") + detail::bmIsaName(isa) +
                                 (isa == detail::bmBestIsa() ? " (used)" : "");
        report(name.c_str(), kernelNs, disparity, static_cast<size_t>(runs - 1) % n);
    }
    for (const auto isa : {detail::BmIsa::kBaseline, detail::BmIsa::kAvx2}) {
        detail::SgmMatcher matcher;
        if (!matcher.setIsa(isa)) continue;
        matcher.allocate(size, o.numDisparities);
        cv::Mat out16(size, CV_16SC1);
        const auto runMatch = [&](int i) {
            matcher.match(leftGray[static_cast<size_t>(i) % n],
                          rightGray[static_cast<size_t>(i) % n], defaults.uniquenessRatioPct,
                          defaults.lrMaxDiffPx, true, kInvalid16, out16);
        };
        runMatch(0);
        const auto kernelNs = timeRuns(runs, runMatch);
        out16.convertTo(disparity, CV_32F, 1.0 / 16.0);
        disparity.setTo(0.0F, disparity < 0.0F);
        const std::string name = std::string("SgmMatcher kernels ") + detail::bmIsaName(isa) +
                                 (isa == detail::bmBestIsa() ? " (used)" : "");
        report(name.c_str(), kernelNs, disparity, static_cast<size_t>(runs - 1) % n);
    }
}

PipelineConfig pipelineConfig(const Input& in, const Options& o) {
    PipelineConfig c;
    c.camera = in.camera;
    c.disparity.algorithm = o.pipelineAlgorithm;
    c.disparity.numDisparities = o.numDisparities;
    c.ground.method = o.groundMethod;
    return c;
}

struct GroundStats {
    int valid = 0;
    double sumH = 0, sumH2 = 0, sumP = 0, sumP2 = 0;
    void add(const GroundEstimate& g) {
        if (!g.valid) return;
        ++valid;
        sumH += g.cameraHeightM;
        sumH2 += g.cameraHeightM * g.cameraHeightM;
        sumP += g.cameraPitchDeg;
        sumP2 += g.cameraPitchDeg * g.cameraPitchDeg;
    }
};

struct LabelStats {
    long groundTruth = 0, groundHit = 0, obstacleTruth = 0, obstacleHit = 0, labelled = 0,
         labelledWrong = 0;
    void add(const cv::Mat& labels, const cv::Mat& truth) {
        if (truth.empty()) return;
        for (int v = 0; v < labels.rows; ++v)
            for (int u = 0; u < labels.cols; ++u) {
                const uint8_t t = truth.at<uint8_t>(v, u), l = labels.at<uint8_t>(v, u);
                const bool tObstacle =
                    t == toByte(ClassId::kObstacle) || t == toByte(ClassId::kTrunk);
                const bool lObstacle =
                    l == toByte(ClassId::kObstacle) || l == toByte(ClassId::kTrunk);
                if (t == toByte(ClassId::kGround)) {
                    ++groundTruth;
                    groundHit += l == toByte(ClassId::kGround);
                }
                if (tObstacle) {
                    ++obstacleTruth;
                    obstacleHit += lObstacle;
                }
                if (l != toByte(ClassId::kUnknown) && t != toByte(ClassId::kIgnore) &&
                    t != toByte(ClassId::kUnknown)) {
                    ++labelled;
                    labelledWrong +=
                        (l == toByte(ClassId::kGround)) != (t == toByte(ClassId::kGround));
                }
            }
    }
};

void singleCore(const Input& in, const Options& o) {
    auto created = Pipeline::create(pipelineConfig(in, o));
    if (!created) {
        std::printf("pipeline: %s\n", created.error().message.c_str());
        return;
    }
    auto& pipeline = *created;
    FrameResult result;
    pipeline->prepareResult(result);
    const size_t n = in.frames.size();
    (void)pipeline->process(in.frames[0].left, in.frames[0].right, result);  // warm-up
    // By stageIndex(); the kPipelineStages entries are used.
    std::vector<std::vector<int64_t>> stageNs(kStageCount);
    GroundStats ground;
    LabelStats labels;
    const int64_t wall0 = monotonicNs();
    const auto total = timeRuns(o.frames, [&](int i) {
        const Frame& f = in.frames[static_cast<size_t>(i) % n];
        (void)pipeline->process(f.left, f.right, result);
        for (const Stage s : kPipelineStages)
            stageNs[stageIndex(s)].push_back(result.stageNs[stageIndex(s)]);
        if (static_cast<size_t>(i) < n) {
            ground.add(result.ground);
            labels.add(result.labels, f.truthLabels);
        }
    });
    const double wallS = static_cast<double>(monotonicNs() - wall0) / kNsPerS;
    std::printf(
        "\nPipeline, single core (cv::setNumThreads(0)), matcher %s, ground %s, %d frames\n",
        algorithmName(o.pipelineAlgorithm),
        o.groundMethod == GroundMethod::kKmeans ? "kmeans" : "ransac", o.frames);
    printHeader();
    for (const Stage s : kPipelineStages)
        printRow(stageName(s), percentilesMs(stageNs[stageIndex(s)]));
    const Percentiles e2e = percentilesMs(total);
    printRow("end-to-end", e2e);
    std::printf("  max sustained: %.1f fps (1 / mean), measured throughput %.1f fps\n",
                1000.0 / e2e.mean, o.frames / wallS);
    if (ground.valid > 0) {
        const double mh = ground.sumH / ground.valid, mp = ground.sumP / ground.valid;
        std::printf(
            "  ground: valid %d/%zu distinct frames, height %.3f m (sd %.3f), pitch %.2f deg (sd "
            "%.2f)",
            ground.valid, n, mh, std::sqrt(std::max(0.0, ground.sumH2 / ground.valid - mh * mh)),
            mp, std::sqrt(std::max(0.0, ground.sumP2 / ground.valid - mp * mp)));
        if (!std::isnan(in.trueHeightM))
            std::printf("; truth %.3f m, %.2f deg", in.trueHeightM, in.truePitchDeg);
        std::printf("\n");
    } else {
        std::printf("  ground: no valid fit on %zu distinct frames\n", n);
    }
    // The same fit on ground-truth disparity separates fit error from matcher error.
    GroundStats truthGround;
    for (const Frame& f : in.frames) {
        if (f.truthDisparityPx.empty()) continue;
        cv::Mat vdisp, udisp;
        allocateHistograms(f.truthDisparityPx.size(), o.numDisparities, vdisp, udisp);
        computeUVDisparity(f.truthDisparityPx, vdisp, udisp);
        auto fitter = GroundFitter::create(GroundParams{}, in.camera, o.numDisparities);
        if (fitter) truthGround.add(fitter->fit(vdisp));
    }
    if (truthGround.valid > 0)
        std::printf("  ground fit on truth disparity: height %.3f m, pitch %.2f deg (mean of %d)\n",
                    truthGround.sumH / truthGround.valid, truthGround.sumP / truthGround.valid,
                    truthGround.valid);
    if (labels.groundTruth > 0)
        std::printf(
            "  labels: ground recall %.1f %%, obstacle(+trunk) recall %.1f %%, ground/non-ground "
            "error on labelled px %.1f %%\n",
            100.0 * labels.groundHit / labels.groundTruth,
            labels.obstacleTruth ? 100.0 * labels.obstacleHit / labels.obstacleTruth : 0.0,
            labels.labelled ? 100.0 * labels.labelledWrong / labels.labelled : 0.0);
}

void twoCore(const Input& in, const Options& o) {
    struct Worker {
        std::unique_ptr<Pipeline> pipeline;
        FrameResult result;
        std::vector<int64_t> ns;
    };
    Worker workers[2];
    for (auto& w : workers) {
        auto created = Pipeline::create(pipelineConfig(in, o));
        if (!created) return;
        w.pipeline = std::move(*created);
        w.pipeline->prepareResult(w.result);
        (void)w.pipeline->process(in.frames[0].left, in.frames[0].right, w.result);
    }
    const size_t n = in.frames.size();
    const int64_t wall0 = monotonicNs();
    std::thread threads[2];
    for (int t = 0; t < 2; ++t)
        threads[t] = std::thread([&, t] {
            Worker& w = workers[t];
            for (int i = t; i < o.frames; i += 2) {
                const Frame& f = in.frames[static_cast<size_t>(i) % n];
                const int64_t t0 = monotonicNs();
                (void)w.pipeline->process(f.left, f.right, w.result);
                w.ns.push_back(monotonicNs() - t0);
            }
        });
    for (auto& th : threads) th.join();
    const double wallS = static_cast<double>(monotonicNs() - wall0) / kNsPerS;
    std::vector<int64_t> all = workers[0].ns;
    all.insert(all.end(), workers[1].ns.begin(), workers[1].ns.end());
    std::printf("\nPipeline, two cores (two instances, alternate frames), %d frames\n", o.frames);
    printHeader();
    printRow("end-to-end per frame", percentilesMs(all));
    std::printf(
        "  max sustained: %.1f fps (measured throughput; machine has %u hardware threads)\n",
        o.frames / wallS, std::thread::hardware_concurrency());
}

// Ground steps beside OpenCV-only equivalents: our K-means (k-means++,
// fixed seed, preallocated) vs cv::kmeans on the same features, our
// RANSAC line vs cv::fitLine (Huber) on the V-disparity cells, our
// per-pixel labelling + fill vs the same threshold with cv:: matrix
// expressions, the fill beside cv::morphologyEx closing; the profile has
// no OpenCV equivalent.
void groundReferences(const Input& in, const Options& o, const cv::Mat& disparity,
                      const cv::Mat& vdisp, const cv::Mat& udisp, int runs) {
    GroundParams gp;
    auto fitter = GroundFitter::create(gp, in.camera, o.numDisparities);
    auto kmeans = KmeansGroundFitter::create(gp, in.camera, o.numDisparities);
    auto profile = GroundProfile::create(gp, in.camera.heightPx);
    auto labeler = PixelLabeler::create(gp, disparity.size());
    auto filler = GroundFiller::create(gp, disparity.size());
    if (!fitter || !kmeans || !profile || !labeler || !filler) return;
    const cv::Mat& colour = in.frames[0].left;
    printRow("ground RANSAC fit (ours)",
             percentilesMs(timeRuns(runs, [&](int) { (void)fitter->fit(vdisp); })));
    std::vector<cv::Point2f> cells;
    for (int v = 0; v < vdisp.rows; ++v)
        for (int d = 1; d < vdisp.cols; ++d)
            if (vdisp.at<int>(v, d) > 0)
                cells.emplace_back(static_cast<float>(d), static_cast<float>(v));
    cv::Vec4f fitted;
    printRow("cv::fitLine HUBER (V cells)", percentilesMs(timeRuns(runs, [&](int) {
                 cv::fitLine(cells, fitted, cv::DIST_HUBER, 0, 0.01, 0.01);
             })));
    printRow("ground K-means fit (ours, K=5)", percentilesMs(timeRuns(runs, [&](int) {
                 (void)kmeans->fit(colour, disparity, vdisp, udisp, *fitter);
             })));
    // cv::kmeans on the same features (hue, saturation, scaled disparity of
    // the sampled lower half), 10 iterations / eps 1, k-means++ seeding.
    cv::Mat hsv;
    cv::cvtColor(colour, hsv, cv::COLOR_BGR2HSV);
    cv::Mat features(0, 3, CV_32F);
    for (int v = disparity.rows / 2; v < disparity.rows; v += gp.kmeansSampleStep)
        for (int u = 0; u < disparity.cols; u += gp.kmeansSampleStep) {
            const float d = disparity.at<float>(v, u);
            if (!(d > 0.0f)) continue;
            const cv::Vec3b p = hsv.at<cv::Vec3b>(v, u);
            const float row[3] = {static_cast<float>(p[0]), static_cast<float>(p[1]),
                                  d * 255.0f / static_cast<float>(o.numDisparities)};
            features.push_back(cv::Mat(1, 3, CV_32F, const_cast<float*>(row)));
        }
    cv::Mat clusterIds, centres;
    if (features.rows >= gp.kmeansClusters)
        printRow("cv::kmeans (same features)", percentilesMs(timeRuns(runs, [&](int) {
                     cv::kmeans(features, gp.kmeansClusters, clusterIds,
                                cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT,
                                                 gp.kmeansIterations, gp.kmeansEpsilon),
                                1, cv::KMEANS_PP_CENTERS, centres);
                 })));
    const GroundGeometry geometry = GroundGeometry::fromPrior(in.camera);
    printRow(
        "ground profile (ours)",
        percentilesMs(timeRuns(runs, [&](int) { profile->build(vdisp, geometry.line(), true); })));
    cv::Mat labels(disparity.size(), CV_8UC1), confidence(disparity.size(), CV_8UC1);
    profile->build(vdisp, geometry.line(), true);
    printRow("labelPixels + foot (ours)", percentilesMs(timeRuns(runs, [&](int) {
                 labeler->label(disparity, geometry, *profile, labels, confidence);
             })));
    // OpenCV-only labelling: height = h - B*k(v)/d as matrix expressions.
    cv::Mat rowFactor(disparity.rows, 1, CV_32F);
    for (int v = 0; v < disparity.rows; ++v)
        rowFactor.at<float>(v) =
            static_cast<float>(in.camera.baselineM * geometry.rowHeightFactor(v));
    cv::Mat rowFactors = cv::repeat(rowFactor, 1, disparity.cols), height, groundMask;
    printRow("cv:: matrix-expression labels", percentilesMs(timeRuns(runs, [&](int) {
                 cv::divide(rowFactors, disparity, height);
                 height = geometry.heightM() - height;
                 groundMask = (cv::abs(height) <= gp.maxHeightAboveGroundM) & (disparity > 0.0f);
             })));
    cv::Mat filledLabels = labels.clone();
    printRow("ground fill (ours)", percentilesMs(timeRuns(runs, [&](int) {
                 labels.copyTo(filledLabels);
                 filler->fill(colour, disparity, profile->horizonRow(), filledLabels, confidence);
             })));
    cv::Mat closed;
    const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(15, 15));
    printRow("cv::morphologyEx close 15x15", percentilesMs(timeRuns(runs, [&](int) {
                 cv::morphologyEx(labels == 1, closed, cv::MORPH_CLOSE, kernel);
             })));
}

void references(const Input& in, const Options& o, const std::vector<cv::Mat>& leftGray,
                const std::vector<cv::Mat>& rightGray) {
    const int runs = std::min(o.frames, 100);
    const cv::Size size(in.camera.widthPx, in.camera.heightPx);
    std::printf("\nOpenCV-only references of single steps, %d runs\n", runs);
    printHeader();
    cv::Mat gray;
    printRow("cv::cvtColor BGR2GRAY", percentilesMs(timeRuns(runs, [&](int) {
                 cv::cvtColor(in.frames[0].left, gray, cv::COLOR_BGR2GRAY);
             })));
    // Rectification with identity-like maps: cv::remap (fixed point) on BGR and on grey.
    cv::Mat k = (cv::Mat_<double>(3, 3) << in.camera.focalPx, 0, in.camera.cxPx, 0,
                 in.camera.focalPx, in.camera.cyPx, 0, 0, 1);
    cv::Mat d = (cv::Mat_<double>(1, 5) << -0.05, 0.01, 0, 0, 0);
    cv::Mat m1, m2, out;
    cv::initUndistortRectifyMap(k, d, cv::Mat(), k, size, CV_16SC2, m1, m2);
    printRow("cv::remap BGR", percentilesMs(timeRuns(runs, [&](int) {
                 cv::remap(in.frames[0].left, out, m1, m2, cv::INTER_LINEAR);
             })));
    printRow("cv::remap grey", percentilesMs(timeRuns(runs, [&](int) {
                 cv::remap(leftGray[0], out, m1, m2, cv::INTER_LINEAR);
             })));
    // Pipeline rectify stage with a calibration (our table remap, both sides).
    {
        PipelineConfig c = pipelineConfig(in, o);
        c.calibration = {k,
                         d,
                         k.clone(),
                         d.clone(),
                         cv::Mat::eye(3, 3, CV_64F),
                         (cv::Mat_<double>(3, 1) << -in.camera.baselineM, 0, 0)};
        auto p = Pipeline::create(c);
        if (p) {
            FrameResult r;
            (*p)->prepareResult(r);
            std::vector<int64_t> ns;
            for (int i = 0; i < runs; ++i) {
                (void)(*p)->process(in.frames[0].left, in.frames[0].right, r);
                ns.push_back(r.stageNs[stageIndex(Stage::kRectify)]);
            }
            printRow("pipeline rectify (2 sides)", percentilesMs(ns));
        }
    }
    // V-disparity: plain loop (ours, also fills U-disparity) vs cv::calcHist per row.
    DisparityParams dp;
    dp.numDisparities = o.numDisparities;
    auto stage = DisparityStage::create(dp, size);
    cv::Mat disparity;
    stage->compute(leftGray[0], rightGray[0], disparity);
    cv::Mat vdisp, udisp;
    allocateHistograms(size, o.numDisparities, vdisp, udisp);
    printRow(
        "computeUVDisparity (V+U)",
        percentilesMs(timeRuns(runs, [&](int) { computeUVDisparity(disparity, vdisp, udisp); })));
    const int channels[] = {0};
    const int bins[] = {o.numDisparities};
    const float range[] = {0.5f, o.numDisparities + 0.5f};
    const float* ranges[] = {range};
    cv::Mat hist;
    printRow("cv::calcHist per row (V)", percentilesMs(timeRuns(runs, [&](int) {
                 for (int v = 0; v < disparity.rows; ++v) {
                     const cv::Mat row = disparity.row(v);
                     cv::calcHist(&row, 1, channels, cv::Mat(), hist, 1, bins, ranges);
                 }
             })));
    groundReferences(in, o, disparity, vdisp, udisp, runs);
}

int run(int argc, char** argv) {
    Options o;
    if (auto exit = parseOptions(argc, argv, o)) return *exit;
    cv::setNumThreads(0);
    Input in;
    if (!o.inputDir.empty()) {
        if (!loadSequence(o, in)) return 1;
    } else if (!o.simPreset.empty()) {
#ifdef CANOPY_BENCH_HAVE_SIM
        if (!renderSim(o, in)) return 1;
#else
        std::fprintf(stderr, "canopy-bench: built without canopy_sim; use --input SEQ\n");
        return 2;
#endif
    } else {
        makeSynthetic(o, in);
    }
    std::printf("canopy-bench: %s, %dx%d, f %.1f px, B %.3f m\n", in.description.c_str(),
                in.camera.widthPx, in.camera.heightPx, in.camera.focalPx, in.camera.baselineM);
    std::vector<cv::Mat> leftGray, rightGray;
    for (const Frame& f : in.frames) {
        leftGray.emplace_back();
        rightGray.emplace_back();
        cv::cvtColor(f.left, leftGray.back(), cv::COLOR_BGR2GRAY);
        cv::cvtColor(f.right, rightGray.back(), cv::COLOR_BGR2GRAY);
    }
    compareMatchers(in, o, leftGray, rightGray);
    singleCore(in, o);
    twoCore(in, o);
    references(in, o, leftGray, rightGray);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    try {
        return run(argc, argv);
    } catch (const std::exception& e) {  // OpenCV or std errors: report, do not abort
        std::fprintf(stderr, "canopy-bench: %s\n", e.what());
        return 1;
    }
}
