// Simulated Bumblebee2: see sim_bumblebee.h.
#include "canopy/drivers/sim_bumblebee.h"

#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include <opencv2/core/persistence.hpp>

#include "canopy/common/clock.h"
#include "canopy/drivers/pgr_registers.h"

namespace canopy::drivers {
namespace {

// BB2-08S2 feature ranges (IIDC absolute units: dB, seconds).
constexpr uint32_t kGainMinRaw = 0;
constexpr uint32_t kGainMaxRaw = 1023;
constexpr float kGainMinDb = 0.0F;
constexpr float kGainMaxDb = 24.0F;
constexpr uint32_t kShutterMinRaw = 1;
constexpr uint32_t kShutterMaxRaw = 4095;
constexpr float kShutterMinS = 0.00001F;
constexpr float kShutterMaxS = 0.0667F;
constexpr float kMsPerS = 1000.0F;
constexpr float kDbPerDecade = 20.0F;
constexpr int kLutSize = 256;
constexpr int kMaxLevel = 255;
constexpr uint8_t kCorruptByte = 0xA5;

uint32_t bayerRegister(BayerPattern pattern) {
    const char* name = toString(pattern);
    return (static_cast<uint32_t>(name[0]) << 24) | (static_cast<uint32_t>(name[1]) << 16) |
           (static_cast<uint32_t>(name[2]) << 8) | static_cast<uint32_t>(name[3]);
}

uint32_t boardInfo(int widthPx, bool mono) {
    constexpr int kLargeSensorWidthPx = 1024;
    if (widthPx >= kLargeSensorWidthPx) return mono ? pgr::kBoardMono1024 : pgr::kBoardColour1024;
    return mono ? pgr::kBoardMono640 : pgr::kBoardColour640;
}

}  // namespace

Result<SimScene> loadSimScene(const std::filesystem::path& sequenceDir, int maxFrames) {
    const auto yamlPath = sequenceDir / "raw" / "raw.yaml";
    cv::FileStorage fs;
    try {
        if (!fs.open(yamlPath.string(), cv::FileStorage::READ)) {
            return Error{yamlPath.string() + ": cannot open (write it with canopy-sim --raw)"};
        }
    } catch (const cv::Exception& e) {
        return Error{yamlPath.string() + ": not an OpenCV YAML file: " + e.what()};
    }
    const int w = static_cast<int>(fs["width"]);
    const int h = static_cast<int>(fs["height"]);
    auto pattern = parseBayerPattern(static_cast<std::string>(fs["bayer_pattern"]));
    auto order = parseStereoOrder(static_cast<std::string>(fs["image_order"]));
    if (w <= 0 || h <= 0) return Error{yamlPath.string() + ": width/height missing"};
    if (!pattern) return Error{yamlPath.string() + ": " + pattern.error().message};
    if (!order) return Error{yamlPath.string() + ": " + order.error().message};
    SimScene scene;
    scene.pattern = *pattern;
    const size_t bytes = rawStereoFrameBytes(w, h);
    std::vector<uint8_t> raw(bytes);
    for (int i = 0; maxFrames <= 0 || i < maxFrames; ++i) {
        char name[32];
        std::snprintf(name, sizeof(name), "%06d.raw", i);
        const auto path = sequenceDir / "raw" / name;
        std::ifstream in(path, std::ios::binary);
        if (!in) break;
        in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(bytes));
        if (static_cast<size_t>(in.gcount()) != bytes) {
            return Error{path.string() + ": expected " + std::to_string(bytes) + " bytes"};
        }
        cv::Mat left;
        cv::Mat right;
        (void)deinterlaceStereo(raw.data(), w, h, *order, left, right);
        scene.leftBayer.push_back(left);
        scene.rightBayer.push_back(right);
    }
    if (scene.leftBayer.empty()) {
        return Error{(sequenceDir / "raw" / "000000.raw").string() + ": no raw frames"};
    }
    return scene;
}

// ---- SimBumblebee ----------------------------------------------------------

