// canopyd-daemon: the Canopy terrain perception daemon (entry point),
// started through the canopyd launcher (canopyd_launcher.cpp).
//   canopyd --config FILE [--state-dir DIR] [--count-allocations] [--allow-test-keys]
//   canopyd --check-config FILE [--state-dir DIR] [--allow-test-keys]
#include <cstdio>
#include <cstring>
#include <string>

#include "canopy/service/daemon_signals.h"
#include "canopy/service/log_events.h"
#include "canopy/service/supervisor.h"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitUsage = 2;

void usage(FILE* out) {
    std::fputs(
        "usage: canopyd --config FILE [--state-dir DIR] [--count-allocations] [--allow-test-keys]\n"
        "       canopyd --check-config FILE [--state-dir DIR] [--allow-test-keys]\n"
        "  --config FILE        run the daemon with this TOML config (docs/config.md)\n"
        "  --check-config FILE  run every start-up check but opening the camera and DDS,\n"
        "                       then exit (0: the daemon would start, 1: it would not)\n"
        "  --state-dir DIR      where deadline reports go (default: service.state_dir,\n"
        "                       then $STATE_DIRECTORY, then /var/lib/canopy)\n"
        "  --count-allocations  count heap allocations per thread (needs\n"
        "                       LD_PRELOAD=libosrf_memory_tools_interpose.so)\n"
        "  --allow-test-keys    accept the [test] fault-injection table (tests, soak)\n"
        "  --print-journal-catalog  print the systemd journal catalog of canopyd's events\n"
        "Signals: SIGTERM/SIGINT drain and stop, SIGHUP reloads the config,\n"
        "SIGUSR1 writes a deadline-miss report; SIGUSR2 and other unused signals\n"
        "are logged and ignored.\n",
        out);
}

}  // namespace

int main(int argc, char** argv) {
    // The launcher (canopyd) blocked them before this binary was loaded;
    // again here for a daemon started directly.
    canopy::service::blockDaemonSignals();
    canopy::service::DaemonOptions options;
    bool checkOnly = false;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        const bool hasValue = i + 1 < argc;
        if (arg == "--help" || arg == "-h") {
            usage(stdout);
            return kExitOk;
        } else if ((arg == "--check-config" || arg == "--config") && hasValue) {
            checkOnly = arg == "--check-config";
            options.configFile = argv[++i];
        } else if (arg == "--state-dir" && hasValue) {
            options.stateDirOverride = argv[++i];
        } else if (arg == "--count-allocations") {
            options.countAllocations = true;
        } else if (arg == "--print-journal-catalog") {
            std::fputs(canopy::service::journalCatalog().c_str(), stdout);
            return kExitOk;
        } else if (arg == "--allow-test-keys") {
            options.allowTestKeys = true;
        } else {
            std::fprintf(stderr, "canopyd: unknown or incomplete argument '%s'\n", arg.c_str());
            usage(stderr);
            return kExitUsage;
        }
    }
    if (options.configFile.empty()) {
        std::fprintf(stderr, "canopyd: --config FILE or --check-config FILE is required\n");
        usage(stderr);
        return kExitUsage;
    }
    return checkOnly ? canopy::service::checkConfig(options) : canopy::service::runDaemon(options);
}
