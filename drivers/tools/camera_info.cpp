// ROS camera_info YAML <-> OpenCV stereo calibration (camera_info.h).
#include "camera_info.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <sstream>
#include <tuple>

#include <opencv2/calib3d.hpp>

#include "canopy/drivers/opencv_text.h"
#include "canopy/drivers/sequence.h"

namespace canopy::drivers {
namespace {

namespace fs = std::filesystem;

constexpr size_t kMaxCameraInfoBytes = size_t{64} * 1024;  // a camera_info file is < 2 KiB
constexpr double kProjectionTol = 1e-9;  // P's exact zeros and ones, as ROS writes them
constexpr int kPlumbBobCoefficients = 5;
constexpr int kRationalPolynomialCoefficients = 8;
// The rectification the chessboard calibration writes (stereo_calibration.cpp):
// both principal points equal (zero disparity at infinity), alpha 0 (only
// valid pixels), so the daemon and ROS rectify alike.
constexpr int kRectifyFlags = cv::CALIB_ZERO_DISPARITY;
constexpr double kRectifyAlpha = 0.0;

Error keyError(const fs::path& file, const std::string& key, const std::string& what) {
    return Error{file.string() + ": key '" + key + "': " + what};
}

// The file's text, at most kMaxCameraInfoBytes (before cv::FileStorage sees it).
Result<std::string> readText(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) return Error{file.string() + ": cannot open"};
    std::string text(kMaxCameraInfoBytes + 1, '\0');
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    text.resize(static_cast<size_t>(in.gcount()));
    if (text.size() > kMaxCameraInfoBytes) return Error{file.string() + ": larger than 64 KiB"};
    if (Status s = checkOpenCvText(text, file); !s) return s.error();
    return text;
}

std::string shapeText(int rows, int cols) {
    return (rows ? std::to_string(rows) : "N") + "x" + (cols ? std::to_string(cols) : "N");
}

// A {rows, cols, data} map (camera_info) or an opencv-matrix (dt ignored;
// read as double), every element finite, of the expected shape (0 = any).
Result<cv::Mat> readMatrix(const cv::FileNode& root, const fs::path& file, const char* key,
                           int rows, int cols) {
    const cv::FileNode node = root[key];
    if (node.empty()) return keyError(file, key, "missing");
    if (Status s = checkMatrixNode(node, file, key); !s) return s.error();
    const int r = static_cast<int>(node["rows"]);
    const int c = static_cast<int>(node["cols"]);
    if ((rows != 0 && r != rows) || (cols != 0 && c != cols) || r * c == 0)
        return keyError(file, key, "is " + shapeText(r, c) + ", expected " + shapeText(rows, cols));
    const cv::FileNode data = node["data"];
    if (data.size() != static_cast<size_t>(r) * static_cast<size_t>(c)) {
        return keyError(
            file, key,
            "data holds " + std::to_string(data.size()) + " numbers, not " + std::to_string(r * c));
    }
    cv::Mat m(r, c, CV_64F);
    int i = 0;
    for (const cv::FileNode& v : data) {
        const std::string element = "element " + std::to_string(i);
        if (!v.isReal() && !v.isInt()) return keyError(file, key, element + " is not a number");
        const double x = static_cast<double>(v);
        if (!std::isfinite(x)) return keyError(file, key, element + " is not finite");
        m.at<double>(i / c, i % c) = x;
        ++i;
    }
    return m;
}

Result<int> readImageSide(const cv::FileNode& root, const fs::path& file, const char* key) {
    const cv::FileNode n = root[key];
    if (!n.isInt()) return keyError(file, key, "missing or not an integer");
    const int sidePx = static_cast<int>(n);
    if (sidePx < kImageSideRangePx.min || sidePx > kImageSideRangePx.max)
        return keyError(file, key, std::to_string(sidePx) + " px is outside [1, 16384] px");
    return sidePx;
}

bool inFocalRange(double focalPx) {
    return focalPx >= kFocalRangePx.min && focalPx <= kFocalRangePx.max;
}

Status checkCameraMatrix(const cv::Mat& K, const fs::path& file, const char* key) {
    if (!inFocalRange(K.at<double>(0, 0)) || !inFocalRange(K.at<double>(1, 1)))
        return keyError(file, key, "fx, fy outside [1, 100000] px");
    if (std::abs(K.at<double>(1, 0)) > kCameraMatrixTolerance ||
        std::abs(K.at<double>(2, 0)) > kCameraMatrixTolerance ||
        std::abs(K.at<double>(2, 1)) > kCameraMatrixTolerance ||
        std::abs(K.at<double>(2, 2) - 1.0) > kCameraMatrixTolerance)
        return keyError(file, key, "not a camera matrix [fx s cx; 0 fy cy; 0 0 1]");
    return {};
}

Status checkRotation(const cv::Mat& R, const fs::path& file, const char* key) {
    if (cv::norm(R * R.t(), cv::Mat::eye(3, 3, CV_64F), cv::NORM_INF) > kRotationTolerance ||
        std::abs(cv::determinant(R) - 1.0) > kRotationTolerance)
        return keyError(file, key, "not a rotation (R*R^T != I or det != 1)");
    return {};
}

Status checkProjection(const cv::Mat& P, const fs::path& file) {
    cv::Mat lastRow = P.row(2).clone();
    lastRow.at<double>(0, 2) -= 1.0;  // expect 0 0 1 0
    if (cv::norm(lastRow, cv::NORM_INF) > kProjectionTol)
        return keyError(file, "projection_matrix", "last row is not [0 0 1 0]");
    return checkCameraMatrix(P(cv::Rect(0, 0, 3, 3)), file, "projection_matrix");
}

int coefficientCount(const std::string& distortionModel) {
    if (distortionModel == "plumb_bob") return kPlumbBobCoefficients;
    if (distortionModel == "rational_polynomial") return kRationalPolynomialCoefficients;
    return 0;
}

// The keys of a parsed camera_info document into `info` (shape checks only).
Status readCameraInfoKeys(const cv::FileNode& root, const fs::path& file, RosCameraInfo& info) {
    auto width = readImageSide(root, file, "image_width");
    if (!width) return width.error();
    auto height = readImageSide(root, file, "image_height");
    if (!height) return height.error();
    info.imageWidthPx = *width;
    info.imageHeightPx = *height;
    if (root["camera_name"].isString())
        info.cameraName = static_cast<std::string>(root["camera_name"]);
    if (!root["distortion_model"].isString())
        return keyError(file, "distortion_model", "missing or not a string");
    info.distortionModel = static_cast<std::string>(root["distortion_model"]);
    const int coefficients = coefficientCount(info.distortionModel);
    if (coefficients == 0)
        return keyError(
            file, "distortion_model",
            "'" + info.distortionModel + "' (expected plumb_bob or rational_polynomial)");
    const std::array<std::tuple<const char*, int, int, cv::Mat*>, 4> matrices{{
        {"camera_matrix", 3, 3, &info.K},
        {"distortion_coefficients", 1, coefficients, &info.D},
        {"rectification_matrix", 3, 3, &info.R},
        {"projection_matrix", 3, 4, &info.P},
    }};
    for (const auto& [key, rows, cols, out] : matrices) {
        auto m = readMatrix(root, file, key, rows, cols);
        if (!m) return m.error();
        *out = *m;
    }
    return {};
}

// OpenCV 4.6 picks the reader from the text's start ("%YAML", "<?xml", "{")
// and refuses anything else, FORMAT_YAML or not; camera_calibration writes no
// "%YAML" line, so YAML without one gets it here.
std::string withYamlDirective(const std::string& text) {
    const size_t first = text.find_first_not_of(" \t\r\n");
    if (first != std::string::npos &&
        (text[first] == '%' || text[first] == '<' || text[first] == '{'))
        return text;
    return "%YAML:1.0\n" + text;
}

// Runs `read` on the root map of `file` parsed by cv::FileStorage; OpenCV's
// exceptions become errors naming the file.
template <typename Read>
Status withYamlRoot(const fs::path& file, Read read) {
    auto text = readText(file);
    if (!text) return text.error();
    try {
        const cv::FileStorage storage(withYamlDirective(*text),
                                      cv::FileStorage::READ | cv::FileStorage::MEMORY);
        if (!storage.isOpened() || !storage.root().isMap())
            return Error{file.string() + ": not a YAML map of keys"};
        return read(storage.root());
    } catch (const std::exception& e) {  // cv::Exception, or std:: from inside OpenCV
        return Error{file.string() + ": unreadable YAML: " + e.what()};
    }
}

std::string formatRow(const cv::Mat& m) {
    std::string out = "[";
    for (int i = 0; i < static_cast<int>(m.total()); ++i) {
        char v[40];
        std::snprintf(v, sizeof v, "%s%.17g", i ? ", " : "", m.at<double>(i / m.cols, i % m.cols));
        out += v;
    }
    return out + "]";
}

std::string formatMatrix(const char* key, const cv::Mat& m) {
    return std::string(key) + ":\n  rows: " + std::to_string(m.rows) +
           "\n  cols: " + std::to_string(m.cols) + "\n  data: " + formatRow(m) + "\n";
}

// Left camera: P(:, 3) = 0; right camera: Tx = P(0, 3) = -fx' * baseline < 0.
Status checkSides(const RosCameraInfo& left, const RosCameraInfo& right, const fs::path& leftFile,
                  const fs::path& rightFile) {
    if (cv::norm(left.P.col(3), cv::NORM_INF) > kProjectionTol)
        return keyError(leftFile, "projection_matrix",
                        "column 4 is not 0: not the left camera (files swapped?)");
    if (!(right.P.at<double>(0, 3) < 0.0))
        return keyError(rightFile, "projection_matrix",
                        "Tx (element [0][3]) is not negative: not the right camera of a "
                        "horizontal rig (files swapped?)");
    return {};
}

Status checkSameSize(const RosCameraInfo& left, const RosCameraInfo& right,
                     const fs::path& leftFile, const fs::path& rightFile) {
    for (const auto& [key, l, r] :
         {std::tuple{"image_width", left.imageWidthPx, right.imageWidthPx},
          std::tuple{"image_height", left.imageHeightPx, right.imageHeightPx}}) {
        if (l != r)
            return keyError(rightFile, key,
                            std::to_string(r) + " px, but " + leftFile.string() + " has " +
                                std::to_string(l) + " px");
    }
    return {};
}

struct Rectification {
    cv::Mat R1, R2, P1, P2, Q;
};

Result<Rectification> rectify(const StereoPair& pair) {
    Rectification r;
    try {
        cv::stereoRectify(pair.K1, pair.D1, pair.K2, pair.D2, pair.imageSize, pair.R, pair.T, r.R1,
                          r.R2, r.P1, r.P2, r.Q, kRectifyFlags, kRectifyAlpha);
    } catch (const cv::Exception& e) {
        return Error{std::string("stereoRectify failed: ") + e.what()};
    }
    return r;
}

Result<RosCameraInfo> exportCamera(const StereoPair& pair, const cv::Mat& K, const cv::Mat& D,
                                   const char* dKey, const char* name) {
    RosCameraInfo info;
    info.imageWidthPx = pair.imageSize.width;
    info.imageHeightPx = pair.imageSize.height;
    info.cameraName = name;
    info.K = K.clone();
    info.D = D.reshape(1, 1).clone();
    const int coefficients = static_cast<int>(info.D.total());
    if (coefficients == kPlumbBobCoefficients) {
        info.distortionModel = "plumb_bob";
    } else if (coefficients == kRationalPolynomialCoefficients) {
        info.distortionModel = "rational_polynomial";
    } else {
        return Error{std::string(dKey) + ": " + std::to_string(coefficients) +
                     " coefficients; camera_info holds 5 (plumb_bob) or 8 (rational_polynomial)"};
    }
    return info;
}

}  // namespace

