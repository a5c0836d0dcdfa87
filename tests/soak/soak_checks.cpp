// canopy-soak's checks (soak_checks.h).
#include "soak_checks.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace canopy::soak {
namespace {
bool inside(double tS, double fromS, double toS) {
    return tS >= fromS && tS <= toS;
}

bool inAnyWindow(const SoakRecords& r, double fromS, double toS, double graceS) {
    for (const auto& f : r.faults) {
        if (f.skipped || f.startS < 0) continue;
        if (toS >= f.windowStartS() && fromS <= f.windowEndS() + graceS) return true;
    }
    return false;
}

[[gnu::format(printf, 1, 2)]] std::string fmt(const char* format, ...) {
    char text[256];
    va_list args;
    va_start(args, format);
    std::vsnprintf(text, sizeof(text), format, args);
    va_end(args);
    return text;
}

// A dropped frame means the pipeline was held about a period beyond its
// usual time; perception takes under half a period, so the platform must
// have taken at least this share of a period for a drop to be its doing.
constexpr double kDropLostPeriodFraction = 0.5;
constexpr double kSlowRun = 2.0;  // the summary counts probe runs this slow or slower

}  // namespace

double platformLostMs(const SoakRecords& r, double fromS, double toS) {
    if (!r.platformRealtime || toS <= fromS) return 0.0;
    struct PerCpu {
        int cpu;
        double sum;
        int runs;
    };
    std::vector<PerCpu> cpus;
    for (const auto& s : r.platform) {
        if (s.tS < fromS - kProbePeriodS || s.tS > toS + kProbePeriodS) continue;
        auto it = std::find_if(cpus.begin(), cpus.end(),
                               [&s](const PerCpu& c) { return c.cpu == s.cpu; });
        if (it == cpus.end()) it = cpus.insert(cpus.end(), PerCpu{s.cpu, 0.0, 0});
        it->sum += s.slowdown;
        ++it->runs;
    }
    if (cpus.empty()) return 0.0;
    constexpr double kMsPerS = 1e3;
    double lost = 0.0;
    for (const auto& c : cpus) {
        const double mean = std::max(1.0, c.sum / c.runs);
        lost += (toS - fromS) * kMsPerS * (1.0 - 1.0 / mean);
    }
    return lost / static_cast<double>(cpus.size());
}

std::string platformSummary(const SoakRecords& r) {
    if (r.platform.empty()) return "platform probe: no runs";
    std::vector<double> x;
    x.reserve(r.platform.size());
    int slow = 0;
    for (const auto& s : r.platform) {
        x.push_back(s.slowdown);
        slow += s.slowdown >= kSlowRun ? 1 : 0;
    }
    std::sort(x.begin(), x.end());
    auto at = [&x](double q) {
        return x[std::min(x.size() - 1, static_cast<size_t>(q * static_cast<double>(x.size())))];
    };
    return fmt(
        "platform probe (%s, one run per CPU every %.0f ms): %zu runs, slowdown p50 %.2fx, p99 "
        "%.2fx, "
        "max %.1fx; %.1f %% of runs at %.0fx or slower",
        r.platformRealtime ? "SCHED_FIFO 99" : "normal priority: excuses nothing",
        kProbePeriodS * 1e3, x.size(), at(0.5), at(0.99), x.back(),
        100.0 * slow / static_cast<double>(x.size()), kSlowRun);
}

