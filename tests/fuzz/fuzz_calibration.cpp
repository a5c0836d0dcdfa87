// libFuzzer target: the stereo calibration readers, from memory. The same
// OpenCV YAML/XML/JSON text goes to the daemon's calibration reader
// (service::parseStereoCalibration) and to canopy-calibrate's image list
// reader (drivers::parseImageList).
#include <cstddef>
#include <cstdint>
#include <string>

#include "canopy/drivers/stereo_calibration.h"
#include "canopy/service/pipeline_factory.h"
#include "fuzz_support.h"

namespace {

using canopy::fuzz::check;
using canopy::fuzz::rejectedNaming;

constexpr int kWidthPx = 640;  // what the seeds are calibrated for
constexpr int kHeightPx = 480;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text = canopy::fuzz::inputText(data, size);
    auto sut = canopy::service::parseStereoCalibration(text, "fuzz.yaml", kWidthPx, kHeightPx);
    if (!rejectedNaming(sut, "fuzz.yaml")) {
        check(sut->K1.size() == cv::Size(3, 3) && sut->K1.type() == CV_64F);
        check(sut->K2.size() == cv::Size(3, 3) && sut->K2.type() == CV_64F);
        check(sut->R.size() == cv::Size(3, 3) && sut->T.total() == 3);
        check(!sut->D1.empty() && !sut->D2.empty());
    }
    auto pairs = canopy::drivers::parseImageList(text, "/fuzz/list.xml");
    rejectedNaming(pairs, "/fuzz/list.xml");
    return 0;
}