Result<std::shared_ptr<SimBumblebee>> SimBumblebee::create(const SimBumblebeeConfig& config,
                                                           SimScene scene) {
    if (scene.leftBayer.empty() || scene.leftBayer.size() != scene.rightBayer.size()) {
        return Error{"sim camera: scene needs at least one left/right Bayer pair"};
    }
    const cv::Size size = scene.leftBayer.front().size();
    for (size_t i = 0; i < scene.leftBayer.size(); ++i) {
        if (scene.leftBayer[i].size() != size || scene.rightBayer[i].size() != size ||
            scene.leftBayer[i].type() != CV_8UC1 || scene.rightBayer[i].type() != CV_8UC1) {
            return Error{"sim camera: scene frame " + std::to_string(i) +
                         " is not CV_8UC1 of the first frame's size"};
        }
    }
    std::shared_ptr<SimBumblebee> device(new SimBumblebee(config, std::move(scene)));
    if (config.paced) device->ticker_ = std::thread([raw = device.get()] { raw->tickerLoop(); });
    return device;
}

SimBumblebee::SimBumblebee(const SimBumblebeeConfig& config, SimScene scene)
    : config_(config), scene_(std::move(scene)) {
    widthPx_ = scene_.leftBayer.front().cols;
    heightPx_ = scene_.leftBayer.front().rows;
    gain_.value = scene_.referenceGainDb;
    shutter_.value = scene_.referenceShutterMs / kMsPerS;
    lut_.create(1, kLutSize, CV_8UC1);
    updateLutLocked();
}

SimBumblebee::~SimBumblebee() {
    {
        std::lock_guard lock(mutex_);
        stopping_ = true;
    }
    tickerWake_.notify_all();
    if (ticker_.joinable()) ticker_.join();
    if (eventFd_ >= 0) close(eventFd_);
}

// One frame on the wire: frame bytes / (packet bytes * 8000 packets/s).
double SimBumblebee::transferLockedS() const {
    if (packetBytes_ == 0) return 0.0;
    return static_cast<double>(rawStereoFrameBytes(widthPx_, heightPx_)) /
           (static_cast<double>(packetBytes_) * pgr::kIsoPacketsPerS);
}

// FRAME_RATE holds the rate below what the packet size allows; without it
// Format7 sends frames back to back.
double SimBumblebee::periodLockedS() const {
    const double transferS = transferLockedS();
    if (frameRateHz_ <= 0.0F) return transferS;
    return std::max(1.0 / static_cast<double>(frameRateHz_), transferS);
}

double SimBumblebee::deliveryDelayLockedS() const {
    const double exposureS = std::min(static_cast<double>(shutter_.value), periodLockedS());
    return exposureS + transferLockedS();
}

double SimBumblebee::framePeriodS() const {
    std::lock_guard lock(mutex_);
    return periodLockedS();
}
double SimBumblebee::transferS() const {
    std::lock_guard lock(mutex_);
    return transferLockedS();
}
uint32_t SimBumblebee::packetBytes() const {
    std::lock_guard lock(mutex_);
    return packetBytes_;
}
float SimBumblebee::frameRateHz() const {
    std::lock_guard lock(mutex_);
    return frameRateHz_;
}
SimFrameTiming SimBumblebee::lastFrameTiming() const {
    std::lock_guard lock(mutex_);
    return lastTiming_;
}

// Ticker thread (paced mode): exposures start one period apart while
// transmitting; each frame is queued exposure + transfer after its start.
void SimBumblebee::tickerLoop() {
    using Clock = std::chrono::steady_clock;
    const auto toDuration = [](double s) {
        return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
    };
    std::unique_lock lock(mutex_);
    auto exposureStart = Clock::now();
    constexpr auto kIdle = std::chrono::milliseconds(5);
    while (!stopping_) {
        runScheduleLocked();
        if (!transmitting_ || packetBytes_ == 0) {
            tickerWake_.wait_for(lock, kIdle);
            exposureStart = Clock::now();
            continue;
        }
        const auto queueAt = exposureStart + toDuration(deliveryDelayLockedS());
        tickerWake_.wait_until(lock, queueAt, [this] { return stopping_; });
        if (!stopping_) tickLocked();
        exposureStart += toDuration(periodLockedS());
    }
}