CheckResult checkMapsInOrder(const SoakRecords& r, const CheckLimits& limits) {
    CheckResult c{"maps_in_order_gaps_only_in_faults", true, ""};
    int outOfOrder = 0, gapsOutside = 0, seqGapsOutside = 0, gapsInside = 0, gapsPlatform = 0;
    std::string first;
    for (size_t i = 1; i < r.maps.size(); ++i) {
        const auto& a = r.maps[i - 1];
        const auto& b = r.maps[i];
        const bool restarted = b.run != a.run;
        if (!restarted && b.sequence <= a.sequence) {
            ++outOfOrder;
            if (first.empty()) first = fmt("sequence went back at %.2f s", b.tS);
            continue;
        }
        const bool timeGap = b.tS - a.tS > limits.gapS;
        const bool seqGap = !restarted && b.sequence > a.sequence + 1;
        if (!timeGap && !seqGap && !restarted) continue;
        if (inAnyWindow(r, a.tS, b.tS, 0.0)) {
            ++gapsInside;
            continue;
        }
        // A frame or two dropped (not a time gap, not a restart) while the
        // platform held the CPUs: the missing frames' lives were
        // [a - deadline, b]; the platform must have taken half a period per
        // missing frame.
        const double missing = static_cast<double>(b.sequence - a.sequence - 1);
        if (seqGap && !timeGap && !restarted &&
            platformLostMs(r, a.tS - limits.deadlineMs / 1e3, b.tS) >=
                kDropLostPeriodFraction * limits.framePeriodMs * missing) {
            ++gapsPlatform;
            continue;
        }
        if (timeGap || restarted) ++gapsOutside;
        if (seqGap) ++seqGapsOutside;
        if (first.empty())
            first = fmt("gap %.2f s .. %.2f s (%.0f frames missing) outside any fault", a.tS, b.tS,
                        static_cast<double>(b.sequence - a.sequence - 1));
    }
    if (r.maps.empty()) first = "no maps received";
    const double allowed = limits.tolerancePct / 100.0 * static_cast<double>(r.maps.size());
    c.passed = !r.maps.empty() && outOfOrder == 0 && gapsOutside == 0 &&
               static_cast<double>(seqGapsOutside) <= allowed;
    c.detail = std::to_string(r.maps.size()) + " maps, " + std::to_string(outOfOrder) +
               " out of order, " + std::to_string(gapsOutside) + " gaps > " +
               fmt("%.2f s", limits.gapS) + " and " + std::to_string(seqGapsOutside) +
               " sequence gaps outside fault windows, " + std::to_string(gapsInside) +
               " gaps inside, " + std::to_string(gapsPlatform) +
               " while the platform held the CPUs" + fmt(" (tolerated outside: %.0f)", allowed) +
               (first.empty() ? "" : "; first: " + first);
    return c;
}

CheckResult checkFaultsRecovered(const SoakRecords& r) {
    CheckResult c{"faults_detected_and_recovered", true, ""};
    int ok = 0, failed = 0, skipped = 0;
    for (const auto& f : r.faults) {
        if (f.skipped) {
            ++skipped;
        } else if (f.passed()) {
            ++ok;
        } else {
            ++failed;
            if (c.detail.empty() || failed <= 3)
                c.detail += std::string(toString(f.plan.kind)) + fmt("@%.1f", f.plan.atS) + " (" +
                            (f.startS < 0           ? "never injected"
                             : f.detectedS < 0      ? "not detected"
                             : !f.disturbed.empty() ? f.disturbed.c_str()
                             : f.recoveredS < 0     ? "not recovered"
                                                    : "recovered too late") +
                            ") ";
        }
    }
    c.passed = failed == 0 && ok > 0;
    c.detail = std::to_string(ok) + " recovered within bound, " + std::to_string(failed) +
               " failed, " + std::to_string(skipped) + " skipped" +
               (c.detail.empty() ? "" : ": " + c.detail);
    return c;
}

CheckResult checkWatchdog(const SoakRecords& r) {
    CheckResult c{"watchdog_only_when_expected", true, ""};
    int expected = 0, firedInStall = 0, unexpected = 0;
    for (const auto& f : r.faults) {
        if (f.plan.kind == FaultKind::kPerceptionStall && !f.skipped && f.startS >= 0) ++expected;
    }
    for (const auto& k : r.kills) {
        if (!k.watchdog) continue;
        bool inStall = false;
        for (const auto& f : r.faults) {
            if (f.plan.kind == FaultKind::kPerceptionStall && f.startS >= 0 &&
                inside(k.tS, f.windowStartS(), f.windowEndS()))
                inStall = true;
        }
        inStall ? ++firedInStall : ++unexpected;
    }
    c.passed = unexpected == 0 && firedInStall == expected;
    c.detail = std::to_string(firedInStall) + " watchdog kills during " + std::to_string(expected) +
               " perception stalls, " + std::to_string(unexpected) + " elsewhere";
    return c;
}

