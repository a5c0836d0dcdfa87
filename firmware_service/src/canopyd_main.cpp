// canopyd-daemon: the Canopy terrain perception daemon (entry point),
// started through the canopyd launcher (canopyd_launcher.cpp).
//   canopyd --config FILE [--state-dir DIR] [--count-allocations] [--allow-test-keys]
//   canopyd --check-config FILE [--state-dir DIR] [--allow-test-keys]
//   canopyd --print-journal-catalog | --help | --version
#include <cstdio>
#include <string>

#include "canopy/service/daemon_signals.h"
#include "canopy/service/log_events.h"
#include "canopy/service/supervisor.h"
#include "canopy/tools/cli.h"

namespace {

using canopy::tools::kExitOk;

constexpr const char* kSynopsis =
    "usage: canopyd --config FILE [--state-dir DIR] [--count-allocations] [--allow-test-keys]\n"
    "       canopyd --check-config FILE [--state-dir DIR] [--allow-test-keys]\n"
    "       canopyd --print-journal-catalog\n";

constexpr const char* kDescription =
    "The Canopy terrain perception daemon.\n"
    "Signals: SIGTERM/SIGINT drain and stop, SIGHUP reloads the config,\n"
    "SIGUSR1 writes a deadline-miss report; SIGUSR2 and other unused signals\n"
    "are logged and ignored.";

int run(int argc, char** argv) {
    canopy::service::DaemonOptions options;
    std::string checkFile;
    bool printCatalog = false;
    canopy::tools::CommandLine cli("canopyd", kSynopsis, kDescription);
    CLI::App& app = cli.app();
    app.add_option("--config", options.configFile,
                   "run the daemon with this TOML config (docs/config.md)");
    app.add_option("--check-config", checkFile,
                   "run every start-up check but opening the camera and DDS, then exit "
                   "(0: the daemon would start, 1: it would not)")
        ->excludes("--config");
    app.add_option("--state-dir", options.stateDirOverride,
                   "where deadline reports go (default: service.state_dir, then "
                   "$STATE_DIRECTORY, then /var/lib/canopy)");
    app.add_flag("--count-allocations", options.countAllocations,
                 "count heap allocations per thread (needs "
                 "LD_PRELOAD=libosrf_memory_tools_interpose.so)");
    app.add_flag("--allow-test-keys", options.allowTestKeys,
                 "accept the [test] fault-injection table (tests, soak)");
    app.add_flag("--print-journal-catalog", printCatalog,
                 "print the systemd journal catalog of canopyd's events");
    if (auto exit = cli.parse(argc, argv)) return *exit;
    if (printCatalog) {
        std::fputs(canopy::service::journalCatalog().c_str(), stdout);
        return kExitOk;
    }
    if (!checkFile.empty()) {
        options.configFile = checkFile;
        return canopy::service::checkConfig(options);
    }
    if (options.configFile.empty()) {
        return cli.usageError("--config FILE or --check-config FILE is required");
    }
    return canopy::service::runDaemon(options);
}

}  // namespace

int main(int argc, char** argv) {
    // The launcher (canopyd) blocked them before this binary was loaded;
    // again here for a daemon started directly.
    canopy::service::blockDaemonSignals();
    return canopy::tools::runMain("canopyd", [&] { return run(argc, argv); });
}