// One frame time on the wire: queue a frame into a free DMA buffer, or lose
// it when the ring is full (the host fell behind). The counter counts both.
void SimBumblebee::tickLocked() {
    ++ticks_;
    if (!plugged_ || !transmitting_ || !captureSetUp_) return;
    if (stallFrames_ > 0) {
        --stallFrames_;
        return;
    }
    constexpr double kUsPerS = 1e6;
    const auto captureUs =
        static_cast<int64_t>(static_cast<double>(ticks_) * periodLockedS() * kUsPerS) +
        config_.cycleEpochUs;
    if (stuckFrames_ > 0) {
        --stuckFrames_;
    } else {
        ++counter_;
    }
    if (static_cast<int>(queued_.size()) >= dmaBuffers_) return;  // DMA ring overflow
    queued_.push_back(Queued{counter_, cycleTimeFromUs(captureUs), ticks_});
    lastTiming_.queuedNs = monotonicNs();
    lastTiming_.exposureStartNs =
        lastTiming_.queuedNs -
        static_cast<int64_t>(deliveryDelayLockedS() * static_cast<double>(kNsPerS));
    ++lastTiming_.frames;
    notifyFdLocked(1);
}

void SimBumblebee::notifyFdLocked(uint64_t count) {
    if (eventFd_ >= 0) (void)!write(eventFd_, &count, sizeof(count));
}

void SimBumblebee::updateLutLocked() {
    float factor = illumination_;
    if (shutter_.mode == FeatureMode::kManual && gain_.mode == FeatureMode::kManual) {
        factor *= shutter_.value * kMsPerS / scene_.referenceShutterMs *
                  std::pow(10.0F, (gain_.value - scene_.referenceGainDb) / kDbPerDecade);
    }
    auto* lut = lut_.ptr<uint8_t>();
    for (int v = 0; v < kLutSize; ++v) {
        lut[v] = static_cast<uint8_t>(std::clamp(
            static_cast<int>(std::lround(static_cast<float>(v) * factor)), 0, kMaxLevel));
    }
}

bool SimBumblebee::sessionValidLocked(uint64_t session) const {
    return plugged_ && session == session_;
}

SimBumblebee::Feature& SimBumblebee::featureLocked(CameraFeature feature) {
    return feature == CameraFeature::kGain ? gain_ : shutter_;
}
const SimBumblebee::Feature& SimBumblebee::featureLocked(CameraFeature feature) const {
    return feature == CameraFeature::kGain ? gain_ : shutter_;
}

FeatureRange SimBumblebee::rangeOf(CameraFeature feature) const {
    if (feature == CameraFeature::kGain) {
        return {true, true, kGainMinRaw, kGainMaxRaw, kGainMinDb, kGainMaxDb};
    }
    return {true, true, kShutterMinRaw, kShutterMaxRaw, kShutterMinS, kShutterMaxS};
}

float SimBumblebee::toAbsolute(CameraFeature feature, uint32_t raw) const {
    const FeatureRange r = rangeOf(feature);
    const float t = static_cast<float>(raw - r.minRaw) / static_cast<float>(r.maxRaw - r.minRaw);
    return r.minAbsolute + t * (r.maxAbsolute - r.minAbsolute);
}

// ---- fault injection / inspection ----

void SimBumblebee::failBandwidthAllocations(int count) {
    std::lock_guard lock(mutex_);
    failBandwidth_ = count;
}
void SimBumblebee::stall(int frames) {
    std::lock_guard lock(mutex_);
    stallFrames_ = frames;
}
void SimBumblebee::loseCaptureLocked(bool unplug) {
    if (unplug) plugged_ = false;
    ++session_;
    transmitting_ = false;
    captureSetUp_ = false;
    queued_.clear();
    notifyFdLocked(1);  // wakes a poller, whose dequeue then reports the loss
}
void SimBumblebee::busReset() {
    std::lock_guard lock(mutex_);
    loseCaptureLocked(false);
}
void SimBumblebee::unplug() {
    std::lock_guard lock(mutex_);
    loseCaptureLocked(true);
}
void SimBumblebee::replug() {
    std::lock_guard lock(mutex_);
    plugged_ = true;
    counter_ = 0;  // power-cycled camera
}
// Ticker thread: faults of the schedule whose time has come.
void SimBumblebee::runScheduleLocked() {
    if (nextFault_ >= config_.faultSchedule.size()) return;
    if (!scheduleStarted_) {
        if (!transmitting_) return;
        scheduleStarted_ = true;
        scheduleStart_ = std::chrono::steady_clock::now();
    }
    const double elapsedS =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - scheduleStart_).count();
    while (nextFault_ < config_.faultSchedule.size() &&
           config_.faultSchedule[nextFault_].atS <= elapsedS) {
        applyFaultLocked(config_.faultSchedule[nextFault_++]);
    }
}