CheckResult checkRssFdFlat(const SoakRecords& r, const CheckLimits& limits) {
    CheckResult c{"rss_and_fds_flat", true, ""};
    const ProcRecord* first = nullptr;
    const ProcRecord* last = nullptr;
    int compared = 0;
    bool ok = true;
    std::string worst;
    // Per run (a restart starts from zero): first settled sample vs last.
    for (size_t i = 0; i < r.procs.size(); ++i) {
        const auto& p = r.procs[i];
        if (p.runAgeS < limits.procWarmUpS || inAnyWindow(r, p.tS, p.tS, limits.graceS)) continue;
        if (!first || first->run != p.run) {
            if (first && last && last->run == first->run && last != first) {
                ++compared;
                const double allowKb =
                    std::max(limits.rssGrowthKb, limits.rssGrowthFraction * first->rssKb);
                if (last->rssKb - first->rssKb > allowKb ||
                    last->fds - first->fds > limits.fdGrowth) {
                    ok = false;
                    worst =
                        fmt("run at %.0f s: RSS %.0f -> %.0f kB", first->tS,
                            static_cast<double>(first->rssKb), static_cast<double>(last->rssKb));
                }
            }
            first = &p;
        }
        last = &p;
    }
    if (first && last && last != first) {
        ++compared;
        const double allowKb =
            std::max(limits.rssGrowthKb, limits.rssGrowthFraction * first->rssKb);
        if (last->rssKb - first->rssKb > allowKb || last->fds - first->fds > limits.fdGrowth) {
            ok = false;
            worst = fmt("last run: RSS %.0f -> %.0f kB", static_cast<double>(first->rssKb),
                        static_cast<double>(last->rssKb)) +
                    ", fds " + std::to_string(first->fds) + " -> " + std::to_string(last->fds);
        }
    }
    c.passed = ok && compared > 0;
    c.detail = std::to_string(compared) + " runs compared (samples " +
               fmt("%.0f s after READY, outside fault windows; allowed RSS growth max(%.0f kB, ",
                   limits.procWarmUpS, limits.rssGrowthKb) +
               fmt("%.0f %%), fds +%.0f)", limits.rssGrowthFraction * 100,
                   static_cast<double>(limits.fdGrowth)) +
               (compared == 0 ? "; no settled samples to compare" : "") +
               (worst.empty() ? "" : "; " + worst);
    return c;
}

CheckResult checkMisses(const SoakRecords& r, const CheckLimits& limits) {
    CheckResult c{"no_deadline_misses_outside_faults", true, ""};
    int inside = 0, outside = 0, platform = 0;
    double worstPlatformLateMs = 0.0;
    std::string first;
    for (const auto& m : r.misses) {
        bool excused = inAnyWindow(r, m.tS, m.tS, limits.graceS);
        for (double ready : r.readyS) {
            if (m.tS >= ready - limits.startGraceS && m.tS <= ready + limits.startGraceS)
                excused = true;
        }
        if (excused) {
            ++inside;
            continue;
        }
        // The frame lived from capture (tS) to deadline + lateness later:
        // had the platform not taken at least the lateness from us in that
        // time, it would have been in time.
        const double lostMs = platformLostMs(r, m.tS, m.tS + (limits.deadlineMs + m.lateMs) / 1e3);
        if (lostMs >= m.lateMs) {
            ++platform;
            worstPlatformLateMs = std::max(worstPlatformLateMs, m.lateMs);
            continue;
        }
        ++outside;
        if (first.empty())
            first = fmt("first at %.2f s (+%.1f ms, the platform took %.1f ms)", m.tS, m.lateMs,
                        lostMs);
    }
    const double allowed = limits.tolerancePct / 100.0 * static_cast<double>(r.maps.size());
    c.passed = static_cast<double>(outside) <= allowed;
    c.detail = std::to_string(outside) + " misses outside fault windows" +
               fmt(" (tolerated: %.0f), ", allowed) + std::to_string(inside) + " inside (grace " +
               fmt("%.1f s after a fault, ", limits.graceS) +
               fmt("%.1f s around each start), ", limits.startGraceS) + std::to_string(platform) +
               fmt(" while the platform took at least the lateness from us (the worst +%.1f ms)",
                   worstPlatformLateMs) +
               (first.empty() ? "" : "; " + first);
    return c;
}

CheckResult checkNoUnexpectedExit(const SoakRecords& r) {
    CheckResult c{"no_unexpected_exit", r.unexpectedExits == 0, ""};
    c.detail = std::to_string(r.unexpectedExits) + " exits or kills not caused by a fault" +
               (r.unexpectedExitDetail.empty() ? "" : ": " + r.unexpectedExitDetail);
    return c;
}

std::vector<CheckResult> runChecks(const SoakRecords& r, const CheckLimits& limits) {
    return {checkMapsInOrder(r, limits), checkFaultsRecovered(r), checkWatchdog(r),
            checkRssFdFlat(r, limits),   checkMisses(r, limits),  checkNoUnexpectedExit(r)};
}

}  // namespace canopy::soak
