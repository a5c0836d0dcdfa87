// The real Dc1394Bus / Dc1394Camera over libdc1394 2.2. Every libdc1394
// call is made exactly once here, through check(), which maps its error
// code to canopy::Error naming the call, the camera and the library's text.
// Untested without a Bumblebee2 on the bus (see the hardware test).
#include <dc1394/dc1394.h>

#include <cstdio>

#include "canopy/drivers/dc1394_api.h"

namespace canopy::drivers {
namespace {

Status check(dc1394error_t err, const char* call, uint64_t guid) {
    if (err == DC1394_SUCCESS) return {};
    return Error{std::string("libdc1394 ") + call + " (camera " + guidToString(guid) +
                 "): " + dc1394_error_get_string(err)};
}

dc1394feature_t toDc(CameraFeature feature) {
    return feature == CameraFeature::kGain ? DC1394_FEATURE_GAIN : DC1394_FEATURE_SHUTTER;
}

dc1394feature_mode_t toDc(FeatureMode mode) {
    switch (mode) {
        case FeatureMode::kManual:
            return DC1394_FEATURE_MODE_MANUAL;
        case FeatureMode::kAuto:
            return DC1394_FEATURE_MODE_AUTO;
        case FeatureMode::kOnePush:
            return DC1394_FEATURE_MODE_ONE_PUSH_AUTO;
    }
    return DC1394_FEATURE_MODE_MANUAL;
}

class RealCamera final : public Dc1394Camera {
  public:
    RealCamera(dc1394camera_t* camera, CameraInfo info) : camera_(camera), info_(std::move(info)) {}
    ~RealCamera() override { dc1394_camera_free(camera_); }
    RealCamera(const RealCamera&) = delete;
    RealCamera& operator=(const RealCamera&) = delete;

    const CameraInfo& info() const override { return info_; }

    Result<uint32_t> readRegister(uint64_t offset) override {
        uint32_t value = 0;
        if (Status s = check(dc1394_get_control_register(camera_, offset, &value),
                             "dc1394_get_control_register", info_.guid);
            !s) {
            return s.error();
        }
        return value;
    }
    Status writeRegister(uint64_t offset, uint32_t value) override {
        return check(dc1394_set_control_register(camera_, offset, value),
                     "dc1394_set_control_register", info_.guid);
    }

    Status setFormat7Mode3(ColorCoding coding, int widthPx, int heightPx,
                           uint32_t packetBytes) override {
        const dc1394color_coding_t dcCoding =
            coding == ColorCoding::kRaw16 ? DC1394_COLOR_CODING_RAW16 : DC1394_COLOR_CODING_MONO16;
        if (Status s = check(dc1394_video_set_mode(camera_, DC1394_VIDEO_MODE_FORMAT7_3),
                             "dc1394_video_set_mode(FORMAT7_3)", info_.guid);
            !s) {
            return s;
        }
        return check(
            dc1394_format7_set_roi(camera_, DC1394_VIDEO_MODE_FORMAT7_3, dcCoding,
                                   static_cast<int32_t>(packetBytes), 0, 0, widthPx, heightPx),
            "dc1394_format7_set_roi", info_.guid);
    }
    Result<Format7PacketLimits> format7PacketLimits(ColorCoding coding, int widthPx,
                                                    int heightPx) override {
        constexpr dc1394video_mode_t kMode = DC1394_VIDEO_MODE_FORMAT7_3;
        const dc1394color_coding_t dcCoding =
            coding == ColorCoding::kRaw16 ? DC1394_COLOR_CODING_RAW16 : DC1394_COLOR_CODING_MONO16;
        // The limits depend on the mode's size and coding: set them first.
        Status s = check(dc1394_video_set_mode(camera_, kMode), "dc1394_video_set_mode(FORMAT7_3)",
                         info_.guid);
        if (s) {
            s = check(dc1394_format7_set_color_coding(camera_, kMode, dcCoding),
                      "dc1394_format7_set_color_coding", info_.guid);
        }
        if (s) {
            s = check(dc1394_format7_set_image_position(camera_, kMode, 0, 0),
                      "dc1394_format7_set_image_position", info_.guid);
        }
        if (s) {
            s = check(dc1394_format7_set_image_size(camera_, kMode, static_cast<uint32_t>(widthPx),
                                                    static_cast<uint32_t>(heightPx)),
                      "dc1394_format7_set_image_size", info_.guid);
        }
        Format7PacketLimits limits;
        if (s) {
            s = check(dc1394_format7_get_packet_parameters(camera_, kMode, &limits.unitBytes,
                                                           &limits.maxBytes),
                      "dc1394_format7_get_packet_parameters", info_.guid);
        }
        if (!s) return s.error();
        dc1394bool_t flag = DC1394_FALSE;
        if (dc1394_feature_is_present(camera_, DC1394_FEATURE_FRAME_RATE, &flag) ==
                DC1394_SUCCESS &&
            flag == DC1394_TRUE &&
            dc1394_feature_has_absolute_control(camera_, DC1394_FEATURE_FRAME_RATE, &flag) ==
                DC1394_SUCCESS) {
            limits.frameRateControl = flag == DC1394_TRUE;
        }
        return limits;
    }
    Status setFrameRate(float fps) override {
        constexpr dc1394feature_t kFeature = DC1394_FEATURE_FRAME_RATE;
        Status s = check(dc1394_feature_set_power(camera_, kFeature, DC1394_ON),
                         "dc1394_feature_set_power(FRAME_RATE)", info_.guid);
        if (s) {
            s = check(dc1394_feature_set_mode(camera_, kFeature, DC1394_FEATURE_MODE_MANUAL),
                      "dc1394_feature_set_mode(FRAME_RATE)", info_.guid);
        }
        if (s) {
            s = check(dc1394_feature_set_absolute_control(camera_, kFeature, DC1394_ON),
                      "dc1394_feature_set_absolute_control(FRAME_RATE)", info_.guid);
        }
        if (!s) return s;
        return check(dc1394_feature_set_absolute_value(camera_, kFeature, fps),
                     "dc1394_feature_set_absolute_value(FRAME_RATE)", info_.guid);
    }
    Status setIsoSpeed(IsoSpeed /*speed*/) override {
        return check(dc1394_video_set_iso_speed(camera_, DC1394_ISO_SPEED_400),
                     "dc1394_video_set_iso_speed(400)", info_.guid);
    }