void SimBumblebee::applyFaultLocked(const SimFaultEvent& fault) {
    using Kind = SimFaultEvent::Kind;
    switch (fault.kind) {
        case Kind::kBusReset:
            loseCaptureLocked(false);
            break;
        case Kind::kUnplug:
            loseCaptureLocked(true);
            break;
        case Kind::kReplug:
            plugged_ = true;
            counter_ = 0;
            break;
        case Kind::kStall:
            stallFrames_ = fault.count;
            break;
        case Kind::kCorrupt:
            corruptFrames_ = fault.count;
            break;
        case Kind::kShort:
            shortFrames_ = fault.count;
            break;
        case Kind::kStuck:
            stuckFrames_ = fault.count;
            break;
        case Kind::kBandwidth:
            failBandwidth_ = fault.count;
            break;
    }
}

Result<std::vector<SimFaultEvent>> parseSimFaults(const std::string& text) {
    using Kind = SimFaultEvent::Kind;
    static const std::pair<const char*, Kind> kNames[] = {
        {"bus-reset", Kind::kBusReset}, {"unplug", Kind::kUnplug},      {"replug", Kind::kReplug},
        {"stall", Kind::kStall},        {"corrupt", Kind::kCorrupt},    {"short", Kind::kShort},
        {"stuck", Kind::kStuck},        {"bandwidth", Kind::kBandwidth}};
    std::vector<SimFaultEvent> events;
    size_t start = 0;
    while (start < text.size()) {
        size_t end = text.find(',', start);
        if (end == std::string::npos) end = text.size();
        const std::string item = text.substr(start, end - start);
        start = end + 1;
        const size_t at = item.find('@');
        const std::string head = item.substr(0, at);
        const size_t colon = head.find(':');
        SimFaultEvent e;
        bool known = false;
        for (const auto& [name, kind] : kNames) {
            if (head.substr(0, colon) == name) {
                e.kind = kind;
                known = true;
            }
        }
        char* tail = nullptr;
        if (at != std::string::npos) e.atS = std::strtod(item.c_str() + at + 1, &tail);
        const bool atOk =
            at != std::string::npos && tail != nullptr && *tail == '\0' && e.atS >= 0.0;
        if (colon != std::string::npos) e.count = std::atoi(head.c_str() + colon + 1);
        if (!known || !atOk || e.count < 1) {
            return Error{"sim faults: '" + item +
                         "': expected KIND[:COUNT]@SECONDS, KIND one of bus-reset, unplug, replug, "
                         "stall, corrupt, short, stuck, bandwidth"};
        }
        events.push_back(e);
    }
    std::stable_sort(events.begin(), events.end(),
                     [](const SimFaultEvent& a, const SimFaultEvent& b) { return a.atS < b.atS; });
    return events;
}

void SimBumblebee::corruptFrames(int count) {
    std::lock_guard lock(mutex_);
    corruptFrames_ = count;
}
void SimBumblebee::shortFrames(int count) {
    std::lock_guard lock(mutex_);
    shortFrames_ = count;
}
void SimBumblebee::stickCounter(int count) {
    std::lock_guard lock(mutex_);
    stuckFrames_ = count;
}
void SimBumblebee::setIllumination(float factor) {
    std::lock_guard lock(mutex_);
    illumination_ = factor;
    updateLutLocked();
}
void SimBumblebee::emitFrames(int count) {
    std::lock_guard lock(mutex_);
    for (int i = 0; i < count; ++i) tickLocked();
}

