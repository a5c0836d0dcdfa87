#include "canopy/service/systemd_notifier.h"

#include <systemd/sd-daemon.h>

#include <cstdlib>
#include <cstring>

#include "canopy/common/clock.h"
#include "canopy/common/log.h"

namespace canopy::service {

namespace {

// Progress checks (and pings) per WatchdogSec W. A check pings only if every
// frame-path thread beat since the previous check, so pings fall on a grid of
// I = W / kChecksPerWatchdog. A thread that goes G without a beat withholds
// the checks that saw none, and the pings around it are m * I apart with
// G - I < m * I <= ceil(G / I) * I (each check also runs a little late).
// - G <= W - I: the gap is at most W - I, a whole interval short of W: no
//   kill. A stall S makes G <= S + g, g being the longest a healthy thread
//   goes between beats (one frame's work, or an idle wait of at most I / 4,
//   engineConfigFrom): any stall shorter than W - I - g recovers.
// - G > W (any stall longer than W): m * I > W - I, so m >= kChecksPerWatchdog
//   and the gap is W plus the checks' lateness: systemd fires. The gap is a
//   whole interval past W once the stall is longer than W + I.
// With 2 checks (systemd's suggestion) a stall of just over W / 2 reached W.
constexpr int64_t kChecksPerWatchdog = 4;

}  // namespace

SystemdNotifier SystemdNotifier::fromEnvironment() {
    SystemdNotifier n;
    const char* socket = std::getenv("NOTIFY_SOCKET");
    n.connected_ = socket && *socket;
    uint64_t usec = 0;
    // 0 = unset so the variables stay visible to a restarted child (none here).
    if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0) {
        n.pingIntervalNs_ = static_cast<int64_t>(usec) * kNsPerUs / kChecksPerWatchdog;
    }
    return n;
}

void SystemdNotifier::send(const std::string& message) const {
    if (!connected_) return;
    const int rc = sd_notify(0, message.c_str());
    if (rc < 0) {
        logMessage(LogLevel::kWarning, "systemd",
                   "sd_notify(\"" + message + "\") failed: " + std::strerror(-rc));
    }
}

void SystemdNotifier::ready() const {
    send("READY=1");
}
void SystemdNotifier::reloading() const {
    // systemd >= 253 also wants MONOTONIC_USEC; 252 ignores it, harmless.
    send("RELOADING=1\nMONOTONIC_USEC=" + std::to_string(monotonicNs() / kNsPerUs));
}
void SystemdNotifier::stopping() const {
    send("STOPPING=1");
}
void SystemdNotifier::status(const std::string& line) const {
    send("STATUS=" + line);
}
void SystemdNotifier::watchdogPing() const {
    send("WATCHDOG=1");
}
void SystemdNotifier::watchdogTrigger() const {
    send("WATCHDOG=trigger");
}
void SystemdNotifier::extendTimeout(int64_t extraNs) const {
    send("EXTEND_TIMEOUT_USEC=" + std::to_string(extraNs / kNsPerUs));
}

}  // namespace canopy::service