    Result<FeatureRange> featureRange(CameraFeature feature) override {
        FeatureRange range;
        dc1394bool_t flag = DC1394_FALSE;
        if (Status s = check(dc1394_feature_is_present(camera_, toDc(feature), &flag),
                             "dc1394_feature_is_present", info_.guid);
            !s) {
            return s.error();
        }
        range.present = flag == DC1394_TRUE;
        if (!range.present) return range;
        if (Status s = check(
                dc1394_feature_get_boundaries(camera_, toDc(feature), &range.minRaw, &range.maxRaw),
                "dc1394_feature_get_boundaries", info_.guid);
            !s) {
            return s.error();
        }
        if (Status s = check(dc1394_feature_has_absolute_control(camera_, toDc(feature), &flag),
                             "dc1394_feature_has_absolute_control", info_.guid);
            !s) {
            return s.error();
        }
        range.absoluteCapable = flag == DC1394_TRUE;
        if (!range.absoluteCapable) return range;
        if (Status s = check(dc1394_feature_get_absolute_boundaries(
                                 camera_, toDc(feature), &range.minAbsolute, &range.maxAbsolute),
                             "dc1394_feature_get_absolute_boundaries", info_.guid);
            !s) {
            return s.error();
        }
        return range;
    }
    Status setFeatureMode(CameraFeature feature, FeatureMode mode) override {
        return check(dc1394_feature_set_mode(camera_, toDc(feature), toDc(mode)),
                     "dc1394_feature_set_mode", info_.guid);
    }
    Status setFeatureAbsolute(CameraFeature feature, float value) override {
        if (Status s = check(dc1394_feature_set_absolute_control(camera_, toDc(feature), DC1394_ON),
                             "dc1394_feature_set_absolute_control", info_.guid);
            !s) {
            return s;
        }
        return check(dc1394_feature_set_absolute_value(camera_, toDc(feature), value),
                     "dc1394_feature_set_absolute_value", info_.guid);
    }
    Status setFeatureRaw(CameraFeature feature, uint32_t value) override {
        if (Status s =
                check(dc1394_feature_set_absolute_control(camera_, toDc(feature), DC1394_OFF),
                      "dc1394_feature_set_absolute_control", info_.guid);
            !s) {
            return s;
        }
        return check(dc1394_feature_set_value(camera_, toDc(feature), value),
                     "dc1394_feature_set_value", info_.guid);
    }
    Result<float> featureAbsolute(CameraFeature feature) override {
        float value = 0.0F;
        if (Status s = check(dc1394_feature_get_absolute_value(camera_, toDc(feature), &value),
                             "dc1394_feature_get_absolute_value", info_.guid);
            !s) {
            return s.error();
        }
        return value;
    }