uint32_t SimBumblebee::registerValue(uint64_t offset) const {
    std::lock_guard lock(mutex_);
    switch (offset) {
        case pgr::kImageOrder:
            return imageOrder_;
        case pgr::kImageDataFormat:
            return byteOrder_;
        case pgr::kFrameInfo:
            return frameInfo_ | (config_.frameInfoPresent ? pgr::kFrameInfoPresent : 0);
        default:
            return 0;
    }
}
FeatureMode SimBumblebee::featureMode(CameraFeature feature) const {
    std::lock_guard lock(mutex_);
    return featureLocked(feature).mode;
}
float SimBumblebee::featureAbsolute(CameraFeature feature) const {
    std::lock_guard lock(mutex_);
    return featureLocked(feature).value;
}
bool SimBumblebee::absoluteControl(CameraFeature feature) const {
    std::lock_guard lock(mutex_);
    return featureLocked(feature).absolute;
}
bool SimBumblebee::transmitting() const {
    std::lock_guard lock(mutex_);
    return transmitting_;
}
int SimBumblebee::openCount() const {
    std::lock_guard lock(mutex_);
    return openCount_;
}
int SimBumblebee::isoReleaseCount() const {
    std::lock_guard lock(mutex_);
    return isoReleases_;
}

// ---- SimCamera: one open handle; stale after a bus reset or unplug ----------

class SimCamera final : public Dc1394Camera {
  public:
    SimCamera(std::shared_ptr<SimBumblebee> device, CameraInfo info, uint64_t session)
        : device_(std::move(device)), info_(std::move(info)), session_(session) {}
    ~SimCamera() override {
        std::lock_guard lock(device_->mutex_);
        if (device_->sessionValidLocked(session_)) releaseLocked();
    }
    SimCamera(const SimCamera&) = delete;
    SimCamera& operator=(const SimCamera&) = delete;

    const CameraInfo& info() const override { return info_; }

    Result<uint32_t> readRegister(uint64_t offset) override {
        std::lock_guard lock(device_->mutex_);
        if (!device_->sessionValidLocked(session_)) return gone("read register");
        SimBumblebee& d = *device_;
        switch (offset) {
            case pgr::kImageOrder:
                return d.imageOrder_;
            case pgr::kImageDataFormat:
                return d.byteOrder_;
            case pgr::kBayerTileMapping:
                return d.config_.mono ? pgr::kBayerTileMono : bayerRegister(d.scene_.pattern);
            case pgr::kFrameInfo:
                return d.frameInfo_ | (d.config_.frameInfoPresent ? pgr::kFrameInfoPresent : 0);
            case pgr::kSerialNumber:
                return d.config_.serialNumber;
            case pgr::kSensorBoardInfo:
                return boardInfo(d.widthPx_, d.config_.mono);
            default:
                return Error{"sim camera: no register at offset " + std::to_string(offset)};
        }
    }
    Status writeRegister(uint64_t offset, uint32_t value) override {
        std::lock_guard lock(device_->mutex_);
        if (!device_->sessionValidLocked(session_)) return gone("write register");
        SimBumblebee& d = *device_;
        switch (offset) {
            case pgr::kImageOrder:
                if (d.config_.imageOrderWritable) d.imageOrder_ = value & pgr::kImageOrderValueMask;
                return {};
            case pgr::kImageDataFormat:
                if (value != pgr::kByteOrderNative && value != pgr::kByteOrderSwapped) {
                    return Error{"sim camera: IMAGE_DATA_FORMAT value not accepted"};
                }
                d.byteOrder_ = value;
                return {};
            case pgr::kFrameInfo:
                // Enable bits stick only on cameras that have the feature.
                d.frameInfo_ = d.config_.frameInfoPresent ? (value & pgr::kFrameInfoEnableMask) : 0;
                return {};
            default:
                return Error{"sim camera: register " + std::to_string(offset) + " is read-only"};
        }
    }

