// Issue 19, "every bad input refused": sequence.yaml and calibration files
// with non-finite or implausible numbers are refused with the file, the key
// and the value named; good files, and a sequence without polarizers, load.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "../firmware_service/process_harness.h"
#include "canopy/common/clock.h"
#include "canopy/drivers/replay_source.h"
#include "canopy/drivers/sequence.h"
#include "canopy/drivers/stereo_calibration.h"
#include "canopy/service/pipeline_factory.h"

namespace canopy::drivers {
namespace {

constexpr int kWidthPx = 64;
constexpr int kHeightPx = 48;
constexpr double kFps = 20.0;
constexpr double kFocalPx = 50.0;
constexpr double kBaselineM = 0.12;
constexpr int kFrames = 3;
constexpr int kCalibWidthPx = 640;
constexpr int kCalibHeightPx = 480;
constexpr double kCalibFocalPx = 400.0;
constexpr int64_t kTimeoutNs = 2 * kNsPerS;
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

SequenceInfo goodInfo() {
    SequenceInfo info;
    info.imageWidthPx = kWidthPx;
    info.imageHeightPx = kHeightPx;
    info.fps = kFps;
    info.focalPx = kFocalPx;
    info.cxPx = kWidthPx / 2.0;
    info.cyPx = kHeightPx / 2.0;
    info.baselineM = kBaselineM;
    info.mountHeightM = 1.3;
    info.mountPitchDeg = -15.0;
    info.polarizerLeftDeg = 0.0;
    info.polarizerRightDeg = 90.0;
    info.frameCount = kFrames;
    return info;
}

cv::Mat cameraMatrix() {
    return (cv::Mat_<double>(3, 3) << kCalibFocalPx, 0, kCalibWidthPx / 2.0, 0, kCalibFocalPx,
            kCalibHeightPx / 2.0, 0, 0, 1);
}

StereoCalibrationResult goodCalibration() {
    StereoCalibrationResult r;
    r.imageSize = cv::Size(kCalibWidthPx, kCalibHeightPx);
    r.K1 = cameraMatrix();
    r.K2 = cameraMatrix();
    r.D1 = cv::Mat::zeros(1, 5, CV_64F);
    r.D2 = cv::Mat::zeros(1, 5, CV_64F);
    r.R = cv::Mat::eye(3, 3, CV_64F);
    r.T = (cv::Mat_<double>(3, 1) << -kBaselineM, 0, 0);
    return r;
}

// A raw sequence carries the same matrices as a calibration file.
SequenceInfo rawInfo(const StereoCalibrationResult& c) {
    SequenceInfo info = goodInfo();
    info.rectified = false;
    info.K1 = c.K1;
    info.D1 = c.D1;
    info.K2 = c.K2;
    info.D2 = c.D2;
    info.R = c.R;
    info.T = c.T;
    return info;
}

std::filesystem::path infoFile(const test::TempDir& dir) {
    return dir.path() / "sequence.yaml";
}

Result<SequenceInfo> writeAndRead(const test::TempDir& dir, const SequenceInfo& info) {
    EXPECT_TRUE(writeSequenceInfo(dir.path(), info).ok());
    return readSequenceInfo(dir.path());
}

std::string yamlWith(const std::string& key, const std::string& value) {
    const std::vector<std::pair<std::string, std::string>> keys = {
        {"format", "\"terrain-sequence/1\""},
        {"image_width", std::to_string(kWidthPx)},
        {"image_height", std::to_string(kHeightPx)},
        {"fps", "20."},
        {"rectified", "1"},
        {"focal_px", "50."},
        {"cx", "32."},
        {"cy", "24."},
        {"baseline_m", "0.12"},
        {"mount_height_m", "1.3"},
        {"mount_pitch_deg", "-15."},
        {"polarizer_left_deg", "0."},
        {"polarizer_right_deg", "90."},
        {"frame_count", std::to_string(kFrames)},
    };
    std::string text = "%YAML:1.0\n---\n";
    for (const auto& [k, v] : keys) text += k + ": " + (k == key ? value : v) + "\n";
    return text;
}

void writeFrames(const std::filesystem::path& dir) {
    const cv::Mat img(kHeightPx, kWidthPx, CV_8UC3, cv::Scalar::all(128));
    for (int f = 0; f < kFrames; ++f) {
        cv::imwrite(framePath(dir, SequenceStream::kLeft, f).string(), img);
        cv::imwrite(framePath(dir, SequenceStream::kRight, f).string(), img);
    }
}

Result<algo::StereoCalibration> writeAndLoad(const test::TempDir& dir,
                                             const StereoCalibrationResult& c) {
    EXPECT_TRUE(writeStereoCalibration(c, dir.path() / "calibration.yaml").ok());
    return service::loadStereoCalibration(dir.path() / "calibration.yaml", kCalibWidthPx,
                                          kCalibHeightPx);
}

template <typename T>
void expectRefused(const Result<T>& sut, const std::filesystem::path& file,
                   const std::string& what) {
    ASSERT_FALSE(sut.ok()) << what;
    EXPECT_EQ(sut.error().message, file.string() + ": " + what);
}

TEST(SequenceValidation, GoodSequenceIsAccepted) {
    test::TempDir dir;

    auto sut = writeAndRead(dir, goodInfo());

    ASSERT_TRUE(sut.ok()) << sut.error().message;
    EXPECT_TRUE(sut->hasPolarizers());
    EXPECT_TRUE(sut->referenceIsLeft());
}

TEST(SequenceValidation, SequenceWithoutPolarizersIsAccepted) {
    test::TempDir dir;
    SequenceInfo info = goodInfo();
    info.polarizerLeftDeg = kNoPolarizerDeg;
    info.polarizerRightDeg = kNoPolarizerDeg;

    auto sut = writeAndRead(dir, info);

    ASSERT_TRUE(sut.ok()) << sut.error().message;
    EXPECT_FALSE(sut->hasPolarizers());
}

TEST(SequenceValidation, GoodRawSequenceIsAccepted) {
    test::TempDir dir;

    auto sut = writeAndRead(dir, rawInfo(goodCalibration()));

    ASSERT_TRUE(sut.ok()) << sut.error().message;
}

TEST(SequenceValidation, ImplausibleNumbersAreRefusedNamingKeyAndValue) {
    const std::pair<std::string, std::string> kBad[][2] = {
        {{"fps", "1e12"}, {"fps", "1e+12 Hz is outside [0.1, 1000] Hz"}},
        {{"fps", "1e-12"}, {"fps", "1e-12 Hz is outside [0.1, 1000] Hz"}},
        {{"fps", ".nan"}, {"fps", "nan: must be finite"}},
        {{"fps", ".inf"}, {"fps", "inf: must be finite"}},
        {{"fps", "-.inf"}, {"fps", "-inf: must be finite"}},
        {{"focal_px", ".inf"}, {"focal_px", "inf: must be finite"}},
        {{"focal_px", "0.5"}, {"focal_px", "0.5 px is outside [1, 100000] px"}},
        {{"cx", "1000."}, {"cx", "1000 px is outside [0, 64] px"}},
        {{"cy", "-1."}, {"cy", "-1 px is outside [0, 48] px"}},
        {{"baseline_m", "0."}, {"baseline_m", "0 m is outside [0.001, 10] m"}},
        {{"baseline_m", ".inf"}, {"baseline_m", "inf: must be finite"}},
        {{"mount_height_m", ".inf"}, {"mount_height_m", "inf: must be finite"}},
        {{"mount_height_m", "-0.5"}, {"mount_height_m", "-0.5 m is outside [0, 10] m"}},
        {{"mount_pitch_deg", "120."}, {"mount_pitch_deg", "120 deg is outside [-90, 90] deg"}},
        {{"polarizer_right_deg", ".nan"}, {"polarizer_right_deg", "nan: must be finite"}},
        {{"image_width", "100000"}, {"image_width", "100000 px is outside [1, 16384] px"}},
        {{"image_height", "0"}, {"image_height", "0 px is outside [1, 16384] px"}},
    };
    for (const auto& [input, refusal] : kBad) {
        test::TempDir dir;
        test::writeFile(infoFile(dir), yamlWith(input.first, input.second));

        auto sut = readSequenceInfo(dir.path());

        expectRefused(sut, infoFile(dir), "key '" + refusal.first + "': " + refusal.second);
    }
}

TEST(SequenceValidation, NonFiniteValuesWrittenByTheWriterAreRefused) {
    test::TempDir dir;
    SequenceInfo info = goodInfo();
    info.focalPx = kInf;

    auto sut = writeAndRead(dir, info);

    expectRefused(sut, infoFile(dir), "key 'focal_px': inf: must be finite");
}

TEST(SequenceValidation, BothPolarizersAtZeroIsRefused) {
    test::TempDir dir;
    test::writeFile(infoFile(dir), yamlWith("polarizer_right_deg", "0."));

    auto sut = readSequenceInfo(dir.path());

    expectRefused(sut, infoFile(dir),
                  "key 'polarizer_left_deg': exactly one of polarizer_left_deg / "
                  "polarizer_right_deg must be 0 (or both -1: no polarizers)");
}

TEST(SequenceValidation, RawSequenceWithBadRotationIsRefused) {
    test::TempDir dir;
    StereoCalibrationResult c = goodCalibration();
    c.R = cv::Mat::eye(3, 3, CV_64F) * 2.0;

    auto sut = writeAndRead(dir, rawInfo(c));

    expectRefused(sut, infoFile(dir),
                  "key 'R': not a rotation: R*R^T differs from the identity by 3 (tolerance "
                  "0.001)");
}

TEST(ReplayValidation, HugeFpsIsRefusedByCreateNotACrash) {
    test::TempDir dir;
    test::writeFile(infoFile(dir), yamlWith("fps", "1e12"));
    writeFrames(dir.path());

    auto sut = ReplaySource::create({dir.path()});

    expectRefused(sut, infoFile(dir), "key 'fps': 1e+12 Hz is outside [0.1, 1000] Hz");
}

// Real-time pacing still spaces exposures by whole periods of the valid fps.
TEST(ReplayValidation, ValidSequenceIsPacedByItsPeriod) {
    test::TempDir dir;
    ASSERT_TRUE(writeSequenceInfo(dir.path(), goodInfo()).ok());
    writeFrames(dir.path());
    auto sut = ReplaySource::create({dir.path(), ReplayPacing::kRealTime, false});
    ASSERT_TRUE(sut.ok()) << sut.error().message;
    ASSERT_TRUE((*sut)->start().ok());
    StereoFrame frame;
    frame.allocate(kWidthPx, kHeightPx);
    const int64_t periodNs = static_cast<int64_t>(kNsPerS / kFps);

    std::vector<int64_t> exposuresNs;
    while ((*sut)->read(frame, kTimeoutNs) == FrameStatus::kOk)
        exposuresNs.push_back(frame.captureMonoNs);

    ASSERT_GE(exposuresNs.size(), 2u);
    for (size_t i = 1; i < exposuresNs.size(); ++i) {
        const int64_t gapNs = exposuresNs[i] - exposuresNs[i - 1];
        EXPECT_GE(gapNs, periodNs);
        EXPECT_EQ(gapNs % periodNs, 0) << gapNs;
    }
}

TEST(CalibrationValidation, GoodCalibrationIsAccepted) {
    test::TempDir dir;

    auto sut = writeAndLoad(dir, goodCalibration());

    ASSERT_TRUE(sut.ok()) << sut.error().message;
}

TEST(CalibrationValidation, BadMatricesAreRefusedNamingTheKey) {
    struct Case {
        const char* name;
        void (*spoil)(StereoCalibrationResult&);
        std::string refusal;
    };
    const Case kCases[] = {
        {"all-NaN K1", [](StereoCalibrationResult& c) { c.K1.setTo(kNaN); },
         "key 'K1': element [0][0] is nan, must be finite"},
        {"singular K2 (zeros)", [](StereoCalibrationResult& c) { c.K2.setTo(0.0); },
         "key 'K2': element [2][2] is 0, must be 1"},
        {"K1 not upper-triangular", [](StereoCalibrationResult& c) { c.K1.at<double>(2, 0) = 1.0; },
         "key 'K1': not an upper-triangular camera matrix ([1][0], [2][0], [2][1] must be 0)"},
        {"K1 fx too small", [](StereoCalibrationResult& c) { c.K1.at<double>(0, 0) = 0.5; },
         "key 'K1': fx (element [0][0]) is 0.5 px, outside [1, 100000] px"},
        {"K2 fy negative", [](StereoCalibrationResult& c) { c.K2.at<double>(1, 1) = -400.0; },
         "key 'K2': fy (element [1][1]) is -400 px, outside [1, 100000] px"},
        {"D2 inf", [](StereoCalibrationResult& c) { c.D2.at<double>(0, 3) = kInf; },
         "key 'D2': element [0][3] is inf, must be finite"},
        {"D1 three coefficients",
         [](StereoCalibrationResult& c) { c.D1 = cv::Mat::zeros(1, 3, CV_64F); },
         "key 'D1': 3 coefficients, expected 4, 5, 8, 12 or 14 (OpenCV distortion models)"},
        {"R scaled", [](StereoCalibrationResult& c) { c.R *= 2.0; },
         "key 'R': not a rotation: R*R^T differs from the identity by 3 (tolerance 0.001)"},
        {"R reflection", [](StereoCalibrationResult& c) { c.R.at<double>(2, 2) = -1.0; },
         "key 'R': not a rotation: determinant -1, must be +1"},
        {"NaN T", [](StereoCalibrationResult& c) { c.T.at<double>(1) = kNaN; },
         "key 'T': element [1][0] is nan, must be finite"},
        {"zero baseline", [](StereoCalibrationResult& c) { c.T.setTo(0.0); },
         "key 'T': baseline |T| is 0 m, outside [0.01, 2] m (T in metres)"},
        {"baseline in mm", [](StereoCalibrationResult& c) { c.T *= 1000.0; },
         "key 'T': baseline |T| is 120 m, outside [0.01, 2] m (T in metres)"},
    };
    for (const Case& testCase : kCases) {
        test::TempDir dir;
        StereoCalibrationResult c = goodCalibration();
        testCase.spoil(c);

        auto sut = writeAndLoad(dir, c);

        SCOPED_TRACE(testCase.name);
        expectRefused(sut, dir.path() / "calibration.yaml", testCase.refusal);
    }
}

TEST(CalibrationValidation, RealImageWidthIsRefused) {
    const std::string text =
        "%YAML:1.0\nimage_width: 1.0e300\nimage_height: 480\n"
        "K1: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n  data: [ 400., 0., 320., 0., 400., "
        "240., 0., 0., 1. ]\n"
        "D1: !!opencv-matrix\n  rows: 1\n  cols: 5\n  dt: d\n  data: [ 0., 0., 0., 0., 0. ]\n"
        "K2: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n  data: [ 400., 0., 320., 0., 400., "
        "240., 0., 0., 1. ]\n"
        "D2: !!opencv-matrix\n  rows: 1\n  cols: 5\n  dt: d\n  data: [ 0., 0., 0., 0., 0. ]\n"
        "R: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n  data: [ 1., 0., 0., 0., 1., 0., "
        "0., 0., 1. ]\n"
        "T: !!opencv-matrix\n  rows: 3\n  cols: 1\n  dt: d\n  data: [ -0.12, 0., 0. ]\n";

    auto sut = service::parseStereoCalibration(text, "bad.yaml", kCalibWidthPx, kCalibHeightPx);

    expectRefused(sut, "bad.yaml", "keys 'image_width' and 'image_height' must be integers");
}

}  // namespace
}  // namespace canopy::drivers
