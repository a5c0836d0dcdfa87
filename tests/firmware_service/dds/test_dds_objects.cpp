// The per-frame object topics (obstacles, water_bodies, label_image) over
// real Cyclone DDS on loopback: in one process, and into canopy-view in
// another process, which records them (obstacles.jsonl, water_bodies.jsonl,
// labels/*.png, maps with the objects drawn in). Domain ids 190..199.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "canopy/dds/publisher.h"
#include "canopy/dds/subscriber.h"
#include "canopy/test/dds_domains.h"
#include "child_process.h"
#include "dds_test_util.h"

namespace canopy::dds {
namespace {

using test::Child;
using test::waitUntil;

constexpr uint32_t kDomainObstacles = canopy::test::domain::kObstacles;
constexpr uint32_t kDomainWater = canopy::test::domain::kWater;
constexpr uint32_t kDomainLabels = canopy::test::domain::kLabels;
constexpr uint32_t kDomainLabelsOff = canopy::test::domain::kLabelsOff;
constexpr uint32_t kDomainLabelsLarge = canopy::test::domain::kLabelsLarge;
constexpr uint32_t kDomainView = canopy::test::domain::kObjectsView;

constexpr double kFramePeriodS = 1.0 / 15;
constexpr uint32_t kSensorId = 31;
constexpr int kTrunks = 3;
constexpr int kObstacles = 2;
constexpr int kBodies = 2;
constexpr int kOutline = 5;
constexpr int kLabelWidth = 64;
constexpr int kLabelHeight = 48;
constexpr int kLabelStride = 80;  // row padding, as a cv::Mat ROI has
constexpr int kClassCount = 5;
constexpr uint64_t kSequence = 77;
constexpr int64_t kCaptureToPublishNs = 21 * kNsPerMs;
constexpr int kViewFrames = 3;
constexpr int64_t kViewTimeoutNs = 20 * kNsPerS * test::kTimingScale;

DdsConfig publisherConfig(uint32_t domainId) {
    DdsConfig config;
    config.domainId = domainId;
    config.sensorId = kSensorId;
    config.framePeriodS = kFramePeriodS;
    return config;
}

SubscriberConfig subscriberConfig(uint32_t domainId) {
    SubscriberConfig config;
    config.domainId = domainId;
    config.framePeriodS = kFramePeriodS;
    return config;
}

template <typename T, typename Config>
std::unique_ptr<T> make(const Config& config) {
    auto created = T::create(config);
    EXPECT_TRUE(created.ok()) << (created.ok() ? "" : created.error().message);
    return created.ok() ? std::move(created.value()) : nullptr;
}

// Every field different, so a swapped or dropped one shows.
ObstacleListInfo makeObstacles(float salt) {
    ObstacleListInfo list;
    list.trunkCount = kTrunks;
    for (int i = 0; i < kTrunks; ++i) {
        const float f = salt + static_cast<float>(i) * 10.0f;
        list.trunks[static_cast<size_t>(i)] = {f + 1.0f, f + 2.0f, f + 3.0f, f + 4.0f,
                                               f + 5.0f, f + 6.0f, f + 7.0f, 0.5f};
    }
    list.obstacleCount = kObstacles;
    list.obstaclesDropped = 9;
    for (int i = 0; i < kObstacles; ++i) {
        const float f = salt + static_cast<float>(i) * 100.0f;
        list.obstacles[static_cast<size_t>(i)] = {
            f + 1.0f, f + 2.0f, f + 3.0f, f + 4.0f,
            f + 5.0f, f + 6.0f, f + 7.0f, static_cast<uint32_t>(i + 12)};
    }
    return list;
}

WaterBodiesInfo makeWater(float salt) {
    WaterBodiesInfo water;
    water.bodyCount = kBodies;
    for (int i = 0; i < kBodies; ++i) {
        WaterBodyInfo& b = water.bodies[static_cast<size_t>(i)];
        const float f = salt + static_cast<float>(i) * 10.0f;
        b.nearestRangeM = f + 1.0f;
        b.areaM2 = f + 2.0f;
        b.confidence = 0.25f * static_cast<float>(i + 1);
        b.outlineCount = kOutline;
        for (int v = 0; v < kOutline; ++v) {
            b.outlineXM[static_cast<size_t>(v)] = f + static_cast<float>(v);
            b.outlineYM[static_cast<size_t>(v)] = -f - static_cast<float>(v);
        }
    }
    return water;
}

std::vector<uint8_t> makeLabels(int width, int height, int stride) {
    std::vector<uint8_t> pixels(static_cast<size_t>(stride) * static_cast<size_t>(height), 255);
    for (int v = 0; v < height; ++v) {
        for (int u = 0; u < width; ++u) {
            pixels[static_cast<size_t>(v * stride + u)] =
                static_cast<uint8_t>((u + v) % kClassCount);
        }
    }
    return pixels;
}

void expectSameObstacles(const ObstacleListInfo& got, const ObstacleListInfo& sent) {
    ASSERT_EQ(got.trunkCount, sent.trunkCount);
    for (int i = 0; i < sent.trunkCount; ++i) {
        const TrunkInfo& a = got.trunks[static_cast<size_t>(i)];
        const TrunkInfo& b = sent.trunks[static_cast<size_t>(i)];
        EXPECT_EQ(a.xM, b.xM);
        EXPECT_EQ(a.yM, b.yM);
        EXPECT_EQ(a.diameterM, b.diameterM);
        EXPECT_EQ(a.rangeM, b.rangeM);
        EXPECT_EQ(a.rangeSigmaM, b.rangeSigmaM);
        EXPECT_EQ(a.bearingDeg, b.bearingDeg);
        EXPECT_EQ(a.tiltDeg, b.tiltDeg);
        EXPECT_EQ(a.confidence, b.confidence);
    }
    ASSERT_EQ(got.obstacleCount, sent.obstacleCount);
    EXPECT_EQ(got.obstaclesDropped, sent.obstaclesDropped);
    for (int i = 0; i < sent.obstacleCount; ++i) {
        const ObstacleInfo& a = got.obstacles[static_cast<size_t>(i)];
        const ObstacleInfo& b = sent.obstacles[static_cast<size_t>(i)];
        EXPECT_EQ(a.xM, b.xM);
        EXPECT_EQ(a.yM, b.yM);
        EXPECT_EQ(a.minXM, b.minXM);
        EXPECT_EQ(a.maxXM, b.maxXM);
        EXPECT_EQ(a.minYM, b.minYM);
        EXPECT_EQ(a.maxYM, b.maxYM);
        EXPECT_EQ(a.maxHeightM, b.maxHeightM);
        EXPECT_EQ(a.cellCount, b.cellCount);
    }
}

template <typename Take>
bool receive(Subscriber& sub, WaitFor what, Take take) {
    const int64_t deadlineNs = monotonicNs() + test::kDiscoveryTimeoutNs;
    while (!take()) {
        const int64_t leftNs = deadlineNs - monotonicNs();
        if (leftNs <= 0) {
            return false;
        }
        sub.waitForData(leftNs, what);
    }
    return true;
}

TEST(DdsObjects, ObstacleListRoundTripCarriesEveryField) {
    // Arrange
    auto sut = make<Publisher>(publisherConfig(kDomainObstacles));
    auto sub = make<Subscriber>(subscriberConfig(kDomainObstacles));
    ASSERT_TRUE(sut && sub);
    ASSERT_TRUE(waitUntil([&] { return sut->stats().obstacleSubscribers >= 1; }));
    const ObstacleListInfo sent = makeObstacles(0.5f);
    const int64_t captureNs = realtimeNs() - kCaptureToPublishNs;

    // Act
    ASSERT_TRUE(sut->publishObstacles({captureNs, kSequence, kCaptureToPublishNs}, sent));
    ReceivedObstacles got;
    ASSERT_TRUE(receive(*sub, WaitFor::kObstacles, [&] { return sub->takeObstacles(got); }));

    // Assert
    EXPECT_EQ(got.header.stampRealtimeNs, captureNs);
    EXPECT_EQ(got.header.sensorId, kSensorId);
    EXPECT_EQ(got.header.sequence, kSequence);
    EXPECT_EQ(got.header.frameId, "base_link");
    EXPECT_EQ(got.header.captureToPublishNs, kCaptureToPublishNs);
    EXPECT_GE(got.receiveRealtimeNs, got.sourceTimestampNs);
    expectSameObstacles(got.list, sent);
    EXPECT_EQ(sut->stats().obstaclesWritten, 1u);
}

TEST(DdsObjects, WaterBodiesRoundTripCarriesEveryField) {
    // Arrange
    auto sut = make<Publisher>(publisherConfig(kDomainWater));
    auto sub = make<Subscriber>(subscriberConfig(kDomainWater));
    ASSERT_TRUE(sut && sub);
    ASSERT_TRUE(waitUntil([&] { return sut->stats().waterSubscribers >= 1; }));
    const WaterBodiesInfo sent = makeWater(2.5f);
    const int64_t captureNs = realtimeNs() - kCaptureToPublishNs;

    // Act
    ASSERT_TRUE(sut->publishWaterBodies({captureNs, kSequence, kCaptureToPublishNs}, sent));
    ReceivedWaterBodies got;
    ASSERT_TRUE(receive(*sub, WaitFor::kWaterBodies, [&] { return sub->takeWaterBodies(got); }));

    // Assert
    EXPECT_EQ(got.header.stampRealtimeNs, captureNs);
    EXPECT_EQ(got.header.sensorId, kSensorId);
    EXPECT_EQ(got.header.sequence, kSequence);
    EXPECT_EQ(got.header.captureToPublishNs, kCaptureToPublishNs);
    ASSERT_EQ(got.water.bodyCount, sent.bodyCount);
    for (int i = 0; i < sent.bodyCount; ++i) {
        const WaterBodyInfo& a = got.water.bodies[static_cast<size_t>(i)];
        const WaterBodyInfo& b = sent.bodies[static_cast<size_t>(i)];
        EXPECT_EQ(a.nearestRangeM, b.nearestRangeM);
        EXPECT_EQ(a.areaM2, b.areaM2);
        EXPECT_EQ(a.confidence, b.confidence);
        ASSERT_EQ(a.outlineCount, b.outlineCount);
        EXPECT_EQ(a.outlineXM, b.outlineXM);
        EXPECT_EQ(a.outlineYM, b.outlineYM);
    }
}

TEST(DdsObjects, LabelImageRoundTripsWhenEnabled) {
    // Arrange
    DdsConfig config = publisherConfig(kDomainLabels);
    config.publishLabelImage = true;
    auto sut = make<Publisher>(config);
    auto sub = make<Subscriber>(subscriberConfig(kDomainLabels));
    ASSERT_TRUE(sut && sub);
    ASSERT_TRUE(waitUntil([&] { return sut->stats().labelImageSubscribers >= 1; }));
    const auto pixels = makeLabels(kLabelWidth, kLabelHeight, kLabelStride);
    const int64_t captureNs = realtimeNs();

    // Act
    ASSERT_TRUE(sut->publishLabelImage({captureNs, kSequence, kCaptureToPublishNs},
                                       {pixels.data(), kLabelWidth, kLabelHeight, kLabelStride}));
    ReceivedLabelImage got;
    ASSERT_TRUE(receive(*sub, WaitFor::kLabelImage, [&] { return sub->takeLabelImage(got); }));

    // Assert
    EXPECT_EQ(got.header.sequence, kSequence);
    EXPECT_EQ(got.header.stampRealtimeNs, captureNs);
    EXPECT_EQ(got.widthPx, static_cast<uint32_t>(kLabelWidth));
    EXPECT_EQ(got.heightPx, static_cast<uint32_t>(kLabelHeight));
    EXPECT_EQ(got.decimation, 1u);
    ASSERT_EQ(got.classId.size(), static_cast<size_t>(kLabelWidth * kLabelHeight));
    for (int v = 0; v < kLabelHeight; ++v) {
        for (int u = 0; u < kLabelWidth; ++u) {
            ASSERT_EQ(got.classId[static_cast<size_t>(v * kLabelWidth + u)],
                      pixels[static_cast<size_t>(v * kLabelStride + u)]);
        }
    }
}

TEST(DdsObjects, LabelImageIsOffByDefault) {
    // Arrange
    auto sut = make<Publisher>(publisherConfig(kDomainLabelsOff));
    ASSERT_TRUE(sut);
    const auto pixels = makeLabels(kLabelWidth, kLabelHeight, kLabelWidth);

    // Act
    const bool written = sut->publishLabelImage(
        {realtimeNs(), kSequence, 0}, {pixels.data(), kLabelWidth, kLabelHeight, kLabelWidth});

    // Assert
    EXPECT_FALSE(written);
    EXPECT_FALSE(sut->labelImageEnabled());
    EXPECT_EQ(sut->stats().labelImagesWritten, 0u);
}

TEST(DdsObjects, LabelImageLargerThanVgaIsDecimatedToFit) {
    // Arrange: a 1024 x 768 camera (Bumblebee2 C/D models)
    constexpr int kWidth = 1024;
    constexpr int kHeight = 768;
    constexpr uint32_t kExpectedDecimation = 2;
    DdsConfig config = publisherConfig(kDomainLabelsLarge);
    config.publishLabelImage = true;
    auto sut = make<Publisher>(config);
    auto sub = make<Subscriber>(subscriberConfig(kDomainLabelsLarge));
    ASSERT_TRUE(sut && sub);
    ASSERT_TRUE(waitUntil([&] { return sut->stats().labelImageSubscribers >= 1; }));
    const auto pixels = makeLabels(kWidth, kHeight, kWidth);

    // Act
    ASSERT_TRUE(sut->publishLabelImage({realtimeNs(), kSequence, 0},
                                       {pixels.data(), kWidth, kHeight, kWidth}));
    ReceivedLabelImage got;
    ASSERT_TRUE(receive(*sub, WaitFor::kLabelImage, [&] { return sub->takeLabelImage(got); }));

    // Assert: every other row and column
    EXPECT_EQ(got.decimation, kExpectedDecimation);
    EXPECT_EQ(got.widthPx, kWidth / kExpectedDecimation);
    EXPECT_EQ(got.heightPx, kHeight / kExpectedDecimation);
    const size_t u = 7;
    const size_t v = 5;
    EXPECT_EQ(got.classId[v * got.widthPx + u],
              pixels[v * kExpectedDecimation * kWidth + u * kExpectedDecimation]);
}

std::vector<nlohmann::json> readJsonLines(const std::filesystem::path& path) {
    std::vector<nlohmann::json> lines;
    std::ifstream in(path);
    for (std::string line; std::getline(in, line);) {
        // A line canopy-view is still writing does not parse yet: not counted.
        auto parsed = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
        if (!parsed.is_discarded()) {
            lines.push_back(std::move(parsed));
        }
    }
    return lines;
}

std::string labelName(int index) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.png", index);
    return name;
}

std::filesystem::path makeTempDir(const std::string& name) {
    const auto dir = std::filesystem::temp_directory_path() /
                     ("canopy_dds_" + name + "_" + std::to_string(getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

// A second process (canopy-view) receives every object topic and records
// every field of what it got.
TEST(DdsObjects, CanopyViewInAnotherProcessRecordsEveryObjectField) {
    // Arrange
    const auto dir = makeTempDir("objects_view");
    DdsConfig config = publisherConfig(kDomainView);
    config.publishLabelImage = true;
    auto pub = make<Publisher>(config);
    ASSERT_TRUE(pub);
    auto sut = Child::spawn({CANOPY_VIEW_PATH, "--domain", std::to_string(kDomainView),
                             "--max-maps", std::to_string(kViewFrames), "--duration-s", "20",
                             "--output", (dir / "view").string(), "--quiet"},
                            dir);
    ASSERT_TRUE(sut.has_value());
    ASSERT_TRUE(waitUntil(
        [&] {
            const PublisherStats s = pub->stats();
            return s.mapSubscribers >= 1 && s.obstacleSubscribers >= 1 && s.waterSubscribers >= 1 &&
                   s.labelImageSubscribers >= 1 && s.rosMarkerSubscribers >= 1;
        },
        kViewTimeoutNs));
    const auto grid = test::makeGrid(/*salt=*/3);
    const auto pixels = makeLabels(kLabelWidth, kLabelHeight, kLabelWidth);
    const ObstacleListInfo obstacles = makeObstacles(1.5f);
    const WaterBodiesInfo water = makeWater(4.5f);

    // Act: objects first, then the map that ends canopy-view's last frame
    for (int i = 0; i < kViewFrames; ++i) {
        const MapHeaderInfo info{realtimeNs(), kSequence + static_cast<uint64_t>(i),
                                 kCaptureToPublishNs};
        pub->publishObstacles(info, obstacles);
        pub->publishWaterBodies(info, water);
        pub->publishLabelImage(info, {pixels.data(), kLabelWidth, kLabelHeight, kLabelWidth});
        pub->publishMap(info, grid);
        // KEEP_LAST 1: the next frame only after canopy-view recorded this one
        // (a loaded machine may otherwise slow it down by more than a frame).
        const auto recorded = static_cast<size_t>(i + 1);
        ASSERT_TRUE(waitUntil(
            [&] {
                return readJsonLines(dir / "view" / "obstacles.jsonl").size() >= recorded &&
                       readJsonLines(dir / "view" / "water_bodies.jsonl").size() >= recorded &&
                       std::filesystem::exists(dir / "view" / "labels" / labelName(i));
            },
            kViewTimeoutNs))
            << sut->out() << sut->err();
    }
    const auto exit = sut->waitExit(kViewTimeoutNs);

    // Assert
    ASSERT_EQ(exit, std::optional<int>(0)) << sut->out() << sut->err();
    const auto obstacleLines = readJsonLines(dir / "view" / "obstacles.jsonl");
    const auto waterLines = readJsonLines(dir / "view" / "water_bodies.jsonl");
    ASSERT_EQ(obstacleLines.size(), static_cast<size_t>(kViewFrames)) << sut->out();
    ASSERT_EQ(waterLines.size(), static_cast<size_t>(kViewFrames));
    const nlohmann::json& o = obstacleLines.back();
    EXPECT_EQ(o["sensor_id"], kSensorId);
    EXPECT_EQ(o["sequence"], kSequence + kViewFrames - 1);
    EXPECT_EQ(o["capture_to_publish_us"], kCaptureToPublishNs / kNsPerUs);
    EXPECT_EQ(o["obstacles_dropped"], obstacles.obstaclesDropped);
    ASSERT_EQ(o["trunks"].size(), static_cast<size_t>(kTrunks));
    const TrunkInfo& t = obstacles.trunks[1];
    const nlohmann::json& tj = o["trunks"][1];
    EXPECT_FLOAT_EQ(tj["x_m"].get<float>(), t.xM);
    EXPECT_FLOAT_EQ(tj["y_m"].get<float>(), t.yM);
    EXPECT_FLOAT_EQ(tj["diameter_m"].get<float>(), t.diameterM);
    EXPECT_FLOAT_EQ(tj["range_m"].get<float>(), t.rangeM);
    EXPECT_FLOAT_EQ(tj["range_sigma_m"].get<float>(), t.rangeSigmaM);
    EXPECT_FLOAT_EQ(tj["bearing_deg"].get<float>(), t.bearingDeg);
    EXPECT_FLOAT_EQ(tj["tilt_deg"].get<float>(), t.tiltDeg);
    EXPECT_FLOAT_EQ(tj["confidence"].get<float>(), t.confidence);
    ASSERT_EQ(o["obstacles"].size(), static_cast<size_t>(kObstacles));
    const ObstacleInfo& ob = obstacles.obstacles[1];
    const nlohmann::json& oj = o["obstacles"][1];
    EXPECT_FLOAT_EQ(oj["x_m"].get<float>(), ob.xM);
    EXPECT_FLOAT_EQ(oj["y_m"].get<float>(), ob.yM);
    EXPECT_FLOAT_EQ(oj["min_x_m"].get<float>(), ob.minXM);
    EXPECT_FLOAT_EQ(oj["max_x_m"].get<float>(), ob.maxXM);
    EXPECT_FLOAT_EQ(oj["min_y_m"].get<float>(), ob.minYM);
    EXPECT_FLOAT_EQ(oj["max_y_m"].get<float>(), ob.maxYM);
    EXPECT_FLOAT_EQ(oj["max_height_m"].get<float>(), ob.maxHeightM);
    EXPECT_EQ(oj["cell_count"], ob.cellCount);
    const nlohmann::json& wj = waterLines.back()["bodies"][1];
    const WaterBodyInfo& w = water.bodies[1];
    EXPECT_FLOAT_EQ(wj["nearest_range_m"].get<float>(), w.nearestRangeM);
    EXPECT_FLOAT_EQ(wj["area_m2"].get<float>(), w.areaM2);
    EXPECT_FLOAT_EQ(wj["confidence"].get<float>(), w.confidence);
    ASSERT_EQ(wj["outline"].size(), static_cast<size_t>(kOutline));
    EXPECT_FLOAT_EQ(wj["outline"][4][0].get<float>(), w.outlineXM[4]);
    EXPECT_FLOAT_EQ(wj["outline"][4][1].get<float>(), w.outlineYM[4]);
    const cv::Mat labels = cv::imread((dir / "view" / "labels" / "000000.png").string());
    EXPECT_EQ(labels.cols, kLabelWidth);
    EXPECT_EQ(labels.rows, kLabelHeight);
    EXPECT_TRUE(std::filesystem::exists(dir / "view" / "maps" / "000000.png"));
    EXPECT_NE(sut->out().find("obstacles=3 water=3 labels=3 object_gaps=0 ros_markers=3"),
              std::string::npos)
        << sut->out();
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace canopy::dds
