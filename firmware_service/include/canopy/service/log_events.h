// The daemon's journal events: one MESSAGE_ID per kind, with the catalog
// text that `journalctl -x` shows beside it. This table is the only place
// the ids live: `canopyd --print-journal-catalog` writes the systemd catalog
// file from it at build time (installed to /usr/lib/systemd/catalog/), so
// `journalctl MESSAGE_ID=<id>` finds every event of a kind, e.g. every
// camera loss. Start-up / supervisor thread only.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "canopy/common/log.h"

namespace canopy::service {

enum class LogEvent {
    kStartupFailed,
    kReady,
    kStopping,
    kCameraLost,
    kCameraRecovered,
    kSourceFatal,
    kStageStalled,
    kProgressResumed,
    kReloadApplied,
    kReloadRejected,
    kReportWritten,
    kReportFailed,
    kSignalIgnored,
    kCount
};

struct LogEventInfo {
    const char* name;       // the fault or event name, also the FAULT= field where one applies
    const char* messageId;  // 128-bit id, 32 hex digits (systemd-id128 new)
    const char* subject;    // catalog Subject:
    const char* body;       // catalog text: what happened and what to do
};

inline constexpr std::array<LogEventInfo, static_cast<size_t>(LogEvent::kCount)> kLogEvents = {{
    {"startup_failed", "04e70b0c81bc45dea2149a698ef32b0d", "canopyd could not start",
     "canopyd refused its configuration or could not open a source, the state\n"
     "directory or DDS. The message names the file, key or device. systemd\n"
     "restarts the unit (Restart=on-failure) up to its start limit; check the\n"
     "config with `canopyd --check-config /etc/canopy/canopyd.toml`."},
    {"ready", "c08e6c071920459e896411590e23a6c0", "canopyd is ready",
     "Source, perception and DDS writers are up and maps are being published.\n"
     "The watchdog is armed from here."},
    {"stopping", "acccb4ee596f44c595de529fcbe5805d", "canopyd is draining and stopping",
     "A stop was requested (SIGTERM/SIGINT, run_duration_s or the end of a\n"
     "replay). Queued frames are drained and a deadline report is written."},
    {"camera_lost", "b52058f1988441409d5d110591d3ac90", "Camera lost",
     "No frames arrived from the camera within source.camera.lost_after_ms, or\n"
     "no camera was on the bus at start. The driver re-enumerates the bus with\n"
     "back-off; the map is not published meanwhile. Check the FireWire cable,\n"
     "power and `source.camera.guid`."},
    {"camera_recovered", "4035a0c0cb2048dfb01aea6700ce9652", "Camera recovered",
     "The camera delivers frames again after a loss; the message gives the\n"
     "time from lost to running."},
    {"camera_recovery_timeout", "15287e4f6a364e078f9c3aea620c1183",
     "Camera recovery timed out: canopyd exits",
     "The camera stayed lost longer than source.camera.recovery_timeout_ms.\n"
     "canopyd exits non-zero so that systemd restarts it afresh."},
    {"stall", "5058f6b736c5410585c05b08665edab6", "A frame-path stage made no progress",
     "A capture, perception or publish thread made no progress for one\n"
     "watchdog check interval (a quarter of WatchdogSec=), so the watchdog ping\n"
     "is withheld. If the stall lasts longer than WatchdogSec=, systemd kills\n"
     "and restarts canopyd. STAGE= names the thread."},
    {"progress_resumed", "1aca18bf494b464ca39e83eceedea540", "Frame-path progress resumed",
     "The stalled stage made progress again before the watchdog fired."},
    {"reload_applied", "4203af01b1c34d1fbf5e0e6360d14002", "Configuration reloaded",
     "SIGHUP (systemctl reload) applied the new configuration."},
    {"reload_rejected", "72e8f9f193a4474d8272a0b251b33716", "Configuration reload rejected",
     "The reloaded file was invalid or changed keys that need a restart; the\n"
     "running configuration is kept. The message names the keys. The result\n"
     "stays in the unit's Status= until the next reload."},
    {"report_written", "5cbb69675c7f407fac9b1e8b3f8b70d4", "Deadline-miss report written",
     "A deadline report (docs/deadline-report.md) was written atomically to the\n"
     "state directory; deadline-report-latest.json now holds it."},
    {"report_write", "64fad7f848e84788b2e2e5c250237eb0", "Deadline-miss report not written",
     "Writing the deadline report failed (the message gives the file and the\n"
     "errno, e.g. a full disk). deadline-report-latest.json keeps the previous\n"
     "complete report; no partial file is left. Free space in the state\n"
     "directory; the failure count shows in the unit's Status=."},
    {"signal_ignored", "02a12a307bbd44c2a5ece97185c08797", "Unused signal ignored",
     "canopyd received a signal it has no use for (for example SIGUSR2) and\n"
     "ignored it instead of dying without a drain."},
}};

inline const LogEventInfo& logEventInfo(LogEvent event) {
    return kLogEvents[static_cast<size_t>(event)];
}

// Logs `message` as an event of this kind: MESSAGE_ID from the table, the
// stage concerned, and FAULT= for the kinds that are faults.
inline void logEvent(LogEvent event, LogLevel level, const char* category,
                     const std::string& message, const char* stage = nullptr,
                     bool isFault = false) {
    const LogEventInfo& info = logEventInfo(event);
    logMessage(level, category, message, {info.messageId, stage, isFault ? info.name : nullptr});
}

// The systemd catalog file (catalog(7) format) for every event above.
std::string journalCatalog();

// Sends log lines to journald's native protocol, with SENSOR_ID, STAGE,
// FAULT, MESSAGE_ID and CANOPY_CATEGORY fields, when stderr is connected to
// the journal (systemd sets JOURNAL_STREAM to stderr's device:inode); else
// keeps the stderr sink. A line journald refuses goes to stderr instead.
void useJournalWhenConnected(uint32_t sensorId);

// The fields one line is sent with (KEY=value), for tests.
std::vector<std::string> journalFields(LogLevel level, const char* category, const char* message,
                                       const LogFields& fields, uint32_t sensorId);

}  // namespace canopy::service