Result<RosCameraInfo> readCameraInfo(const fs::path& file) {
    RosCameraInfo info;
    const Status read = withYamlRoot(
        file, [&](const cv::FileNode& root) { return readCameraInfoKeys(root, file, info); });
    if (!read) return read.error();
    if (Status s = checkCameraMatrix(info.K, file, "camera_matrix"); !s) return s.error();
    if (Status s = checkRotation(info.R, file, "rectification_matrix"); !s) return s.error();
    if (Status s = checkProjection(info.P, file); !s) return s.error();
    return info;
}

Status writeCameraInfo(const RosCameraInfo& info, const fs::path& file) {
    std::ostringstream out;
    out << "image_width: " << info.imageWidthPx << "\nimage_height: " << info.imageHeightPx
        << "\ncamera_name: " << info.cameraName << "\n"
        << formatMatrix("camera_matrix", info.K) << "distortion_model: " << info.distortionModel
        << "\n"
        << formatMatrix("distortion_coefficients", info.D)
        << formatMatrix("rectification_matrix", info.R)
        << formatMatrix("projection_matrix", info.P);
    std::ofstream f(file, std::ios::trunc);
    f << out.str();
    f.close();
    if (!f) return Error{file.string() + ": cannot write"};
    return {};
}

Result<StereoPair> stereoFromCameraInfo(const RosCameraInfo& left, const RosCameraInfo& right,
                                        const fs::path& leftFile, const fs::path& rightFile) {
    if (Status s = checkSameSize(left, right, leftFile, rightFile); !s) return s.error();
    if (Status s = checkSides(left, right, leftFile, rightFile); !s) return s.error();
    StereoPair pair;
    pair.imageSize = {left.imageWidthPx, left.imageHeightPx};
    pair.K1 = left.K.clone();
    pair.D1 = left.D.clone();
    pair.K2 = right.K.clone();
    pair.D2 = right.D.clone();
    // t_i = K_i'^-1 P_i(:, 3): each camera's offset in the rectified frame.
    const cv::Mat t1 = left.P(cv::Rect(0, 0, 3, 3)).inv() * left.P.col(3);
    const cv::Mat t2 = right.P(cv::Rect(0, 0, 3, 3)).inv() * right.P.col(3);
    pair.R = right.R.t() * left.R;
    pair.T = right.R.t() * (t2 - t1);
    const std::string both = leftFile.string() + " + " + rightFile.string();
    if (Status s = validateStereoCalibration(pair, both); !s) return s.error();
    return pair;
}