    Status setTransmission(bool on) override {
        return check(dc1394_video_set_transmission(camera_, on ? DC1394_ON : DC1394_OFF),
                     "dc1394_video_set_transmission", info_.guid);
    }
    Status setupCapture(int dmaBuffers) override {
        return check(dc1394_capture_setup(camera_, static_cast<uint32_t>(dmaBuffers),
                                          DC1394_CAPTURE_FLAGS_DEFAULT),
                     "dc1394_capture_setup (iso bandwidth/channel allocation)", info_.guid);
    }
    Status stopCapture() override {
        return check(dc1394_capture_stop(camera_), "dc1394_capture_stop", info_.guid);
    }
    int captureFd() const override { return dc1394_capture_get_fileno(camera_); }

    DeviceStatus dequeue(DequeuedFrame& out) override {
        dc1394video_frame_t* frame = nullptr;
        const dc1394error_t err =
            dc1394_capture_dequeue(camera_, DC1394_CAPTURE_POLICY_POLL, &frame);
        if (err != DC1394_SUCCESS) return DeviceStatus::kDeviceLost;
        if (frame == nullptr) return DeviceStatus::kNoFrame;
        out.data = frame->image;
        out.bytes = frame->image_bytes;
        out.widthPx = static_cast<int>(frame->size[0]);
        out.heightPx = static_cast<int>(frame->size[1]);
        out.handle = frame;
        return DeviceStatus::kOk;
    }
    DeviceStatus enqueue(DequeuedFrame& frame) override {
        auto* dcFrame = static_cast<dc1394video_frame_t*>(frame.handle);
        frame = DequeuedFrame{};
        if (dcFrame == nullptr) return DeviceStatus::kError;
        return dc1394_capture_enqueue(camera_, dcFrame) == DC1394_SUCCESS ? DeviceStatus::kOk
                                                                          : DeviceStatus::kError;
    }

    Status isoReleaseAll() override {
        return check(dc1394_iso_release_all(camera_), "dc1394_iso_release_all", info_.guid);
    }
    Status resetBus() override {
        return check(dc1394_reset_bus(camera_), "dc1394_reset_bus", info_.guid);
    }

  private:
    dc1394camera_t* camera_;
    CameraInfo info_;
};

class RealBus final : public Dc1394Bus {
  public:
    explicit RealBus(dc1394_t* context) : context_(context) {}
    ~RealBus() override { dc1394_free(context_); }
    RealBus(const RealBus&) = delete;
    RealBus& operator=(const RealBus&) = delete;

    Result<std::vector<CameraInfo>> enumerate() override {
        dc1394camera_list_t* list = nullptr;
        if (Status s =
                check(dc1394_camera_enumerate(context_, &list), "dc1394_camera_enumerate", 0);
            !s) {
            return s.error();
        }
        std::vector<CameraInfo> cameras;
        for (uint32_t i = 0; i < list->num; ++i) {
            auto opened = open(list->ids[i].guid);
            if (opened) cameras.push_back(opened.value()->info());
        }
        dc1394_camera_free_list(list);
        return cameras;
    }

    Result<std::unique_ptr<Dc1394Camera>> open(uint64_t guid) override {
        dc1394camera_t* camera = dc1394_camera_new(context_, guid);
        if (camera == nullptr) {
            return Error{"libdc1394 dc1394_camera_new: no camera with GUID " + guidToString(guid) +
                         " (unplugged, or no permission on /dev/fw*: see deploy/udev)"};
        }
        CameraInfo info;
        info.guid = camera->guid;
        info.vendorId = camera->vendor_id;
        info.modelId = camera->model_id;
        info.vendor = camera->vendor != nullptr ? camera->vendor : "";
        info.model = camera->model != nullptr ? camera->model : "";
        return std::unique_ptr<Dc1394Camera>(new RealCamera(camera, std::move(info)));
    }

  private:
    dc1394_t* context_;
};

}  // namespace

Result<std::unique_ptr<Dc1394Bus>> createDc1394Bus() {
    dc1394_t* context = dc1394_new();
    if (context == nullptr) {
        return Error{"libdc1394 dc1394_new: cannot initialise (no FireWire stack / no /dev/fw*)"};
    }
    return std::unique_ptr<Dc1394Bus>(new RealBus(context));
}

const char* toString(CameraFeature feature) {
    return feature == CameraFeature::kGain ? "gain" : "shutter";
}

const char* toString(FeatureMode mode) {
    switch (mode) {
        case FeatureMode::kManual:
            return "manual";
        case FeatureMode::kAuto:
            return "auto";
        case FeatureMode::kOnePush:
            return "one-push";
    }
    return "manual";
}

std::string guidToString(uint64_t guid) {
    char text[24];
    std::snprintf(text, sizeof(text), "0x%016llx", static_cast<unsigned long long>(guid));
    return text;
}

}  // namespace canopy::drivers
