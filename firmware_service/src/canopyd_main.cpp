// canopyd: the Canopy terrain perception daemon (entry point).
//   canopyd --config FILE [--state-dir DIR] [--count-allocations]
//   canopyd --check-config FILE
#include <cstdio>
#include <cstring>
#include <string>

#include "canopy/service/config.h"
#include "canopy/service/supervisor.h"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

void usage(FILE* out) {
    std::fputs(
        "usage: canopyd --config FILE [--state-dir DIR] [--count-allocations]\n"
        "       canopyd --check-config FILE\n"
        "  --config FILE        run the daemon with this TOML config (docs/config.md)\n"
        "  --check-config FILE  validate FILE and exit (0 valid, 1 invalid)\n"
        "  --state-dir DIR      where deadline reports go (default: service.state_dir,\n"
        "                       then $STATE_DIRECTORY, then /var/lib/canopy)\n"
        "  --count-allocations  count heap allocations per thread (needs\n"
        "                       LD_PRELOAD=libosrf_memory_tools_interpose.so)\n"
        "Signals: SIGTERM/SIGINT drain and stop, SIGHUP reloads the config,\n"
        "SIGUSR1 writes a deadline-miss report.\n",
        out);
}

int checkConfig(const char* file) {
    auto config = canopy::service::loadConfig(file);
    if (!config) {
        std::fprintf(stderr, "%s\n", config.error().message.c_str());
        return kExitFailure;
    }
    std::printf("%s: valid\n", file);
    return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
    canopy::service::DaemonOptions options;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        const bool hasValue = i + 1 < argc;
        if (arg == "--help" || arg == "-h") {
            usage(stdout);
            return kExitOk;
        } else if (arg == "--check-config" && hasValue) {
            return checkConfig(argv[++i]);
        } else if (arg == "--config" && hasValue) {
            options.configFile = argv[++i];
        } else if (arg == "--state-dir" && hasValue) {
            options.stateDirOverride = argv[++i];
        } else if (arg == "--count-allocations") {
            options.countAllocations = true;
        } else {
            std::fprintf(stderr, "canopyd: unknown or incomplete argument '%s'\n", arg.c_str());
            usage(stderr);
            return kExitUsage;
        }
    }
    if (options.configFile.empty()) {
        std::fprintf(stderr, "canopyd: --config FILE is required\n");
        usage(stderr);
        return kExitUsage;
    }
    return canopy::service::runDaemon(options);
}
