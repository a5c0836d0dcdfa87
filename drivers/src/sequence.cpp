// terrain-sequence/1 reader and writer. See sequence.h.
#include "canopy/drivers/sequence.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <system_error>
#include <utility>

#include <opencv2/imgcodecs.hpp>

#include "canopy/common/regular_file.h"
#include "canopy/drivers/opencv_text.h"

namespace canopy::drivers {
namespace fs = std::filesystem;

namespace {
// Size limits of the files a sequence holds (sequence-format.md): far above
// any real one, low enough that a wrong file in their place is refused.
constexpr int64_t kMaxInfoFileBytes = 1 << 20;
constexpr int64_t kMaxTimestampsFileBytes = 64 << 20;  // ~1.5 M frames
constexpr int64_t kMaxFrameFileBytes = 64 << 20;       // a 4096x4096 16-bit PNG fits
}  // namespace

namespace {

constexpr const char* kInfoFile = "sequence.yaml";
constexpr const char* kTimestampsFile = "timestamps.txt";
constexpr int kFrameDigits = 6;

Error keyError(const fs::path& file, const char* key, const std::string& what) {
    return Error{file.string() + ": key '" + key + "': " + what};
}

// "%g": 1e+12, 0.001, inf; short enough for a message. A NaN's sign (OpenCV
// reads ".nan" as -nan) means nothing, so every NaN is "nan".
std::string formatNumber(double value) {
    if (std::isnan(value)) return "nan";
    char text[32];
    std::snprintf(text, sizeof(text), "%g", value);
    return text;
}

bool inRange(double value, ValueRange range) {
    return value >= range.min && value <= range.max;
}

std::string rangeText(ValueRange range, const char* unit) {
    return "[" + formatNumber(range.min) + ", " + formatNumber(range.max) + "] " + unit;
}

// One number and where it must lie, in `unit`.
struct RangeCheck {
    const char* key;
    double value;
    ValueRange range;
    const char* unit;
};

Status checkRange(const fs::path& file, const RangeCheck& check) {
    if (inRange(check.value, check.range)) return {};
    return keyError(file, check.key,
                    formatNumber(check.value) + " " + check.unit + " is outside " +
                        rangeText(check.range, check.unit));
}

// Reads a numeric key that must exist. cv::FileNode converts int/real freely.
template <typename T>
Status readNumber(const cv::FileStorage& fsIn, const fs::path& file, const char* key, T& out) {
    const cv::FileNode node = fsIn[key];
    if (node.empty()) return keyError(file, key, "missing");
    if (!node.isInt() && !node.isReal()) return keyError(file, key, "must be a number");
    if constexpr (std::is_integral_v<T>) {
        const double v = node.real();
        if (v != std::floor(v)) return keyError(file, key, "must be an integer");
        // Casting an out-of-range double is undefined (found by tests/fuzz).
        if (!(v >= static_cast<double>(std::numeric_limits<T>::min()) &&
              v <= static_cast<double>(std::numeric_limits<T>::max()))) {
            return keyError(file, key, "out of range");
        }
        out = static_cast<T>(v);
    } else {
        const double v = node.real();
        if (!std::isfinite(v)) return keyError(file, key, formatNumber(v) + ": must be finite");
        out = static_cast<T>(v);
    }
    return {};
}

Status readMatrix(const cv::FileStorage& fsIn, const fs::path& file, const char* key, int rows,
                  int cols, cv::Mat& out) {
    const cv::FileNode node = fsIn[key];
    if (node.empty()) return keyError(file, key, "missing (required when rectified: 0)");
    if (Status s = checkMatrixNode(node, file, key); !s) return s;
    try {
        node >> out;
    } catch (const std::exception& e) {  // cv::Exception, or std:: from inside OpenCV
        return keyError(file, key, std::string("not an OpenCV matrix: ") + e.what());
    }
    if (out.empty() || (rows > 0 && out.rows != rows) || (cols > 0 && out.cols != cols)) {
        return keyError(file, key,
                        "wrong shape " + std::to_string(out.rows) + "x" + std::to_string(out.cols));
    }
    out.convertTo(out, CV_64F);
    return {};
}

// Every number of sequence.yaml in its plausible range, in key order (the
// principal point may sit anywhere on the image, edges included).
Status validateRanges(const SequenceInfo& info, const fs::path& file) {
    const double widthPx = info.imageWidthPx;
    const double heightPx = info.imageHeightPx;
    const RangeCheck checks[] = {
        {"image_width", widthPx, kImageSideRangePx, "px"},
        {"image_height", heightPx, kImageSideRangePx, "px"},
        {"fps", info.fps, kSequenceFpsRangeHz, "Hz"},
        {"focal_px", info.focalPx, kFocalRangePx, "px"},
        {"cx", info.cxPx, {0.0, widthPx}, "px"},
        {"cy", info.cyPx, {0.0, heightPx}, "px"},
        {"baseline_m", info.baselineM, kSequenceBaselineRangeM, "m"},
        {"mount_height_m", info.mountHeightM, kMountHeightRangeM, "m"},
        {"mount_pitch_deg", info.mountPitchDeg, kMountPitchRangeDeg, "deg"},
        {"polarizer_left_deg", info.polarizerLeftDeg, kPolarizerRangeDeg, "deg"},
        {"polarizer_right_deg", info.polarizerRightDeg, kPolarizerRangeDeg, "deg"},
    };
    for (const RangeCheck& check : checks)
        if (Status s = checkRange(file, check); !s) return s;
    if (info.frameCount < 0) return keyError(file, "frame_count", "must be >= 0");
    return {};
}

// Either no polarizers (both kNoPolarizerDeg) or exactly one side at 0 deg.
Status validatePolarizers(const SequenceInfo& info, const fs::path& file) {
    if (!info.hasPolarizers()) return {};
    const bool leftRef = std::fabs(info.polarizerLeftDeg) < 1e-6;
    const bool rightRef = std::fabs(info.polarizerRightDeg) < 1e-6;
    if (leftRef == rightRef) {
        return keyError(file, "polarizer_left_deg",
                        "exactly one of polarizer_left_deg / polarizer_right_deg must be 0 "
                        "(or both -1: no polarizers)");
    }
    return {};
}

Status validate(const SequenceInfo& info, const fs::path& file) {
    if (Status s = validateRanges(info, file); !s) return s;
    if (Status s = validatePolarizers(info, file); !s) return s;
    return info.rectified ? Status{} : validateStereoCalibration(info, file);
}

uint32_t readBigEndian32(const uint8_t* in) {
    return (static_cast<uint32_t>(in[0]) << 24) | (static_cast<uint32_t>(in[1]) << 16) |
           (static_cast<uint32_t>(in[2]) << 8) | static_cast<uint32_t>(in[3]);
}

// Frames are PNG (sequence-format.md). The IHDR chunk, first in every PNG,
// names the size: checking it before decoding keeps a corrupt or hostile
// header from making OpenCV allocate and fill up to 2^30 pixels (a 400 KB
// file claiming 20000x20000 took 1.4 GB and minutes under tests/fuzz).
Status checkPngHeader(const std::vector<uint8_t>& encoded, const fs::path& path,
                      int expectedWidthPx, int expectedHeightPx) {
    constexpr uint8_t kSignature[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    constexpr size_t kIhdrTypeAt = 12;  // after the signature and the chunk length
    constexpr size_t kWidthAt = 16;
    constexpr size_t kHeightAt = 20;
    constexpr size_t kHeaderBytes = 24;
    if (encoded.empty()) return Error{path.string() + ": empty file"};
    if (encoded.size() < kHeaderBytes ||
        std::memcmp(encoded.data(), kSignature, sizeof(kSignature)) != 0 ||
        std::memcmp(encoded.data() + kIhdrTypeAt, "IHDR", 4) != 0) {
        return Error{path.string() + ": cannot decode (not a PNG file)"};
    }
    const uint32_t widthPx = readBigEndian32(encoded.data() + kWidthAt);
    const uint32_t heightPx = readBigEndian32(encoded.data() + kHeightAt);
    if (widthPx != static_cast<uint32_t>(expectedWidthPx) ||
        heightPx != static_cast<uint32_t>(expectedHeightPx)) {
        return Error{path.string() + ": size " + std::to_string(widthPx) + "x" +
                     std::to_string(heightPx) + ", expected " + std::to_string(expectedWidthPx) +
                     "x" + std::to_string(expectedHeightPx)};
    }
    return {};
}

}  // namespace

bool SequenceInfo::hasPolarizers() const {
    return !(polarizerLeftDeg == kNoPolarizerDeg && polarizerRightDeg == kNoPolarizerDeg);
}

bool SequenceInfo::referenceIsLeft() const {
    return !hasPolarizers() || std::fabs(polarizerLeftDeg) < 1e-6;
}

const char* streamFolder(SequenceStream stream) {
    switch (stream) {
        case SequenceStream::kLeft:
            return "left";
        case SequenceStream::kRight:
            return "right";
        case SequenceStream::kLabels:
            return "labels";
        case SequenceStream::kDisparity:
            return "disparity";
    }
    return "left";
}

fs::path framePath(const fs::path& sequenceDir, SequenceStream stream, int frameIndex) {
    char name[32];
    std::snprintf(name, sizeof(name), "%0*d.png", kFrameDigits, frameIndex);
    return sequenceDir / streamFolder(stream) / name;
}

Result<SequenceInfo> readSequenceInfo(const fs::path& sequenceDir) {
    const fs::path file = sequenceDir / kInfoFile;
    std::error_code ec;
    if (!fs::exists(file, ec)) return Error{file.string() + ": no such file"};
    auto text = readRegularFile(file, kMaxInfoFileBytes);
    if (!text) return text.error();
    return parseSequenceInfo(text.value(), file);
}

namespace {

// The keys of an opened sequence.yaml.
Result<SequenceInfo> infoFromStorage(const cv::FileStorage& in, const fs::path& file) {
    const cv::FileNode formatNode = in["format"];
    if (formatNode.empty() || !formatNode.isString()) return keyError(file, "format", "missing");
    if (formatNode.string() != kSequenceFormat) {
        return keyError(file, "format",
                        "is '" + formatNode.string() + "', expected '" + kSequenceFormat + "'");
    }
    SequenceInfo info;
    int rectified = 1;
    Status s;
    if (!(s = readNumber(in, file, "image_width", info.imageWidthPx))) return s.error();
    if (!(s = readNumber(in, file, "image_height", info.imageHeightPx))) return s.error();
    if (!(s = readNumber(in, file, "fps", info.fps))) return s.error();
    if (!(s = readNumber(in, file, "rectified", rectified))) return s.error();
    if (!(s = readNumber(in, file, "focal_px", info.focalPx))) return s.error();
    if (!(s = readNumber(in, file, "cx", info.cxPx))) return s.error();
    if (!(s = readNumber(in, file, "cy", info.cyPx))) return s.error();
    if (!(s = readNumber(in, file, "baseline_m", info.baselineM))) return s.error();
    if (!(s = readNumber(in, file, "mount_height_m", info.mountHeightM))) return s.error();
    if (!(s = readNumber(in, file, "mount_pitch_deg", info.mountPitchDeg))) return s.error();
    if (!(s = readNumber(in, file, "polarizer_left_deg", info.polarizerLeftDeg))) return s.error();
    if (!(s = readNumber(in, file, "polarizer_right_deg", info.polarizerRightDeg))) {
        return s.error();
    }
    if (!(s = readNumber(in, file, "frame_count", info.frameCount))) return s.error();
    if (rectified != 0 && rectified != 1) return keyError(file, "rectified", "must be 0 or 1");
    info.rectified = rectified == 1;
    if (!info.rectified) {
        if (!(s = readMatrix(in, file, "K1", 3, 3, info.K1))) return s.error();
        if (!(s = readMatrix(in, file, "D1", 0, 0, info.D1))) return s.error();
        if (!(s = readMatrix(in, file, "K2", 3, 3, info.K2))) return s.error();
        if (!(s = readMatrix(in, file, "D2", 0, 0, info.D2))) return s.error();
        if (!(s = readMatrix(in, file, "R", 3, 3, info.R))) return s.error();
        if (!(s = readMatrix(in, file, "T", 0, 0, info.T))) return s.error();
        if (info.T.total() != 3) return keyError(file, "T", "must have 3 elements");
    }
    if (!(s = validate(info, file))) return s.error();
    return info;
}

}  // namespace

Result<SequenceInfo> parseSequenceInfo(const std::string& yamlText, const fs::path& file) {
    if (Status s = checkOpenCvText(yamlText, file); !s) return s.error();
    cv::FileStorage in;
    try {
        if (!in.open(yamlText, cv::FileStorage::READ | cv::FileStorage::MEMORY)) {
            return Error{file.string() + ": cannot open as OpenCV YAML"};
        }
        // A list or scalar at the top would make every key lookup throw.
        if (!in.root().isMap()) return Error{file.string() + ": expected a map of keys at the top"};
        return infoFromStorage(in, file);
    } catch (const std::exception& e) {  // cv::Exception, or std:: from inside OpenCV
        return Error{file.string() + ": not valid OpenCV YAML: " + e.what()};
    }
}

Status writeSequenceInfo(const fs::path& sequenceDir, const SequenceInfo& info) {
    std::error_code ec;
    for (const auto stream : {SequenceStream::kLeft, SequenceStream::kRight,
                              SequenceStream::kLabels, SequenceStream::kDisparity}) {
        fs::create_directories(sequenceDir / streamFolder(stream), ec);
        if (ec) return Error{(sequenceDir / streamFolder(stream)).string() + ": " + ec.message()};
    }
    const fs::path file = sequenceDir / kInfoFile;
    try {
        cv::FileStorage out(file.string(), cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
        if (!out.isOpened()) return Error{file.string() + ": cannot open for writing"};
        out << "format" << kSequenceFormat;
        out << "image_width" << info.imageWidthPx << "image_height" << info.imageHeightPx;
        out << "fps" << info.fps << "rectified" << (info.rectified ? 1 : 0);
        out << "focal_px" << info.focalPx << "cx" << info.cxPx << "cy" << info.cyPx;
        out << "baseline_m" << info.baselineM;
        out << "mount_height_m" << info.mountHeightM << "mount_pitch_deg" << info.mountPitchDeg;
        out << "polarizer_left_deg" << info.polarizerLeftDeg;
        out << "polarizer_right_deg" << info.polarizerRightDeg;
        out << "frame_count" << info.frameCount;
        if (!info.rectified) {
            out << "K1" << info.K1 << "D1" << info.D1 << "K2" << info.K2 << "D2" << info.D2;
            out << "R" << info.R << "T" << info.T;
        }
    } catch (const cv::Exception& e) {
        return Error{file.string() + ": write failed: " + e.what()};
    }
    return {};
}

Result<std::vector<FrameTimestamp>> readTimestamps(const fs::path& sequenceDir) {
    const fs::path file = sequenceDir / kTimestampsFile;
    std::vector<FrameTimestamp> stamps;
    std::error_code ec;
    if (!fs::exists(file, ec)) return stamps;
    auto text = readRegularFile(file, kMaxTimestampsFileBytes);
    if (!text) return text.error();
    return parseTimestamps(text.value(), file);
}

Result<std::vector<FrameTimestamp>> parseTimestamps(const std::string& text, const fs::path& file) {
    std::vector<FrameTimestamp> stamps;
    std::istringstream in(text);
    std::string line;
    int lineNo = 0;
    while (std::getline(in, line)) {
        ++lineNo;
        if (line.empty()) continue;
        std::istringstream ss(line);
        FrameTimestamp ts;
        std::string rest;
        if (!(ss >> ts.frameIndex >> ts.captureUs) || (ss >> rest)) {
            return Error{file.string() + ":" + std::to_string(lineNo) +
                         ": expected '<frame index> <capture time in us>'"};
        }
        if (ts.frameIndex != static_cast<int>(stamps.size())) {
            return Error{file.string() + ":" + std::to_string(lineNo) + ": frame index " +
                         std::to_string(ts.frameIndex) + " out of order (expected " +
                         std::to_string(stamps.size()) + ")"};
        }
        stamps.push_back(ts);
    }
    return stamps;
}

Status writeTimestamps(const fs::path& sequenceDir, const std::vector<FrameTimestamp>& stamps) {
    const fs::path file = sequenceDir / kTimestampsFile;
    std::ofstream out(file);
    if (!out) return Error{file.string() + ": cannot open for writing"};
    for (const auto& ts : stamps) out << ts.frameIndex << ' ' << ts.captureUs << '\n';
    if (!out) return Error{file.string() + ": write failed"};
    return {};
}

void encodeDisparityPng(const cv::Mat& disparityPx32f, cv::Mat& encoded16u) {
    CV_Assert(disparityPx32f.type() == CV_32FC1);
    encoded16u.create(disparityPx32f.size(), CV_16UC1);
    constexpr double kMaxEncodable = 65535.0;
    for (int r = 0; r < disparityPx32f.rows; ++r) {
        const float* src = disparityPx32f.ptr<float>(r);
        auto* dst = encoded16u.ptr<uint16_t>(r);
        for (int c = 0; c < disparityPx32f.cols; ++c) {
            const double d = static_cast<double>(src[c]);
            if (!std::isfinite(d) || d <= 0.0) {
                dst[c] = 0;
                continue;
            }
            const double v = std::min(kMaxEncodable, std::round(d * kDisparityPngScale));
            dst[c] = static_cast<uint16_t>(std::max(1.0, v));
        }
    }
}

void decodeDisparityPng(const cv::Mat& encoded16u, cv::Mat& disparityPx32f) {
    CV_Assert(encoded16u.type() == CV_16UC1);
    encoded16u.convertTo(disparityPx32f, CV_32F, 1.0 / kDisparityPngScale);
}

Result<cv::Mat> readFrameImage(const fs::path& path, int expectedWidthPx, int expectedHeightPx,
                               int expectedType) {
    std::error_code ec;
    if (!fs::exists(path, ec)) return Error{path.string() + ": missing"};
    auto file = readRegularFile(path, kMaxFrameFileBytes);
    if (!file) return file.error();
    const std::vector<uint8_t> encoded(file->begin(), file->end());
    return decodeFrameImage(encoded, path, expectedWidthPx, expectedHeightPx, expectedType);
}

Result<cv::Mat> decodeFrameImage(const std::vector<uint8_t>& encoded, const fs::path& path,
                                 int expectedWidthPx, int expectedHeightPx, int expectedType) {
    if (Status s = checkPngHeader(encoded, path, expectedWidthPx, expectedHeightPx); !s) {
        return s.error();
    }
    int flags = cv::IMREAD_UNCHANGED;
    if (expectedType == CV_8UC3) flags = cv::IMREAD_COLOR;
    cv::Mat img;
    try {
        img = cv::imdecode(encoded, flags);
    } catch (const cv::Exception& e) {
        return Error{path.string() + ": cannot decode: " + e.what()};
    }
    if (img.empty()) return Error{path.string() + ": cannot decode (corrupt or not an image)"};
    if (expectedType == CV_8UC1 && img.type() == CV_8UC3) {
        return Error{path.string() + ": expected 1 channel, got 3"};
    }
    if (img.type() != expectedType) {
        return Error{path.string() + ": wrong pixel type (got type " + std::to_string(img.type()) +
                     ", expected " + std::to_string(expectedType) + ")"};
    }
    if (img.cols != expectedWidthPx || img.rows != expectedHeightPx) {
        return Error{path.string() + ": size " + std::to_string(img.cols) + "x" +
                     std::to_string(img.rows) + ", expected " + std::to_string(expectedWidthPx) +
                     "x" + std::to_string(expectedHeightPx)};
    }
    return img;
}

namespace {

std::string elementName(const cv::Mat& m, size_t index) {
    const size_t cols = static_cast<size_t>(std::max(m.cols, 1));
    return "[" + std::to_string(index / cols) + "][" + std::to_string(index % cols) + "]";
}

// Every element finite (NaN or inf would map every cell unknown).
Status checkFinite(const cv::Mat& m, const fs::path& file, const char* key) {
    cv::Mat values;
    m.convertTo(values, CV_64F);
    values = values.reshape(1);  // continuous: convertTo allocated it
    const double* elements = values.ptr<double>();
    for (size_t i = 0; i < values.total(); ++i) {
        const double v = elements[i];
        if (!std::isfinite(v)) {
            return keyError(file, key,
                            "element " + elementName(values, i) + " is " + formatNumber(v) +
                                ", must be finite");
        }
    }
    return {};
}

bool isShape(const cv::Mat& m, int rows, int cols) {
    return m.rows == rows && m.cols == cols && m.channels() == 1;
}

Status checkFocal(const cv::Mat& k, const fs::path& file, const char* key, int row,
                  const char* name) {
    const double focalPx = k.at<double>(row, row);
    if (inRange(focalPx, kFocalRangePx)) return {};
    const std::string element = std::to_string(row);
    return keyError(file, key,
                    std::string(name) + " (element [" + element + "][" + element + "]) is " +
                        formatNumber(focalPx) + " px, outside " + rangeText(kFocalRangePx, "px"));
}

// [fx s cx; 0 fy cy; 0 0 1], fx and fy plausible.
Status checkCameraMatrix(const cv::Mat& kIn, const fs::path& file, const char* key) {
    if (!isShape(kIn, 3, 3)) return keyError(file, key, "must be a 3x3 camera matrix");
    cv::Mat k;
    kIn.convertTo(k, CV_64F);
    const double lowerSum = std::fabs(k.at<double>(1, 0)) + std::fabs(k.at<double>(2, 0)) +
                            std::fabs(k.at<double>(2, 1));
    if (!(lowerSum <= kCameraMatrixTolerance)) {
        return keyError(file, key,
                        "not an upper-triangular camera matrix ([1][0], [2][0], [2][1] must be 0)");
    }
    if (!(std::fabs(k.at<double>(2, 2) - 1.0) <= kCameraMatrixTolerance)) {
        return keyError(file, key,
                        "element [2][2] is " + formatNumber(k.at<double>(2, 2)) + ", must be 1");
    }
    if (Status s = checkFocal(k, file, key, 0, "fx"); !s) return s;
    return checkFocal(k, file, key, 1, "fy");
}

// The coefficient counts OpenCV's distortion models take.
Status checkDistortion(const cv::Mat& d, const fs::path& file, const char* key) {
    constexpr size_t kModelSizes[] = {4, 5, 8, 12, 14};
    const size_t count = d.total() * static_cast<size_t>(d.channels());
    for (const size_t n : kModelSizes)
        if (count == n) return {};
    return keyError(file, key,
                    std::to_string(count) +
                        " coefficients, expected 4, 5, 8, 12 or 14 (OpenCV distortion models)");
}

Status checkRotation(const cv::Mat& rIn, const fs::path& file) {
    if (!isShape(rIn, 3, 3)) return keyError(file, "R", "must be 3x3");
    cv::Mat r;
    rIn.convertTo(r, CV_64F);
    const double orthoError = cv::norm(r * r.t() - cv::Mat::eye(3, 3, CV_64F), cv::NORM_INF);
    if (!(orthoError <= kRotationTolerance)) {
        return keyError(file, "R",
                        "not a rotation: R*R^T differs from the identity by " +
                            formatNumber(orthoError) + " (tolerance " +
                            formatNumber(kRotationTolerance) + ")");
    }
    const double det = cv::determinant(r);
    if (!(std::fabs(det - 1.0) <= kRotationTolerance)) {
        return keyError(file, "R",
                        "not a rotation: determinant " + formatNumber(det) + ", must be +1");
    }
    return {};
}

Status checkTranslation(const cv::Mat& t, const fs::path& file) {
    if (t.total() * static_cast<size_t>(t.channels()) != 3) {
        return keyError(file, "T", "must have 3 elements");
    }
    const double baselineM = cv::norm(t);
    if (inRange(baselineM, kCalibrationBaselineRangeM)) return {};
    return keyError(file, "T",
                    "baseline |T| is " + formatNumber(baselineM) + " m, outside " +
                        rangeText(kCalibrationBaselineRangeM, "m") + " (T in metres)");
}

}  // namespace

Status validateStereoMatrices(const StereoMatrices& m, const fs::path& file) {
    const std::pair<const char*, const cv::Mat*> all[] = {
        {"K1", &m.K1}, {"D1", &m.D1}, {"K2", &m.K2}, {"D2", &m.D2}, {"R", &m.R}, {"T", &m.T}};
    for (const auto& [key, mat] : all)
        if (Status s = checkFinite(*mat, file, key); !s) return s;
    if (Status s = checkCameraMatrix(m.K1, file, "K1"); !s) return s;
    if (Status s = checkCameraMatrix(m.K2, file, "K2"); !s) return s;
    if (Status s = checkDistortion(m.D1, file, "D1"); !s) return s;
    if (Status s = checkDistortion(m.D2, file, "D2"); !s) return s;
    if (Status s = checkRotation(m.R, file); !s) return s;
    return checkTranslation(m.T, file);
}

}  // namespace canopy::drivers
