// Bumblebee2 source over the Dc1394Bus wrapper: see bumblebee2_source.h.
#include "canopy/drivers/bumblebee2_source.h"

#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>

#include <opencv2/imgproc.hpp>

#include "canopy/common/clock.h"
#include "canopy/common/posix_call.h"
#include "canopy/drivers/pgr_registers.h"

namespace canopy::drivers {
namespace {

constexpr uint32_t kPacketUnitBytes = 4;
constexpr int64_t kRecoveryIdleWaitNs = 100 * kNsPerMs;
constexpr uint32_t kMaxPlausibleCounterGap = 10'000;  // larger: garbage header
constexpr double kSpacingTolerancePeriods = 0.5;
constexpr int64_t kReanchorPeriods = 2;
constexpr float kMsPerS = 1000.0F;
constexpr int kBusResetEveryAttempts = 2;
constexpr double kMaxLevel = 255.0;
constexpr double kMaxAeStep = 4.0;  // largest exposure factor per AE step
constexpr double kDbPerDecade = 20.0;
// The frame wait: EINTR is an outcome, as read() re-checks its own deadline.
constexpr PosixCall kFramePoll{.name = "ppoll", .outcomeErrnos = {EINTR}};

bool isBumblebee(const CameraInfo& info) {
    return info.vendorId == kPointGreyVendorId && info.model.find("Bumblebee") != std::string::npos;
}

Status checkAutoExposureLimits(const AutoExposureConfig& ae) {
    if (!(ae.regionX0 >= 0.0 && ae.regionX0 < ae.regionX1 && ae.regionX1 <= 1.0 &&
          ae.regionY0 >= 0.0 && ae.regionY0 < ae.regionY1 && ae.regionY1 <= 1.0)) {
        return Error{"bumblebee2: auto-exposure region must satisfy 0 <= x0 < x1 <= 1, same for y"};
    }
    if (!(ae.minShutterMs > 0.0F && ae.minShutterMs < ae.maxShutterMs) || ae.maxGainDb < 0.0F ||
        !(ae.targetLevel > 0.0 && ae.targetLevel < kMaxLevel) || ae.settleFrames < 0 ||
        !(ae.damping > 0.0 && ae.damping <= 1.0)) {
        return Error{
            "bumblebee2: auto-exposure limits invalid (shutter min < max, target 1-254, "
            "damping (0, 1])"};
    }
    return {};
}

// The metered region in pixels (at least one pixel).
cv::Rect meterRegion(const AutoExposureConfig& ae, int widthPx, int heightPx) {
    const int x0 = static_cast<int>(ae.regionX0 * widthPx);
    const int y0 = static_cast<int>(ae.regionY0 * heightPx);
    const int x1 = std::max(x0 + 1, static_cast<int>(ae.regionX1 * widthPx));
    const int y1 = std::max(y0 + 1, static_cast<int>(ae.regionY1 * heightPx));
    return {x0, y0, std::min(x1, widthPx) - x0, std::min(y1, heightPx) - y0};
}
}  // namespace

namespace {
// Bytes per packet for one frame per period at `fps`, rounded up to `unitBytes`.
uint32_t periodPacketBytes(int widthPx, int heightPx, double fps, uint32_t unitBytes) {
    const double bytes =
        static_cast<double>(rawStereoFrameBytes(widthPx, heightPx)) * fps / pgr::kIsoPacketsPerS;
    const auto units = static_cast<uint32_t>(std::ceil(bytes / unitBytes));
    return units * unitBytes;
}
}  // namespace

uint32_t format7PacketBytes(int widthPx, int heightPx, double fps) {
    return periodPacketBytes(widthPx, heightPx, fps, kPacketUnitBytes);
}

Result<Format7PacketPlan> planFormat7Packets(const Format7PacketLimits& limits, int widthPx,
                                             int heightPx, double fps) {
    if (limits.unitBytes == 0 || limits.maxBytes < limits.unitBytes) {
        return Error{"bumblebee2: Format7 mode 3 reports packet unit " +
                     std::to_string(limits.unitBytes) + " B, max " +
                     std::to_string(limits.maxBytes) + " B"};
    }
    Format7PacketPlan plan;
    plan.unitBytes = limits.unitBytes;
    plan.frameRateControl = limits.frameRateControl;
    const uint32_t allowed = std::min(limits.maxBytes, pgr::kS400MaxIsoBytesPerCycle);
    plan.maxBytes = allowed / plan.unitBytes * plan.unitBytes;
    plan.minBytes = periodPacketBytes(widthPx, heightPx, fps, plan.unitBytes);
    if (plan.minBytes > plan.maxBytes) {
        return Error{"bumblebee2: " + std::to_string(fps) + " fps at " + std::to_string(widthPx) +
                     "x" + std::to_string(heightPx) + " needs " + std::to_string(plan.minBytes) +
                     " B packets; Format7 and S400 allow at most " + std::to_string(plan.maxBytes) +
                     " B"};
    }
    // Without FRAME_RATE the Format7 rate follows the packet size.
    if (!plan.frameRateControl) plan.maxBytes = plan.minBytes;
    return plan;
}

uint32_t fallbackPacketBytes(const Format7PacketPlan& plan, int retry, int retries) {
    if (retries <= 0 || retry <= 0) return plan.maxBytes;
    const uint64_t span = plan.maxBytes - plan.minBytes;
    const uint64_t step =
        span * static_cast<uint64_t>(std::min(retry, retries)) / static_cast<uint64_t>(retries);
    const auto bytes = static_cast<uint32_t>(plan.maxBytes - step);
    return std::max(plan.minBytes, bytes / plan.unitBytes * plan.unitBytes);
}

int64_t format7TransferNs(int widthPx, int heightPx, uint32_t packetBytes) {
    if (packetBytes == 0) return 0;
    return static_cast<int64_t>(static_cast<double>(rawStereoFrameBytes(widthPx, heightPx)) /
                                (static_cast<double>(packetBytes) * pgr::kIsoPacketsPerS) *
                                static_cast<double>(kNsPerS));
}

Result<std::unique_ptr<Bumblebee2Source>> Bumblebee2Source::create(std::unique_ptr<Dc1394Bus> bus,
                                                                   const Bumblebee2Config& config) {
    if (!bus) return Error{"bumblebee2: no bus"};
    if (Status s = validate(config); !s) return s.error();
    return std::unique_ptr<Bumblebee2Source>(new Bumblebee2Source(std::move(bus), config));
}

Status Bumblebee2Source::validate(const Bumblebee2Config& config) {
    if (config.dmaBuffers < 1) return Error{"bumblebee2: dma_buffers must be >= 1"};
    if (!(config.fps > 0.0 && std::isfinite(config.fps))) {
        return Error{"bumblebee2: fps must be finite and > 0"};
    }
    if (config.widthPx <= 0 || config.heightPx <= 0) return Error{"bumblebee2: bad image size"};
    if (Status s = checkAutoExposureLimits(config.autoExposure); !s) return s;
    if (config.maxConsecutiveFaults < 1 || config.lostAfterMs < 1) {
        return Error{"bumblebee2: max_consecutive_faults and lost_after_ms must be >= 1"};
    }
    if (config.backoffInitialMs > config.backoffMaxMs) {
        return Error{"bumblebee2: backoff_initial_ms must be <= backoff_max_ms"};
    }
    return {};
}

Bumblebee2Source::Bumblebee2Source(std::unique_ptr<Dc1394Bus> bus, const Bumblebee2Config& config)
    : bus_(std::move(bus)),
      config_(config),
      geometry_(config.geometry),
      desired_{config.exposure, config.autoExposure},
      live_{config.exposure, config.autoExposure} {
    geometry_.widthPx = config_.widthPx;
    geometry_.heightPx = config_.heightPx;
    geometry_.fps = config_.fps;
    geometry_.referenceIsLeft = config_.polarizer0degLeft;
    periodNs_ = static_cast<int64_t>(static_cast<double>(kNsPerS) / config_.fps);
    // Until the first open: the period packet (the conservative stamp offset).
    transferNs_ =
        format7TransferNs(config_.widthPx, config_.heightPx,
                          format7PacketBytes(config_.widthPx, config_.heightPx, config_.fps));
    leftBayer_.create(config_.heightPx, config_.widthPx, CV_8UC1);
    rightBayer_.create(config_.heightPx, config_.widthPx, CV_8UC1);
    meterRoi_ = meterRegion(live_.autoExposure, config_.widthPx, config_.heightPx);
}

Bumblebee2Source::~Bumblebee2Source() {
    stop();
    std::lock_guard lock(cameraMutex_);
    teardown();
}

// ---- set-up (supervisor or recovery thread, cameraMutex_ held) --------------

// Enumerates every time (start and each recovery attempt), so a camera
// plugged in later is found; cameraAbsent_ says the bus had none of ours.
Status Bumblebee2Source::findCamera() {
    cameraAbsent_ = false;
    auto cameras = bus_->enumerate();
    if (!cameras) return cameras.error();
    uint64_t guid = 0;
    bool otherBumblebee = false;  // configured GUID absent, another one present: wrong GUID
    std::string seen;
    for (const auto& c : *cameras) {
        otherBumblebee = otherBumblebee || isBumblebee(c);
        const bool wanted = config_.guid == 0 ? isBumblebee(c) : c.guid == config_.guid;
        if (wanted) {
            guid = c.guid;
            break;
        }
        seen += (seen.empty() ? "" : ", ") + c.vendor + " " + c.model;
    }
    if (guid == 0) {
        cameraAbsent_ = !otherBumblebee;
        const std::string found = seen.empty() ? std::string("nothing") : seen;
        if (config_.guid != 0) {
            return Error{"bumblebee2: camera " + guidToString(config_.guid) +
                         " not on the bus (found: " + found + ")"};
        }
        return Error{"bumblebee2: no Point Grey Bumblebee on the bus (found: " + found + ")"};
    }
    auto camera = bus_->open(guid);
    if (!camera) return camera.error();
    camera_ = std::move(camera.value());
    guid_.store(guid, std::memory_order_relaxed);
    // Recovery reopens this very camera, never another one on the bus.
    config_.guid = guid;
    return {};
}

Status Bumblebee2Source::checkBoard() {
    const std::string who = "bumblebee2 " + guidToString(camera_->info().guid);
    auto board = camera_->readRegister(pgr::kSensorBoardInfo);
    if (!board) return board.error();
    const uint32_t kind = *board & pgr::kSensorBoardMask;
    constexpr int kSmallW = 640, kSmallH = 480, kLargeW = 1024, kLargeH = 768;
    int boardW = 0, boardH = 0;
    if (kind == pgr::kBoardColour640 || kind == pgr::kBoardMono640) {
        boardW = kSmallW;
        boardH = kSmallH;
    } else if (kind == pgr::kBoardColour1024 || kind == pgr::kBoardMono1024) {
        boardW = kLargeW;
        boardH = kLargeH;
    } else {
        return Error{who + ": SENSOR_BOARD_INFO (0x1F28) = " + std::to_string(*board) +
                     ": not a known Bumblebee2 sensor board"};
    }
    // The configured size is the Format7 region of interest: at most the sensor.
    if (config_.widthPx > boardW || config_.heightPx > boardH) {
        return Error{who + ": sensor board is " + std::to_string(boardW) + "x" +
                     std::to_string(boardH) + ", smaller than the configured " +
                     std::to_string(config_.widthPx) + "x" + std::to_string(config_.heightPx)};
    }
    const bool boardMono = kind == pgr::kBoardMono640 || kind == pgr::kBoardMono1024;
    auto serial = camera_->readRegister(pgr::kSerialNumber);
    if (!serial) return serial.error();
    serial_.store(*serial, std::memory_order_relaxed);
    auto tile = camera_->readRegister(pgr::kBayerTileMapping);
    if (!tile) return tile.error();
    mono_ = *tile == pgr::kBayerTileMono;
    if (mono_ != boardMono) {
        return Error{who + ": BAYER_TILE_MAPPING (0x1040) and SENSOR_BOARD_INFO disagree on mono"};
    }
    if (!mono_) {
        auto pattern = bayerPatternFromRegister(*tile);
        if (!pattern) return Error{who + ": " + pattern.error().message};
        pattern_ = *pattern;
    }
    return {};
}

Status Bumblebee2Source::programRegisters() {
    const std::string who = "bumblebee2 " + guidToString(camera_->info().guid);
    const uint32_t order = config_.imageOrder == StereoOrder::kLeftFirst
                               ? pgr::kImageOrderLeftFirst
                               : pgr::kImageOrderRightFirst;
    if (Status s = camera_->writeRegister(pgr::kImageOrder, order); !s) return s;
    auto orderBack = camera_->readRegister(pgr::kImageOrder);
    if (!orderBack) return orderBack.error();
    if ((*orderBack & pgr::kImageOrderValueMask) != order) {
        return Error{who + ": image order register 0x884 reads back " + std::to_string(*orderBack) +
                     " after writing " + std::to_string(order)};
    }
    if (Status s = camera_->writeRegister(pgr::kImageDataFormat, config_.byteOrder); !s) return s;
    auto byteBack = camera_->readRegister(pgr::kImageDataFormat);
    if (!byteBack) return byteBack.error();
    if (*byteBack != config_.byteOrder) {
        return Error{who + ": byte order register 0x1048 reads back " + std::to_string(*byteBack) +
                     " after writing " + std::to_string(config_.byteOrder)};
    }
    // A swapped byte order exchanges the two sensors within each pixel.
    const bool leftFirst = (config_.imageOrder == StereoOrder::kLeftFirst) !=
                           (config_.byteOrder == pgr::kByteOrderSwapped);
    effectiveOrder_ = leftFirst ? StereoOrder::kLeftFirst : StereoOrder::kRightFirst;
    auto info = camera_->readRegister(pgr::kFrameInfo);
    if (!info) return info.error();
    frameInfoOn_ = false;
    if (config_.frameInfo && (*info & pgr::kFrameInfoPresent) != 0) {
        const uint32_t want = pgr::kFrameInfoTimestamp | pgr::kFrameInfoCounter;
        if (Status s =
                camera_->writeRegister(pgr::kFrameInfo, (*info & pgr::kFrameInfoEnableMask) | want);
            !s) {
            return s;
        }
        auto back = camera_->readRegister(pgr::kFrameInfo);
        if (!back) return back.error();
        if ((*back & want) != want) {
            return Error{who + ": FRAME_INFO (0x12F8) timestamp/counter bits do not stick"};
        }
        frameInfoOn_ = true;
    }
    return {};
}

Status Bumblebee2Source::readFeatureRanges() {
    for (const CameraFeature feature : {CameraFeature::kGain, CameraFeature::kShutter}) {
        auto range = camera_->featureRange(feature);
        if (!range) return range.error();
        if (!range->present) {
            return Error{std::string("bumblebee2: camera has no ") + toString(feature) +
                         " feature"};
        }
        (feature == CameraFeature::kGain ? gainRange_ : shutterRange_) = *range;
    }
    return {};
}

// Caller's thread (cameraMutex_ held): every value must be one the camera
// accepts, so the capture thread's writes cannot fail on a bad setting.
Status Bumblebee2Source::checkExposure(const CameraExposure& settings) const {
    if (Status s = checkAutoExposureLimits(settings.autoExposure); !s) return s;
    const AutoExposureConfig& ae = settings.autoExposure;
    for (const CameraFeature feature : {CameraFeature::kGain, CameraFeature::kShutter}) {
        const bool isGain = feature == CameraFeature::kGain;
        const FeatureRange& range = isGain ? gainRange_ : shutterRange_;
        const FeatureSetting& want = isGain ? settings.exposure.gain : settings.exposure.shutter;
        const char* unit = isGain ? " dB" : " ms";
        const float scale = isGain ? 1.0F : kMsPerS;  // camera absolute units: dB, s
        const std::string name = std::string("bumblebee2: ") + toString(feature);
        if (ae.enabled) {
            if (!range.absoluteCapable) {
                return Error{
                    "bumblebee2: driver auto-exposure needs absolute gain and shutter "
                    "control"};
            }
            const float lo = isGain ? 0.0F : ae.minShutterMs;
            const float hi = isGain ? ae.maxGainDb : ae.maxShutterMs;
            if (lo < range.minAbsolute * scale || hi > range.maxAbsolute * scale) {
                return Error{name + ": auto-exposure limits " + std::to_string(lo) + "-" +
                             std::to_string(hi) + unit + " outside the camera's range " +
                             std::to_string(range.minAbsolute * scale) + "-" +
                             std::to_string(range.maxAbsolute * scale) + unit};
            }
            continue;  // the driver steers the value itself
        }
        if (want.mode != FeatureMode::kManual) continue;
        if (range.absoluteCapable) {
            const float absolute = want.value / scale;
            if (!(absolute >= range.minAbsolute && absolute <= range.maxAbsolute)) {
                return Error{name + " " + std::to_string(want.value) + unit +
                             " outside the camera's range " +
                             std::to_string(range.minAbsolute * scale) + "-" +
                             std::to_string(range.maxAbsolute * scale) + unit};
            }
        } else if (want.raw < static_cast<int64_t>(range.minRaw) ||
                   want.raw > static_cast<int64_t>(range.maxRaw)) {
            return Error{name + ": camera has no absolute control; set a raw value in " +
                         std::to_string(range.minRaw) + "-" + std::to_string(range.maxRaw)};
        }
    }
    return {};
}

Status Bumblebee2Source::writeAbsolute(CameraFeature feature, float value) {
    const bool isGain = feature == CameraFeature::kGain;
    if (Status s = camera_->setFeatureAbsolute(feature, isGain ? value : value / kMsPerS); !s) {
        return s;
    }
    (isGain ? gainDbNow_ : shutterMsNow_).store(value, std::memory_order_relaxed);
    return {};
}

// One feature per its setting; the value in effect is read back in absolute
// units (dB / ms) where the camera has absolute control, NaN otherwise.
Status Bumblebee2Source::writeFeature(CameraFeature feature, const FeatureSetting& want) {
    const bool isGain = feature == CameraFeature::kGain;
    const FeatureRange& range = isGain ? gainRange_ : shutterRange_;
    if (Status s = camera_->setFeatureMode(feature, want.mode); !s) return s;
    if (want.mode == FeatureMode::kManual) {
        if (range.absoluteCapable) return writeAbsolute(feature, want.value);
        if (Status s = camera_->setFeatureRaw(feature, static_cast<uint32_t>(want.raw)); !s) {
            return s;
        }
    }
    float nowValue = std::numeric_limits<float>::quiet_NaN();
    if (range.absoluteCapable) {
        if (auto v = camera_->featureAbsolute(feature)) nowValue = isGain ? *v : *v * kMsPerS;
    }
    (isGain ? gainDbNow_ : shutterMsNow_).store(nowValue, std::memory_order_relaxed);
    return {};
}

// Open (recovery/supervisor thread) or between frames (capture thread). With
// driver AE the camera's modes are manual and the driver steers absolute
// values: a fresh AE starts from the configured values clamped to the
// limits; `continueAe` (AE already running) keeps the current ones.
Status Bumblebee2Source::applyExposure(const CameraExposure& settings, bool continueAe) {
    live_ = settings;
    meterRoi_ = meterRegion(settings.autoExposure, config_.widthPx, config_.heightPx);
    const AutoExposureConfig& ae = settings.autoExposure;
    if (!ae.enabled) {
        if (Status s = writeFeature(CameraFeature::kGain, settings.exposure.gain); !s) return s;
        return writeFeature(CameraFeature::kShutter, settings.exposure.shutter);
    }
    if (!continueAe) {
        aeShutterMs_ = settings.exposure.shutter.value;
        aeGainDb_ = settings.exposure.gain.value;
    }
    aeShutterMs_ = std::clamp(aeShutterMs_, ae.minShutterMs, ae.maxShutterMs);
    aeGainDb_ = std::clamp(aeGainDb_, 0.0F, ae.maxGainDb);
    aeFramesSinceChange_ = 0;
    for (const CameraFeature feature : {CameraFeature::kShutter, CameraFeature::kGain}) {
        if (Status s = camera_->setFeatureMode(feature, FeatureMode::kManual); !s) return s;
    }
    if (Status s = writeAbsolute(CameraFeature::kShutter, aeShutterMs_); !s) return s;
    return writeAbsolute(CameraFeature::kGain, aeGainDb_);
}

// Format7 is already set to plan.maxBytes. On a bandwidth failure: release
// what this camera holds (leaked by an earlier process or session), step the
// packet down (less bandwidth, longer transfer) and try again.
Status Bumblebee2Source::startCapture(ColorCoding coding, const Format7PacketPlan& plan) {
    uint32_t packet = plan.maxBytes;
    Status setup = camera_->setupCapture(config_.dmaBuffers);
    for (int retry = 1; !setup && retry <= config_.bandwidthRetries; ++retry) {
        stats_.bandwidthRetries.fetch_add(1, std::memory_order_relaxed);
        (void)camera_->isoReleaseAll();
        packet = fallbackPacketBytes(plan, retry, config_.bandwidthRetries);
        setup = camera_->setFormat7Mode3(coding, config_.widthPx, config_.heightPx, packet);
        if (setup) setup = camera_->setupCapture(config_.dmaBuffers);
    }
    if (!setup) {
        return Error{setup.error().message + " (after " + std::to_string(config_.bandwidthRetries) +
                     " iso releases, packets down to " + std::to_string(packet) +
                     " B; is another process using the bus?)"};
    }
    usePacket(packet);
    if (plan.frameRateControl) {
        if (Status s = camera_->setFrameRate(static_cast<float>(config_.fps)); !s) return s;
    }
    if (Status s = camera_->setTransmission(true); !s) return s;
    fd_ = camera_->captureFd();
    if (fd_ < 0) return Error{"bumblebee2: capture fd invalid after capture setup"};
    return {};
}

void Bumblebee2Source::usePacket(uint32_t packetBytes) {
    transferNs_ = format7TransferNs(config_.widthPx, config_.heightPx, packetBytes);
    counters_.packetBytes.store(packetBytes, std::memory_order_relaxed);
    counters_.transferNs.store(transferNs_, std::memory_order_relaxed);
}

Status Bumblebee2Source::openAndConfigure() {
    if (Status s = findCamera(); !s) return s;
    if (Status s = checkBoard(); !s) return s;
    const ColorCoding coding = mono_ ? ColorCoding::kMono16 : ColorCoding::kRaw16;
    auto limits = camera_->format7PacketLimits(coding, config_.widthPx, config_.heightPx);
    if (!limits) return limits.error();
    auto plan = planFormat7Packets(*limits, config_.widthPx, config_.heightPx, config_.fps);
    if (!plan) return plan.error();
    if (Status s =
            camera_->setFormat7Mode3(coding, config_.widthPx, config_.heightPx, plan->maxBytes);
        !s) {
        return s;
    }
    if (Status s = camera_->setIsoSpeed(IsoSpeed::k400); !s) return s;
    if (Status s = programRegisters(); !s) return s;
    if (Status s = readFeatureRanges(); !s) return s;
    if (Status s = checkExposure(desired_); !s) return s;
    if (Status s = applyExposure(desired_, false); !s) return s;
    if (Status s = startCapture(coding, *plan); !s) return s;
    haveLast_ = false;
    consecutiveFaults_ = 0;
    lastFrameNs_ = monotonicNs();
    return {};
}

void Bumblebee2Source::teardown() {
    if (!camera_) return;
    // Each step may fail on a vanished camera; go on with the next regardless.
    (void)camera_->setTransmission(false);
    (void)camera_->stopCapture();
    (void)camera_->isoReleaseAll();
    camera_.reset();
    fd_ = -1;
}

// No camera on the bus is not a start-up error: the source starts lost and
// the recovery thread waits for one. Any other set-up failure is.
Status Bumblebee2Source::start() {
    if (recovery_.joinable()) return Error{"bumblebee2: already started"};
    {
        std::lock_guard lock(cameraMutex_);
        if (Status s = openAndConfigure(); !s) {
            teardown();
            if (!cameraAbsent_) return s;
            setDetail("no camera attached: " + s.error().message + "; re-enumerating");
            lostAtNs_.store(monotonicNs(), std::memory_order_relaxed);
        } else {
            everOpened_ = true;
        }
    }
    stopping_.store(false, std::memory_order_release);
    state_.store(everOpened_ ? SourceState::kRunning : SourceState::kLost,
                 std::memory_order_release);
    recovery_ = std::thread([this] { recoveryLoop(); });
    return {};
}

std::string Bumblebee2Source::stateDetail() const {
    std::lock_guard lock(detailMutex_);
    return detail_;
}

void Bumblebee2Source::setDetail(std::string detail) {
    std::lock_guard lock(detailMutex_);
    detail_ = std::move(detail);
}

void Bumblebee2Source::stop() {
    stopping_.store(true, std::memory_order_release);
    stopSignal_.notify();
    lostSignal_.notify();
    recoveredSignal_.notify();
    if (recovery_.joinable()) recovery_.join();
}

Status Bumblebee2Source::requestExposure(const CameraExposure& settings) {
    std::lock_guard lock(cameraMutex_);
    // Ranges come from the last open; before start() there is nothing to check against.
    if (gainRange_.present) {
        if (Status s = checkExposure(settings); !s) return s;
    } else if (Status s = checkAutoExposureLimits(settings.autoExposure); !s) {
        return s;
    }
    desired_ = settings;              // a reopen applies these
    exposureMailbox_.post(settings);  // the running capture thread applies these
    return {};
}

Status Bumblebee2Source::setExposure(const ExposureSettings& settings) {
    CameraExposure next = exposure();
    next.exposure = settings;
    return requestExposure(next);
}

CameraExposure Bumblebee2Source::exposure() const {
    std::lock_guard lock(cameraMutex_);
    return desired_;
}

void Bumblebee2Source::keepRawFrames() {
    rawCopy_.assign(rawStereoFrameBytes(config_.widthPx, config_.heightPx), 0);
}

RawFrameFormat Bumblebee2Source::rawFormat() const {
    return {config_.widthPx, config_.heightPx, effectiveOrder_, pattern_, mono_, frameInfoOn_};
}

// ---- recovery thread --------------------------------------------------------

bool Bumblebee2Source::waitBackoff(int64_t backoffNs) {
    const int64_t until = monotonicNs() + backoffNs;
    for (int64_t now = monotonicNs(); now < until; now = monotonicNs()) {
        const uint32_t seen = stopSignal_.generation();
        if (stopping_.load(std::memory_order_acquire)) return false;
        stopSignal_.waitFor(seen, until - now);
    }
    return !stopping_.load(std::memory_order_acquire);
}

void Bumblebee2Source::recoveryLoop() {
    while (!stopping_.load(std::memory_order_acquire)) {
        const uint32_t seen = lostSignal_.generation();
        if (state_.load(std::memory_order_acquire) != SourceState::kLost) {
            lostSignal_.waitFor(seen, kRecoveryIdleWaitNs);
            continue;
        }
        state_.store(SourceState::kRecovering, std::memory_order_release);
        const int64_t lostAt = lostAtNs_.load(std::memory_order_relaxed);
        int64_t timeoutFromNs = lostAt;
        int64_t backoffNs = config_.backoffInitialMs * kNsPerMs;
        for (int attempt = 0;; ++attempt) {
            Status reopened;
            bool absent = false;
            {
                std::lock_guard lock(cameraMutex_);
                if (camera_ && attempt % kBusResetEveryAttempts == 1) (void)camera_->resetBus();
                teardown();
                reopened = openAndConfigure();
                if (!reopened) teardown();
                absent = cameraAbsent_;
            }
            const int64_t now = monotonicNs();
            if (!reopened) {
                setDetail(std::string(absent ? "no camera attached: " : "camera lost: ") +
                          reopened.error().message + "; re-enumerating");
            }
            // Waiting for a first camera is never fatal: the timeout counts
            // from the first attempt that found one (or from the loss).
            if (!reopened && absent && !everOpened_) timeoutFromNs = now;
            if (reopened) {
                everOpened_ = true;
                setDetail({});
                stats_.recoveries.fetch_add(1, std::memory_order_relaxed);
                stats_.lastRecoveryNs.store(now - lostAt, std::memory_order_relaxed);
                counters_.lastRecoveryNs.store(now - lostAt, std::memory_order_relaxed);
                counters_.recoveries.fetch_add(1, std::memory_order_release);
                state_.store(SourceState::kRunning, std::memory_order_release);
                recoveredSignal_.notify();
                break;
            }
            if (now - timeoutFromNs + backoffNs > config_.recoveryTimeoutMs * kNsPerMs) {
                fatal_.store(true, std::memory_order_release);
                state_.store(SourceState::kLost, std::memory_order_release);
                recoveredSignal_.notify();
                return;
            }
            if (!waitBackoff(backoffNs)) return;
            backoffNs = std::min(backoffNs * 2, config_.backoffMaxMs * kNsPerMs);
        }
    }
}

// ---- capture thread ---------------------------------------------------------

void Bumblebee2Source::declareLost() {
    counters_.faults.fetch_add(1, std::memory_order_relaxed);
    lostAtNs_.store(monotonicNs(), std::memory_order_relaxed);
    state_.store(SourceState::kLost, std::memory_order_release);
    lostSignal_.notify();
}

bool Bumblebee2Source::checkFrameInfo(const uint8_t* data, size_t bytes, int64_t hostNs,
                                      int64_t& captureNs) {
    EmbeddedFrameInfo info;
    (void)readFrameInfo(data, bytes, info);
    const int64_t hostCaptureNs = hostNs - transferNs_;
    if (!haveLast_) {
        // First frame of a session: anchor the camera clock to the host.
        if (lastHostNs_ != 0) {
            const int64_t gap =
                std::max<int64_t>(1, (hostNs - lastHostNs_ + periodNs_ / 2) / periodNs_);
            counters_.skipped.fetch_add(static_cast<uint64_t>(gap - 1), std::memory_order_relaxed);
            sequence_ += static_cast<uint64_t>(gap);
        }
        haveLast_ = true;
        lastCounter_ = info.frameCounter;
        lastCycleTime_ = info.cycleTime;
        anchorHostNs_ = hostCaptureNs;
        anchorCycleNs_ = 0;
        captureNs = hostCaptureNs;
        return true;
    }
    const uint32_t delta = info.frameCounter - lastCounter_;
    if (delta > kMaxPlausibleCounterGap) return false;  // garbage: keep the last good header
    const double dtUs = cycleTimeDeltaUs(info.cycleTime, lastCycleTime_);
    const double periodUs = static_cast<double>(periodNs_) / static_cast<double>(kNsPerUs);
    const bool spacingOk = std::abs(dtUs - static_cast<double>(delta) * periodUs) <=
                           kSpacingTolerancePeriods * periodUs;
    // Stuck counter or spacing mismatch: resync on this header, drop the frame.
    lastCounter_ = info.frameCounter;
    lastCycleTime_ = info.cycleTime;
    if (delta == 0 || !spacingOk) return false;
    counters_.skipped.fetch_add(delta - 1, std::memory_order_relaxed);
    sequence_ += delta;
    anchorCycleNs_ += static_cast<int64_t>(dtUs * static_cast<double>(kNsPerUs));
    captureNs = anchorHostNs_ + anchorCycleNs_;
    if (captureNs > hostNs || hostCaptureNs - captureNs > kReanchorPeriods * periodNs_) {
        anchorHostNs_ = hostCaptureNs;
        anchorCycleNs_ = 0;
        captureNs = hostCaptureNs;
    }
    return true;
}

// Capture thread: meters both sides on the Bayer planes (no allocation) and,
// with driver AE on, steers shutter first, then gain, towards the target.
void Bumblebee2Source::meterAndSteer(StereoFrame& out) {
    const double left = cv::mean(leftBayer_(meterRoi_))[0];
    const double right = cv::mean(rightBayer_(meterRoi_))[0];
    out.brightnessRatio =
        right > 0.0 ? static_cast<float>(left / right) : std::numeric_limits<float>::quiet_NaN();
    const AutoExposureConfig& ae = live_.autoExposure;
    if (!ae.enabled || ++aeFramesSinceChange_ <= ae.settleFrames) return;
    const bool meterLeft = ae.meterReference == config_.polarizer0degLeft;
    const double level = std::max(meterLeft ? left : right, 1.0);
    const double correction = ae.targetLevel / level;
    if (std::abs(correction - 1.0) <= ae.toleranceFraction) return;
    const auto maxShutterMs = static_cast<double>(ae.maxShutterMs);
    const double totalMs =
        static_cast<double>(aeShutterMs_) *
        std::pow(10.0, static_cast<double>(aeGainDb_) / kDbPerDecade) *
        std::pow(std::clamp(correction, 1.0 / kMaxAeStep, kMaxAeStep), ae.damping);
    const auto shutterMs =
        static_cast<float>(std::clamp(totalMs, static_cast<double>(ae.minShutterMs), maxShutterMs));
    const float gainDb =
        totalMs > maxShutterMs
            ? std::min(ae.maxGainDb,
                       static_cast<float>(kDbPerDecade * std::log10(totalMs / maxShutterMs)))
            : 0.0F;
    if (shutterMs == aeShutterMs_ && gainDb == aeGainDb_) return;  // at a limit
    const bool ok =
        camera_->setFeatureAbsolute(CameraFeature::kShutter, shutterMs / kMsPerS).ok() &&
        camera_->setFeatureAbsolute(CameraFeature::kGain, gainDb).ok();
    (ok ? stats_.exposureChanges : stats_.exposureErrors).fetch_add(1, std::memory_order_relaxed);
    if (!ok) return;
    aeShutterMs_ = shutterMs;
    aeGainDb_ = gainDb;
    aeFramesSinceChange_ = 0;
    shutterMsNow_.store(shutterMs, std::memory_order_relaxed);
    gainDbNow_.store(gainDb, std::memory_order_relaxed);
}

FrameStatus Bumblebee2Source::convertFrame(const DequeuedFrame& frame, StereoFrame& out) {
    const int w = config_.widthPx;
    const int h = config_.heightPx;
    if (frame.data == nullptr || frame.bytes < rawStereoFrameBytes(w, h) || frame.widthPx != w ||
        frame.heightPx != h) {
        stats_.shortFrames.fetch_add(1, std::memory_order_relaxed);
        return FrameStatus::kSourceFault;
    }
    const int64_t hostNs = monotonicNs();
    int64_t captureNs = hostNs - transferNs_;
    if (frameInfoOn_) {
        if (!checkFrameInfo(frame.data, frame.bytes, hostNs, captureNs)) {
            stats_.corrupt.fetch_add(1, std::memory_order_relaxed);
            return FrameStatus::kSourceFault;
        }
    } else {
        const int64_t gap =
            lastHostNs_ == 0
                ? 1
                : std::max<int64_t>(1, (hostNs - lastHostNs_ + periodNs_ / 2) / periodNs_);
        counters_.skipped.fetch_add(static_cast<uint64_t>(gap - 1), std::memory_order_relaxed);
        sequence_ += static_cast<uint64_t>(gap);
    }
    lastHostNs_ = hostNs;
    const RawFrameFormat format{w, h, effectiveOrder_, pattern_, mono_, frameInfoOn_};
    (void)convertStereoFrame(frame.data, frame.bytes, format, leftBayer_, rightBayer_, out.left,
                             out.right);
    meterAndSteer(out);
    out.referenceIsLeft = config_.polarizer0degLeft;
    out.sequence = sequence_;
    out.sourceIndex = -1;
    out.captureMonoNs = captureNs;
    out.captureRealtimeNs = realtimeNs() - (hostNs - captureNs);
    out.gainDb = gainDbNow_.load(std::memory_order_relaxed);
    out.shutterMs = shutterMsNow_.load(std::memory_order_relaxed);
    return FrameStatus::kOk;
}

// Capture thread, between two frames: settings posted by requestExposure().
// No lock, no allocation (the mailbox holds the copies).
void Bumblebee2Source::applyPendingExposure() {
    CameraExposure next;
    if (!exposureMailbox_.take(next)) return;
    const bool continueAe = live_.autoExposure.enabled && next.autoExposure.enabled;
    const bool ok = applyExposure(next, continueAe).ok();
    (ok ? stats_.exposureUpdates : stats_.exposureErrors).fetch_add(1, std::memory_order_relaxed);
}

FrameStatus Bumblebee2Source::read(StereoFrame& out, int64_t timeoutNs) {
    const int64_t deadline = monotonicNs() + timeoutNs;
    if (fatal_.load(std::memory_order_acquire)) return FrameStatus::kSourceFault;
    if (state_.load(std::memory_order_acquire) != SourceState::kRunning) {
        const uint32_t seen = recoveredSignal_.generation();
        if (state_.load(std::memory_order_acquire) != SourceState::kRunning) {
            recoveredSignal_.waitFor(seen, timeoutNs);
        }
        if (state_.load(std::memory_order_acquire) != SourceState::kRunning) {
            counters_.timeouts.fetch_add(1, std::memory_order_relaxed);
            return fatal_.load(std::memory_order_acquire) ? FrameStatus::kSourceFault
                                                          : FrameStatus::kTimeout;
        }
    }
    applyPendingExposure();
    for (;;) {
        const int64_t now = monotonicNs();
        if (now >= deadline || stopping_.load(std::memory_order_acquire)) {
            counters_.timeouts.fetch_add(1, std::memory_order_relaxed);
            if (now - lastFrameNs_ > config_.lostAfterMs * kNsPerMs) declareLost();
            return FrameStatus::kTimeout;
        }
        const int64_t remaining = deadline - now;
        const timespec wait = toTimespec(remaining);
        pollfd pfd{fd_, POLLIN, 0};
        const auto polled = posixCall(kFramePoll, ::ppoll, &pfd, nfds_t{1}, &wait, nullptr);
        if (polled.errnum() == EINTR) continue;
        if (polled.ok() && polled.value() == 0) continue;  // the deadline check above reports it
        if (!polled.ok() || (pfd.revents & (POLLERR | POLLHUP | POLLNVAL)) != 0) {
            declareLost();
            return FrameStatus::kSourceFault;
        }
        DequeuedFrame frame;
        const DeviceStatus dequeued = camera_->dequeue(frame);
        if (dequeued == DeviceStatus::kNoFrame) continue;
        if (dequeued != DeviceStatus::kOk) {
            declareLost();
            return FrameStatus::kSourceFault;
        }
        const FrameStatus converted = convertFrame(frame, out);
        if (converted == FrameStatus::kOk && !rawCopy_.empty()) {
            std::memcpy(rawCopy_.data(), frame.data, rawCopy_.size());  // sized at start-up
        }
        const DeviceStatus requeued = camera_->enqueue(frame);
        if (converted == FrameStatus::kOk && requeued == DeviceStatus::kOk) {
            consecutiveFaults_ = 0;
            lastFrameNs_ = monotonicNs();
            counters_.delivered.fetch_add(1, std::memory_order_relaxed);
            return FrameStatus::kOk;
        }
        counters_.faults.fetch_add(1, std::memory_order_relaxed);
        if (requeued != DeviceStatus::kOk || ++consecutiveFaults_ >= config_.maxConsecutiveFaults) {
            declareLost();
        }
        return FrameStatus::kSourceFault;
    }
}

}  // namespace canopy::drivers
