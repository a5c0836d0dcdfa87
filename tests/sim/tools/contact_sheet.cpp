// canopy-contact-sheet: one row per sequence (frame 0): left, right, ground
// truth labels and ground truth disparity, scaled down, with captions.
//   canopy-contact-sheet --output FILE.png [--scale S] SEQ...
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "canopy/drivers/sequence.h"
#include "canopy/tools/cli.h"

namespace {

using canopy::drivers::SequenceStream;

// Class colours (BGR): unknown black, ground green, trunk brown, water blue,
// obstacle red, ignore grey.
cv::Mat colourLabels(const cv::Mat& labels) {
    cv::Mat out(labels.size(), CV_8UC3, cv::Scalar(0, 0, 0));
    const cv::Vec3b colours[] = {
        {0, 0, 0}, {60, 180, 60}, {40, 80, 150}, {220, 120, 20}, {40, 40, 220}};
    constexpr uint8_t kIgnore = 255;
    for (int r = 0; r < labels.rows; ++r) {
        for (int c = 0; c < labels.cols; ++c) {
            const uint8_t l = labels.at<uint8_t>(r, c);
            out.at<cv::Vec3b>(r, c) =
                l < 5 ? colours[l]
                      : (l == kIgnore ? cv::Vec3b(128, 128, 128) : cv::Vec3b(255, 0, 255));
        }
    }
    return out;
}

cv::Mat colourDisparity(const cv::Mat& encoded) {
    cv::Mat d;
    canopy::drivers::decodeDisparityPng(encoded, d);
    constexpr double kMaxDisparityPx = 64.0;
    cv::Mat scaled;
    d.convertTo(scaled, CV_8U, 255.0 / kMaxDisparityPx);
    cv::Mat out;
    cv::applyColorMap(scaled, out, cv::COLORMAP_TURBO);
    out.setTo(cv::Scalar(0, 0, 0), d <= 0);
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    std::string output;
    double scale = 0.25;
    std::vector<std::string> seqs;
    canopy::tools::CommandLine cli(
        "canopy-contact-sheet",
        "usage: canopy-contact-sheet --output FILE.png [--scale S] SEQ...\n",
        "One row per sequence (frame 0): left, right, truth labels and truth disparity.");
    CLI::App& app = cli.app();
    app.add_option("--output", output, "the PNG to write")->required();
    app.add_option("--scale", scale, "tile scale (default 0.25)")->check(CLI::PositiveNumber);
    app.add_option("SEQ", seqs, "terrain-sequence/1 folders")->required();
    if (auto exit = cli.parse(argc, argv)) return *exit;
    std::vector<cv::Mat> rows;
    for (const auto& seq : seqs) {
        auto info = canopy::drivers::readSequenceInfo(seq);
        if (!info) {
            std::fprintf(stderr, "%s\n", info.error().message.c_str());
            return 1;
        }
        const int w = info->imageWidthPx;
        const int h = info->imageHeightPx;
        auto left = canopy::drivers::readFrameImage(
            canopy::drivers::framePath(seq, SequenceStream::kLeft, 0), w, h, CV_8UC3);
        auto right = canopy::drivers::readFrameImage(
            canopy::drivers::framePath(seq, SequenceStream::kRight, 0), w, h, CV_8UC3);
        auto labels = canopy::drivers::readFrameImage(
            canopy::drivers::framePath(seq, SequenceStream::kLabels, 0), w, h, CV_8UC1);
        auto disp = canopy::drivers::readFrameImage(
            canopy::drivers::framePath(seq, SequenceStream::kDisparity, 0), w, h, CV_16UC1);
        if (!left || !right || !labels || !disp) {
            std::fprintf(stderr, "%s: frame 0 incomplete\n", seq.c_str());
            return 1;
        }
        std::vector<cv::Mat> tiles = {*left, *right, colourLabels(*labels), colourDisparity(*disp)};
        for (auto& t : tiles) cv::resize(t, t, cv::Size(), scale, scale, cv::INTER_AREA);
        cv::Mat row;
        cv::hconcat(tiles, row);
        std::string name = std::filesystem::path(seq).filename().string();
        cv::putText(row, name, {4, 14}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {255, 255, 255}, 1,
                    cv::LINE_AA);
        rows.push_back(row);
    }
    cv::Mat sheet;
    cv::vconcat(rows, sheet);
    if (!cv::imwrite(output, sheet)) {
        std::fprintf(stderr, "%s: cannot write\n", output.c_str());
        return 1;
    }
    std::printf("%s: %dx%d\n", output.c_str(), sheet.cols, sheet.rows);
    return 0;
}