Result<std::pair<RosCameraInfo, RosCameraInfo>> cameraInfoFromStereo(const StereoPair& pair) {
    auto left = exportCamera(pair, pair.K1, pair.D1, "D1", "left");
    if (!left) return left.error();
    auto right = exportCamera(pair, pair.K2, pair.D2, "D2", "right");
    if (!right) return right.error();
    auto rect = rectify(pair);
    if (!rect) return rect.error();
    left->R = rect->R1;
    left->P = rect->P1;
    right->R = rect->R2;
    right->P = rect->P2;
    return std::pair{*left, *right};
}

Result<StereoPair> readStereoPair(const fs::path& file) {
    StereoPair pair;
    const Status read = withYamlRoot(file, [&](const cv::FileNode& root) -> Status {
        auto width = readImageSide(root, file, "image_width");
        if (!width) return width.error();
        auto height = readImageSide(root, file, "image_height");
        if (!height) return height.error();
        pair.imageSize = {*width, *height};
        for (auto [key, out] :
             {std::pair{"K1", &pair.K1}, std::pair{"D1", &pair.D1}, std::pair{"K2", &pair.K2},
              std::pair{"D2", &pair.D2}, std::pair{"R", &pair.R}, std::pair{"T", &pair.T}}) {
            auto m = readMatrix(root, file, key, 0, 0);
            if (!m) return m.error();
            *out = *m;
        }
        return {};
    });
    if (!read) return read.error();
    if (Status s = validateStereoCalibration(pair, file); !s) return s.error();
    return pair;
}

Status writeStereoPair(const StereoPair& pair, const fs::path& file) {
    auto rect = rectify(pair);
    if (!rect) return rect.error();
    try {
        cv::FileStorage out(file.string(), cv::FileStorage::WRITE);
        if (!out.isOpened()) return Error{file.string() + ": cannot write calibration"};
        out << "image_width" << pair.imageSize.width << "image_height" << pair.imageSize.height;
        out << "K1" << pair.K1 << "D1" << pair.D1 << "K2" << pair.K2 << "D2" << pair.D2;
        out << "R" << pair.R << "T" << pair.T;
        out << "R1" << rect->R1 << "R2" << rect->R2 << "P1" << rect->P1 << "P2" << rect->P2;
        out << "Q" << rect->Q;
    } catch (const cv::Exception& e) {
        return Error{file.string() + ": cannot write calibration: " + e.what()};
    }
    return {};
}

}  // namespace canopy::drivers
