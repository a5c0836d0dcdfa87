// Chessboard stereo calibration: see stereo_calibration.h.
#include "canopy/drivers/stereo_calibration.h"

#include <fstream>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "canopy/drivers/opencv_text.h"

namespace canopy::drivers {
namespace {

constexpr int kSubPixWindowPx = 11;
constexpr int kSubPixIterations = 30;
constexpr double kSubPixEpsilonPx = 0.01;
constexpr int kStereoIterations = 100;
constexpr double kStereoEpsilon = 1e-5;

using Corners = std::vector<cv::Point2f>;

// Loads a grey image and finds the board; false (with a reason) when not found.
bool findBoard(const std::filesystem::path& file, const ChessboardSpec& board, cv::Size& size,
               Corners& corners, std::string& why) {
    const cv::Mat grey = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
    if (grey.empty()) {
        why = file.string() + ": cannot read image";
        return false;
    }
    if (size.area() == 0) size = grey.size();
    if (grey.size() != size) {
        why = file.string() + ": image size differs from the first image";
        return false;
    }
    const cv::Size pattern(board.innerCornersX, board.innerCornersY);
    if (!cv::findChessboardCorners(grey, pattern, corners,
                                   cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
        why = file.string() + ": chessboard not found";
        return false;
    }
    cv::cornerSubPix(grey, corners, cv::Size(kSubPixWindowPx, kSubPixWindowPx), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS,
                                      kSubPixIterations, kSubPixEpsilonPx));
    return true;
}

std::vector<cv::Point3f> boardPoints(const ChessboardSpec& board) {
    std::vector<cv::Point3f> points;
    for (int y = 0; y < board.innerCornersY; ++y) {
        for (int x = 0; x < board.innerCornersX; ++x) {
            points.emplace_back(static_cast<float>(x * board.squareM),
                                static_cast<float>(y * board.squareM), 0.0F);
        }
    }
    return points;
}

double rectifiedEpipolarError(const StereoCalibrationResult& r, const std::vector<Corners>& left,
                              const std::vector<Corners>& right) {
    double sum = 0.0;
    size_t count = 0;
    for (size_t i = 0; i < left.size(); ++i) {
        Corners l;
        Corners rr;
        cv::undistortPoints(left[i], l, r.K1, r.D1, r.R1, r.P1);
        cv::undistortPoints(right[i], rr, r.K2, r.D2, r.R2, r.P2);
        for (size_t k = 0; k < l.size(); ++k)
            sum += std::abs(static_cast<double>(l[k].y - rr[k].y));
        count += l.size();
    }
    return count > 0 ? sum / static_cast<double>(count) : 0.0;
}

}  // namespace

Result<std::vector<ImagePair>> readImageList(const std::filesystem::path& listFile) {
    std::ifstream stream(listFile, std::ios::binary);
    if (!stream) return Error{listFile.string() + ": cannot open image list"};
    std::ostringstream text;
    text << stream.rdbuf();
    return parseImageList(text.str(), listFile);
}

Result<std::vector<ImagePair>> parseImageList(const std::string& text,
                                              const std::filesystem::path& listFile) {
    if (Status s = checkOpenCvText(text, listFile); !s) return s.error();
    cv::FileStorage fs;
    try {
        if (!fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY)) {
            return Error{listFile.string() + ": cannot open image list"};
        }
    } catch (const std::exception& e) {  // cv::Exception, or std:: from inside OpenCV
        return Error{listFile.string() + ": not an OpenCV image list: " + e.what()};
    }
    const cv::FileNode list = fs.getFirstTopLevelNode();
    if (list.type() != cv::FileNode::SEQ) return Error{listFile.string() + ": no image sequence"};
    std::vector<std::filesystem::path> files;
    for (const auto& node : list)
        files.push_back(listFile.parent_path() / static_cast<std::string>(node));
    if (files.size() % 2 != 0) {
        return Error{listFile.string() + ": odd number of images (expected left, right pairs)"};
    }
    std::vector<ImagePair> pairs;
    for (size_t i = 0; i < files.size(); i += 2) pairs.emplace_back(files[i], files[i + 1]);
    return pairs;
}

Result<StereoCalibrationResult> calibrateStereo(const std::vector<ImagePair>& pairs,
                                                const ChessboardSpec& board) {
    if (board.innerCornersX < 2 || board.innerCornersY < 2 || !(board.squareM > 0.0)) {
        return Error{"calibration: board needs >= 2x2 inner corners and a square size > 0"};
    }
    StereoCalibrationResult r;
    std::vector<Corners> left;
    std::vector<Corners> right;
    for (const auto& [l, rt] : pairs) {
        Corners cl;
        Corners cr;
        std::string why;
        if (findBoard(l, board, r.imageSize, cl, why) &&
            findBoard(rt, board, r.imageSize, cr, why)) {
            left.push_back(std::move(cl));
            right.push_back(std::move(cr));
        } else {
            r.rejected.push_back(why);
        }
    }
    r.pairsUsed = static_cast<int>(left.size());
    if (r.pairsUsed < kMinCalibrationPairs) {
        return Error{"calibration: only " + std::to_string(r.pairsUsed) + " usable pairs, need " +
                     std::to_string(kMinCalibrationPairs)};
    }
    const std::vector<std::vector<cv::Point3f>> object(left.size(), boardPoints(board));
    try {
        std::vector<cv::Mat> rv;
        std::vector<cv::Mat> tv;
        cv::calibrateCamera(object, left, r.imageSize, r.K1, r.D1, rv, tv);
        cv::calibrateCamera(object, right, r.imageSize, r.K2, r.D2, rv, tv);
        r.rmsPx =
            cv::stereoCalibrate(object, left, right, r.K1, r.D1, r.K2, r.D2, r.imageSize, r.R, r.T,
                                r.E, r.F, cv::CALIB_USE_INTRINSIC_GUESS,
                                cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS,
                                                 kStereoIterations, kStereoEpsilon));
        cv::stereoRectify(r.K1, r.D1, r.K2, r.D2, r.imageSize, r.R, r.T, r.R1, r.R2, r.P1, r.P2,
                          r.Q, cv::CALIB_ZERO_DISPARITY, 0);
    } catch (const cv::Exception& e) {
        return Error{std::string("calibration: OpenCV failed: ") + e.what()};
    }
    r.epipolarErrorPx = rectifiedEpipolarError(r, left, right);
    return r;
}

Status writeStereoCalibration(const StereoCalibrationResult& r, const std::filesystem::path& file) {
    try {
        cv::FileStorage fs(file.string(), cv::FileStorage::WRITE);
        if (!fs.isOpened()) return Error{file.string() + ": cannot write calibration"};
        fs << "image_width" << r.imageSize.width << "image_height" << r.imageSize.height;
        fs << "K1" << r.K1 << "D1" << r.D1 << "K2" << r.K2 << "D2" << r.D2;
        fs << "R" << r.R << "T" << r.T << "E" << r.E << "F" << r.F;
        fs << "R1" << r.R1 << "R2" << r.R2 << "P1" << r.P1 << "P2" << r.P2 << "Q" << r.Q;
        fs << "rms_px" << r.rmsPx << "epipolar_error_px" << r.epipolarErrorPx;
        fs << "pairs_used" << r.pairsUsed;
    } catch (const cv::Exception& e) {
        return Error{file.string() + ": cannot write calibration: " + e.what()};
    }
    return {};
}

}  // namespace canopy::drivers
