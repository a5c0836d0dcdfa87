// canopyd: blocks the daemon's signals, then becomes the daemon (execv of
// canopyd-daemon, same PID, same argv).
//
// Why a launcher: the daemon links OpenCV, GDAL (through imgcodecs), Cyclone
// DDS and ~160 shared libraries, and loading and initializing them takes
// 50-150 ms before any of its own code runs. A SIGTERM in that window (a
// `systemctl stop` right after start) would kill it without a drain or a
// report. This program is linked statically and uses only libc: it blocks
// the signals within a fraction of a millisecond of exec, and the mask survives execve, so the
// daemon's signalfd receives whatever arrived meanwhile.
#include <limits.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "canopy/service/daemon_signals.h"

#ifndef CANOPY_DAEMON_FROM_BINDIR
#define CANOPY_DAEMON_FROM_BINDIR "../libexec/canopy"
#endif

namespace {

constexpr const char* kDaemonName = "canopyd-daemon";

// Execs <folder>/<sub>/canopyd-daemon if it is there; returns only if not.
void execDaemonIn(const char* folder, const char* sub, char** argv) {
    char daemon[PATH_MAX];
    const int n = std::snprintf(daemon, sizeof(daemon), "%s%s%s/%s", folder, *sub ? "/" : "", sub,
                                kDaemonName);
    if (n <= 0 || static_cast<size_t>(n) >= sizeof(daemon) || access(daemon, X_OK) != 0) return;
    execv(daemon, argv);
    std::fprintf(stderr, "<3>canopyd: cannot start %s: %s\n", daemon, std::strerror(errno));
    _exit(1);
}

}  // namespace

int main(int /*argc*/, char** argv) {
    canopy::service::blockDaemonSignals();
    // The folder this executable lives in.
    char folder[PATH_MAX] = "";
    const ssize_t n = readlink("/proc/self/exe", folder, sizeof(folder) - 1);
    if (n > 0) {
        folder[n] = '\0';
        if (char* slash = std::strrchr(folder, '/')) *slash = '\0';
    }
    // Beside the launcher in a build tree, under libexec when installed.
    execDaemonIn(folder, "", argv);
    execDaemonIn(folder, CANOPY_DAEMON_FROM_BINDIR, argv);
    std::fprintf(stderr, "<3>canopyd: %s not found beside %s or in %s/%s\n", kDaemonName, folder,
                 folder, CANOPY_DAEMON_FROM_BINDIR);
    return 1;
}
