// The daemon's one wrapper of libsystemd's sd_notify protocol.
//
// Without NOTIFY_SOCKET (run by hand) every call is a cheap no-op. Threading:
// supervisor thread only (sd_notify does a sendmsg; never call it from a
// real-time thread).
#pragma once

#include <cstdint>
#include <string>

namespace canopy::service {

class SystemdNotifier {
  public:
    // Reads NOTIFY_SOCKET and WATCHDOG_USEC/WATCHDOG_PID from the environment.
    static SystemdNotifier fromEnvironment();

    bool connected() const { return connected_; }
    // A quarter of WATCHDOG_USEC (the progress-check and ping interval; see
    // kChecksPerWatchdog for the guarantee it gives); 0 when no watchdog is set.
    int64_t watchdogPingIntervalNs() const { return pingIntervalNs_; }

    void ready() const;
    void reloading() const;
    void stopping() const;
    void status(const std::string& line) const;
    void watchdogPing() const;
    // Self-detected fatal fault: ask systemd to act as if the watchdog fired.
    void watchdogTrigger() const;
    void extendTimeout(int64_t extraNs) const;

  private:
    void send(const std::string& message) const;

    bool connected_ = false;
    int64_t pingIntervalNs_ = 0;
};

}  // namespace canopy::service