    Status setFormat7Mode3(ColorCoding coding, int widthPx, int heightPx,
                           uint32_t packetBytes) override {
        std::lock_guard lock(device_->mutex_);
        if (!device_->sessionValidLocked(session_)) return gone("set Format7 mode 3");
        SimBumblebee& d = *device_;
        const ColorCoding native = d.config_.mono ? ColorCoding::kMono16 : ColorCoding::kRaw16;
        if (coding != native) return Error{"sim camera: colour coding not supported by this model"};
        if (widthPx != d.widthPx_ || heightPx != d.heightPx_) {
            return Error{"sim camera: Format7 mode 3 is " + std::to_string(d.widthPx_) + "x" +
                         std::to_string(d.heightPx_)};
        }
        // IIDC: packet sizes are multiples of the unit, at most the mode's maximum.
        if (packetBytes == 0 || packetBytes > d.config_.maxPacketBytes ||
            packetBytes % d.config_.packetUnitBytes != 0) {
            return Error{"sim camera: packet size " + std::to_string(packetBytes) + " B invalid"};
        }
        d.packetBytes_ = packetBytes;
        d.format7Set_ = true;
        return {};
    }
    Result<Format7PacketLimits> format7PacketLimits(ColorCoding /*coding*/, int /*widthPx*/,
                                                    int /*heightPx*/) override {
        std::lock_guard lock(device_->mutex_);
        if (!device_->sessionValidLocked(session_)) return gone("Format7 packet parameters");
        const SimBumblebeeConfig& c = device_->config_;
        return Format7PacketLimits{c.packetUnitBytes, c.maxPacketBytes, c.frameRateControl};
    }
    Status setFrameRate(float fps) override {
        std::lock_guard lock(device_->mutex_);
        if (!device_->sessionValidLocked(session_)) return gone("set frame rate");
        if (!device_->config_.frameRateControl) {
            return Error{"sim camera: no FRAME_RATE feature on this model"};
        }
        if (!(fps > 0.0F && std::isfinite(fps))) {
            return Error{"sim camera: frame rate " + std::to_string(fps) + " out of range"};
        }
        device_->frameRateHz_ = fps;
        return {};
    }
    Status setIsoSpeed(IsoSpeed /*speed*/) override {
        std::lock_guard lock(device_->mutex_);
        return device_->sessionValidLocked(session_) ? Status{} : gone("set iso speed");
    }

    Result<FeatureRange> featureRange(CameraFeature feature) override {
        std::lock_guard lock(device_->mutex_);
        if (!device_->sessionValidLocked(session_)) return gone("feature range");
        return device_->rangeOf(feature);
    }
    Status setFeatureMode(CameraFeature feature, FeatureMode mode) override {
        std::lock_guard lock(device_->mutex_);
        if (!device_->sessionValidLocked(session_)) return gone("set feature mode");
        SimBumblebee& d = *device_;
        auto& f = d.featureLocked(feature);
        f.mode = mode;
        if (mode != FeatureMode::kManual) {
            // The camera's AE (auto) and one-push converge at once onto the
            // scene's exposure and report it; one-push then holds it in manual.
            f.value = feature == CameraFeature::kGain ? d.scene_.referenceGainDb
                                                      : d.scene_.referenceShutterMs / kMsPerS;
            if (mode == FeatureMode::kOnePush) f.mode = FeatureMode::kManual;
        }
        d.updateLutLocked();
        return {};
    }
    Status setFeatureAbsolute(CameraFeature feature, float value) override {
        std::lock_guard lock(device_->mutex_);
        if (!device_->sessionValidLocked(session_)) return gone("set feature");
        const FeatureRange r = device_->rangeOf(feature);
        if (!(value >= r.minAbsolute && value <= r.maxAbsolute)) {
            return Error{std::string("sim camera: ") + toString(feature) + " value out of range"};
        }
        auto& f = device_->featureLocked(feature);
        f.absolute = true;
        f.value = value;
        device_->updateLutLocked();
        return {};
    }
    Status setFeatureRaw(CameraFeature feature, uint32_t value) override {
        std::lock_guard lock(device_->mutex_);
        if (!device_->sessionValidLocked(session_)) return gone("set feature");
        const FeatureRange r = device_->rangeOf(feature);
        if (value < r.minRaw || value > r.maxRaw) {
            return Error{std::string("sim camera: ") + toString(feature) +
                         " raw value out of range"};
        }
        auto& f = device_->featureLocked(feature);
        f.absolute = false;
        f.value = device_->toAbsolute(feature, value);
        device_->updateLutLocked();
        return {};
    }
    Result<float> featureAbsolute(CameraFeature feature) override {
        std::lock_guard lock(device_->mutex_);
        if (!device_->sessionValidLocked(session_)) return gone("get feature");
        return device_->featureLocked(feature).value;
    }

