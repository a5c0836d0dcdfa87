// canopy-soak's planner side (soak_recorder.h).
#include "soak_recorder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "canopy/common/source_state.h"

namespace canopy::soak {
namespace {

constexpr int64_t kWaitNs = 50'000'000;
constexpr double kNsPerMs = 1e6;

// The object topics are recorded by canopy-view, not evaluated here, but
// must still be taken: an untaken sample keeps the waitset triggered, and
// the loop would spin a whole core beside canopyd.
struct Discarded {
    dds::ReceivedObstacles obstacles;
    dds::ReceivedWaterBodies water;
    dds::ReceivedLabelImage labels;
    dds::ReceivedRosGrid rosGrid;
    dds::ReceivedRosMarkers rosMarkers;
};

void discardObjects(dds::Subscriber& sub, Discarded& objects) {
    while (sub.takeObstacles(objects.obstacles)) {
    }
    while (sub.takeWaterBodies(objects.water)) {
    }
    while (sub.takeLabelImage(objects.labels)) {
    }
    while (sub.takeRosGrid(objects.rosGrid)) {
    }
    while (sub.takeRosMarkers(objects.rosMarkers)) {
    }
}

}  // namespace

Recorder::Recorder(std::unique_ptr<dds::Subscriber> sub, const SoakClock& clock)
    : sub_(std::move(sub)), clock_(clock) {
    thread_ = std::thread([this] { loop(); });
}

Recorder::~Recorder() {
    stop_ = true;
    thread_.join();
}

Recorder::Batch Recorder::drain() {
    std::lock_guard<std::mutex> lock(mutex_);
    Batch out = std::move(pending_);
    pending_ = Batch{};
    return out;
}

void Recorder::loop() {
    dds::ReceivedMap map;
    dds::ReceivedHealth health;
    dds::ReceivedDeadlineMiss miss;
    auto objects = std::make_unique<Discarded>();
    while (!stop_) {
        sub_->waitForData(kWaitNs);
        discardObjects(*sub_, *objects);
        Batch got;
        while (sub_->takeMap(map)) {
            got.maps.push_back({clock_.nowS(), 0, map.header.sequence,
                                static_cast<double>(map.header.captureToPublishNs) / kNsPerMs});
        }
        while (sub_->takeHealth(health)) {
            const auto& h = health.health;
            got.health.push_back({clock_.nowS(), static_cast<double>(h.fps), h.framesPublished,
                                  h.sourceFaults, h.deadlineMisses, canopy::toString(h.sourceState),
                                  h.stalledStage.data()});
        }
        while (sub_->takeDeadlineMiss(miss)) {
            got.misses.push_back({clock_.realtimeToSoakS(miss.header.stampRealtimeNs),
                                  static_cast<double>(miss.latenessNs) / kNsPerMs});
            got.missStages.push_back(miss.stage);
        }
        std::lock_guard<std::mutex> lock(mutex_);
        for (auto& m : got.maps) pending_.maps.push_back(m);
        for (auto& h : got.health) pending_.health.push_back(std::move(h));
        for (auto& m : got.misses) pending_.misses.push_back(m);
        for (auto& s : got.missStages) pending_.missStages.push_back(std::move(s));
    }
}

void PlannerSide::drain(int run, const std::function<void(const HealthSeen&)>& onHealth) {
    Recorder::Batch b = recorder_->drain();
    for (auto& m : b.maps) {
        m.run = run;
        rec_.maps.push_back(m);
        lastSeq_ = m.sequence;
        log_.write(Json{{"type", "map"},
                        {"t", round3(m.tS)},
                        {"run", m.run},
                        {"seq", m.sequence},
                        {"lat_ms", round3(m.latencyMs)}});
    }
    for (auto& h : b.health) {
        lastHealth_ = h;
        log_.write(Json{{"type", "health"},
                        {"t", round3(h.tS)},
                        {"run", run},
                        {"fps", round3(h.fps)},
                        {"published", h.published},
                        {"faults", h.faults},
                        {"misses", h.misses},
                        {"source", h.source},
                        {"stalled", h.stalled}});
        onHealth(h);
    }
    for (size_t i = 0; i < b.misses.size(); ++i) {
        rec_.misses.push_back(b.misses[i]);
        log_.write(Json{{"type", "miss"},
                        {"t", round3(b.misses[i].tS)},
                        {"late_ms", round3(b.misses[i].lateMs)},
                        {"stage", b.missStages[i]}});
    }
}

void ProbeRecorder::drain() {
    if (!probe_) return;
    for (const auto& p : probe_->drain()) {
        rec_.platform.push_back(p);
        auto it = std::find_if(seconds_.begin(), seconds_.end(),
                               [&p](const auto& e) { return e.first == p.cpu; });
        if (it == seconds_.end()) it = seconds_.insert(seconds_.end(), {p.cpu, Second{}});
        Second& b = it->second;
        const auto second = static_cast<int64_t>(std::floor(p.tS));
        if (b.second != second) {
            if (b.runs > 0)
                log_.write(Json{{"type", "platform"},
                                {"t", b.second},
                                {"cpu", p.cpu},
                                {"runs", b.runs},
                                {"mean_x", round3(b.sum / b.runs)},
                                {"max_x", round3(b.max)}});
            b = Second{second, 0, 0.0, 0.0};
        }
        ++b.runs;
        b.sum += p.slowdown;
        b.max = std::max(b.max, p.slowdown);
    }
}

void ProbeRecorder::finish() {
    drain();
    if (!probe_) return;
    rec_.platformRealtime = probe_->realtime();
    std::string base;
    for (double ms : probe_->baseMs()) base += (base.empty() ? "" : ", ") + std::to_string(ms);
    probe_.reset();
    const std::string summary = platformSummary(rec_);
    log_.write(Json{{"type", "platform_summary"},
                    {"realtime", rec_.platformRealtime},
                    {"base_ms", base},
                    {"text", summary}});
    std::printf("  %s (fastest run per CPU: %s ms)\n", summary.c_str(), base.c_str());
}

}  // namespace canopy::soak
