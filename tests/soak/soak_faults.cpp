// canopy-soak's fault plan (soak_faults.h).
#include "soak_faults.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace canopy::soak {
namespace {

struct KindInfo {
    FaultKind kind;
    const char* name;
    double durationS;  // default injection length (0: instantaneous)
    double boundS;     // recovery bound after the injection ends (watchdog added for stalls)
};

// Bounds: the camera recovers within lost_after_ms (1 s) + back-off; a
// restart costs RestartSec (1 s) + start-up (1 s idle, up to 5 s on a
// loaded 2-core box) + the first map; stalls add the watchdog period, the
// corrupt config a failed start.
constexpr std::array<KindInfo, kFaultKindCount> kKinds = {{
    {FaultKind::kBusReset, "bus-reset", 0.0, 3.0},
    {FaultKind::kUnplug, "unplug", 3.0, 3.0},
    {FaultKind::kTimeout, "timeout", 2.0, 3.0},
    {FaultKind::kCorrupt, "corrupt", 0.0, 3.0},
    {FaultKind::kSighupBad, "sighup-bad", 0.0, 2.0},
    {FaultKind::kSighupGood, "sighup-good", 0.0, 2.0},
    {FaultKind::kCpuHog, "cpu-hog", 8.0, 3.0},
    {FaultKind::kMemory, "memory", 8.0, 3.0},
    {FaultKind::kSubscriberStall, "subscriber-stall", 8.0, 3.0},
    {FaultKind::kSubscriberVanish, "subscriber-vanish", 0.0, 3.0},
    {FaultKind::kPerceptionStall, "perception-stall", 0.0, 12.0},
    {FaultKind::kSigterm, "sigterm", 0.0, 10.0},
    {FaultKind::kCorruptConfig, "corrupt-config", 0.0, 15.0},
}};

const KindInfo& info(FaultKind kind) {
    return kKinds[static_cast<size_t>(kind)];
}

// Default schedule layout (s): quiet warm-up first, quiet tail last.
constexpr double kWarmUpS = 8.0;
constexpr double kTailS = 12.0;
constexpr double kMinSlotS = 9.0;  // the longest fault (8 s) + a little

}  // namespace

const char* toString(FaultKind kind) {
    return info(kind).name;
}

std::optional<FaultKind> faultKindFromString(const std::string& name) {
    for (const auto& k : kKinds) {
        if (name == k.name) return k.kind;
    }
    return std::nullopt;
}

double defaultDurationS(FaultKind kind) {
    return info(kind).durationS;
}

double recoveryBoundS(FaultKind kind, double watchdogS) {
    return info(kind).boundS + (kind == FaultKind::kPerceptionStall ? watchdogS : 0.0);
}

bool isRideThrough(FaultKind kind) {
    return kind == FaultKind::kCpuHog || kind == FaultKind::kMemory ||
           kind == FaultKind::kSubscriberStall || kind == FaultKind::kSubscriberVanish;
}

bool expectsRestart(FaultKind kind) {
    return kind == FaultKind::kPerceptionStall || kind == FaultKind::kSigterm ||
           kind == FaultKind::kCorruptConfig;
}

bool isCameraFault(FaultKind kind) {
    return kind == FaultKind::kBusReset || kind == FaultKind::kUnplug ||
           kind == FaultKind::kTimeout || kind == FaultKind::kCorrupt;
}

Result<std::vector<FaultPlan>> parseSchedule(const std::string& text) {
    std::vector<FaultPlan> out;
    std::stringstream items(text);
    for (std::string item; std::getline(items, item, ',');) {
        if (item.empty()) continue;
        const size_t at = item.find('@');
        if (at == std::string::npos) return Error{"fault '" + item + "': expected KIND[:S]@T"};
        std::string kindText = item.substr(0, at);
        FaultPlan plan;
        const size_t colon = kindText.find(':');
        char* end = nullptr;
        if (colon != std::string::npos) {
            const std::string d = kindText.substr(colon + 1);
            plan.durationS = std::strtod(d.c_str(), &end);
            if (d.empty() || *end != '\0' || plan.durationS < 0)
                return Error{"fault '" + item + "': duration '" + d + "' is not seconds >= 0"};
            kindText.resize(colon);
        }
        const auto kind = faultKindFromString(kindText);
        if (!kind) return Error{"fault '" + item + "': unknown kind '" + kindText + "'"};
        plan.kind = *kind;
        if (colon == std::string::npos) plan.durationS = defaultDurationS(*kind);
        const std::string t = item.substr(at + 1);
        plan.atS = std::strtod(t.c_str(), &end);
        if (t.empty() || *end != '\0' || plan.atS < 0)
            return Error{"fault '" + item + "': time '" + t + "' is not seconds >= 0"};
        out.push_back(plan);
    }
    std::stable_sort(out.begin(), out.end(),
                     [](const FaultPlan& a, const FaultPlan& b) { return a.atS < b.atS; });
    return out;
}

std::vector<FaultPlan> defaultSchedule(double durationS, double cycleS) {
    std::vector<FaultPlan> out;
    const double usableS = durationS - kWarmUpS - kTailS;
    const double oneCycleS = cycleS > 0 ? std::min(cycleS, usableS) : usableS;
    const double slotS = std::max(kMinSlotS, oneCycleS / kFaultKindCount);
    for (double cycleStartS = kWarmUpS; cycleStartS + slotS <= durationS - kTailS;
         cycleStartS += std::max(oneCycleS, slotS * kFaultKindCount)) {
        for (int k = 0; k < kFaultKindCount; ++k) {
            const double atS = cycleStartS + slotS * k;
            if (atS + slotS > durationS - kTailS + slotS / 2) break;
            const auto kind = static_cast<FaultKind>(k);
            out.push_back({kind, atS, defaultDurationS(kind)});
        }
        if (cycleS <= 0) break;
    }
    return out;
}

std::string toString(const std::vector<FaultPlan>& schedule) {
    std::string out;
    for (const auto& f : schedule) {
        if (!out.empty()) out += ',';
        char timing[64];
        std::snprintf(timing, sizeof(timing), ":%g@%g", f.durationS, f.atS);
        out += std::string(toString(f.kind)) + timing;
    }
    return out;
}

bool FaultOutcome::passed() const {
    return skipped || (startS >= 0 && detectedS >= 0 && recoveredS >= 0 && disturbed.empty() &&
                       recoveryS() <= boundS + 1e-9);
}

double FaultOutcome::windowEndS() const {
    if (recoveredS >= 0) return recoveredS;
    return (endS >= 0 ? endS : startS) + boundS;
}

}  // namespace canopy::soak