    Status setTransmission(bool on) override {
        std::lock_guard lock(device_->mutex_);
        if (!device_->sessionValidLocked(session_)) return gone("set transmission");
        if (on && !device_->format7Set_) return Error{"sim camera: no video mode set"};
        device_->transmitting_ = on;
        device_->tickerWake_.notify_all();
        return {};
    }
    Status setupCapture(int dmaBuffers) override {
        std::lock_guard lock(device_->mutex_);
        if (!device_->sessionValidLocked(session_)) return gone("capture setup");
        SimBumblebee& d = *device_;
        if (d.failBandwidth_ > 0) {
            --d.failBandwidth_;
            return Error{"sim camera: capture setup: failed to allocate iso bandwidth (" +
                         guidToString(info_.guid) + ")"};
        }
        if (d.packetBytes_ > d.config_.isoFreeBytesPerCycle) {
            return Error{"sim camera: capture setup: failed to allocate iso bandwidth (" +
                         std::to_string(d.packetBytes_) + " B per cycle, " +
                         std::to_string(d.config_.isoFreeBytesPerCycle) + " B free, " +
                         guidToString(info_.guid) + ")"};
        }
        if (d.captureSetUp_) return Error{"sim camera: capture already set up"};
        if (dmaBuffers < 1) return Error{"sim camera: need at least one DMA buffer"};
        d.dma_.assign(static_cast<size_t>(dmaBuffers),
                      std::vector<uint8_t>(rawStereoFrameBytes(d.widthPx_, d.heightPx_)));
        d.dmaBuffers_ = dmaBuffers;
        d.scaledLeft_.create(d.heightPx_, d.widthPx_, CV_8UC1);
        d.scaledRight_.create(d.heightPx_, d.widthPx_, CV_8UC1);
        if (d.eventFd_ < 0) d.eventFd_ = eventfd(0, EFD_NONBLOCK | EFD_SEMAPHORE | EFD_CLOEXEC);
        uint64_t stale = 0;
        while (read(d.eventFd_, &stale, sizeof(stale)) == sizeof(stale)) {
        }
        d.captureSetUp_ = true;
        fd_ = d.eventFd_;
        return {};
    }
    Status stopCapture() override {
        std::lock_guard lock(device_->mutex_);
        if (!device_->sessionValidLocked(session_)) return gone("capture stop");
        releaseLocked();
        return {};
    }
    int captureFd() const override { return fd_; }

    DeviceStatus dequeue(DequeuedFrame& out) override {
        std::lock_guard lock(device_->mutex_);
        SimBumblebee& d = *device_;
        uint64_t one = 0;
        const bool signalled = fd_ >= 0 && read(fd_, &one, sizeof(one)) == sizeof(one);
        if (!d.sessionValidLocked(session_) || !d.captureSetUp_) return DeviceStatus::kDeviceLost;
        if (!signalled || d.queued_.empty()) return DeviceStatus::kNoFrame;
        const SimBumblebee::Queued q = d.queued_.front();
        d.queued_.pop_front();
        std::vector<uint8_t>& buffer = d.dma_[d.nextDma_];
        d.nextDma_ = (d.nextDma_ + 1) % d.dma_.size();
        fillLocked(q, buffer);
        out.data = buffer.data();
        out.bytes = buffer.size();
        if (d.shortFrames_ > 0) {
            --d.shortFrames_;
            out.bytes = buffer.size() / 2;
        }
        out.widthPx = d.widthPx_;
        out.heightPx = d.heightPx_;
        out.handle = &buffer;
        return DeviceStatus::kOk;
    }
    DeviceStatus enqueue(DequeuedFrame& frame) override {
        frame = DequeuedFrame{};
        std::lock_guard lock(device_->mutex_);
        return device_->sessionValidLocked(session_) ? DeviceStatus::kOk
                                                     : DeviceStatus::kDeviceLost;
    }

    Status isoReleaseAll() override {
        std::lock_guard lock(device_->mutex_);
        ++device_->isoReleases_;
        return device_->plugged_ ? Status{} : gone("iso release");
    }
    Status resetBus() override {
        {
            std::lock_guard lock(device_->mutex_);
            if (!device_->plugged_) return gone("bus reset");
        }
        device_->busReset();
        return {};
    }

  private:
    Error gone(const char* what) const {
        return Error{std::string("sim camera ") + guidToString(info_.guid) + ": " + what +
                     ": device lost (bus reset or unplugged)"};
    }

    void releaseLocked() {
        SimBumblebee& d = *device_;
        d.captureSetUp_ = false;
        d.transmitting_ = false;
        d.queued_.clear();
        fd_ = -1;
    }

    // Builds the RAW16 frame the camera would send for `q` into `buffer`.
    void fillLocked(const SimBumblebee::Queued& q, std::vector<uint8_t>& buffer) {
        SimBumblebee& d = *device_;
        const size_t index = static_cast<size_t>(q.sceneIndex % d.scene_.leftBayer.size());
        cv::LUT(d.scene_.leftBayer[index], d.lut_, d.scaledLeft_);
        cv::LUT(d.scene_.rightBayer[index], d.lut_, d.scaledRight_);
        bool leftFirst = d.imageOrder_ == pgr::kImageOrderLeftFirst;
        if (d.byteOrder_ == pgr::kByteOrderSwapped) leftFirst = !leftFirst;
        cv::Mat raw(d.heightPx_, d.widthPx_, CV_8UC2, buffer.data());
        (void)interleaveStereo(d.scaledLeft_, d.scaledRight_,
                               leftFirst ? StereoOrder::kLeftFirst : StereoOrder::kRightFirst, raw);
        if ((d.frameInfo_ & (pgr::kFrameInfoTimestamp | pgr::kFrameInfoCounter)) != 0) {
            (void)embedFrameInfo({q.cycleTime, q.counter}, buffer.data(), buffer.size());
        }
        if (d.corruptFrames_ > 0) {
            --d.corruptFrames_;
            std::fill(buffer.begin(),
                      buffer.begin() + static_cast<std::ptrdiff_t>(buffer.size() / 4),
                      kCorruptByte);
        }
    }

    std::shared_ptr<SimBumblebee> device_;
    CameraInfo info_;
    uint64_t session_;
    int fd_ = -1;
};

// ---- SimBus ----

Result<std::vector<CameraInfo>> SimBus::enumerate() {
    std::lock_guard lock(device_->mutex_);
    std::vector<CameraInfo> cameras;
    if (enumerations_.fetch_add(1, std::memory_order_relaxed) < absentEnumerations_) {
        return cameras;  // not plugged in yet
    }
    if (device_->plugged_) {
        cameras.push_back(CameraInfo{device_->config_.guid, kPointGreyVendorId, 0x0,
                                     "Point Grey Research", device_->config_.model});
    }
    return cameras;
}

Result<std::unique_ptr<Dc1394Camera>> SimBus::open(uint64_t guid) {
    std::lock_guard lock(device_->mutex_);
    if (!device_->plugged_ || guid != device_->config_.guid ||
        (absentEnumerations_ > 0 &&
         enumerations_.load(std::memory_order_relaxed) <= absentEnumerations_)) {
        return Error{"sim bus: no camera with GUID " + guidToString(guid)};
    }
    ++device_->openCount_;
    CameraInfo info{device_->config_.guid, kPointGreyVendorId, 0x0, "Point Grey Research",
                    device_->config_.model};
    return std::unique_ptr<Dc1394Camera>(
        new SimCamera(device_, std::move(info), device_->session_));
}

}  // namespace canopy::drivers
