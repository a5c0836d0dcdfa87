// canopy-soak's command line (soak_options.h).
#include "soak_options.h"

#include <cmath>
#include <cstdlib>
#include <limits>

#include "canopy/service/config.h"
#include "canopy/tools/cli.h"

namespace canopy::soak {
namespace {

constexpr const char* kSynopsis =
    "usage: canopy-soak [--duration-s N] [--output DIR] [--source sim|dc1394]\n"
    "                   [--sim-path DIR] [--width PX --height PX] [--fps HZ] [--deadline-ms MS]\n"
    "                   [--faults KIND[:S]@T,...] [--cycle-s S] [--memory-mb MB]\n"
    "                   [--watchdog-s S] [--restart-s S] [--start-limit-burst N]\n"
    "                   [--start-limit-interval-s S] [--domain N] [--bin-dir DIR]\n"
    "                   [--guid HEX --calibration FILE --mount-height-m M\n"
    "                    --mount-pitch-deg D] [--interactive] [--no-report]\n"
    "                   [--normal-scheduling] [--tolerance-pct P]\n";
constexpr const char* kDescription =
    "--tolerance-pct P: stray misses and missing frames outside fault windows\n"
    "  allowed, in % of maps (default 0: none).\n"
    "Fault kinds: bus-reset unplug timeout corrupt sighup-bad sighup-good cpu-hog memory\n"
    "  subscriber-stall subscriber-vanish perception-stall sigterm corrupt-config.\n"
    "Default schedule: every kind once, spread over the run (--cycle-s S repeats it).\n"
    "--source dc1394: the real camera; unplug is prompted with --interactive, else\n"
    "  skipped; bus-reset, timeout and corrupt are sim-only and skipped.\n"
    "Exit 0 all checks passed, 1 a check failed, 2 usage or set-up error.";

constexpr double kInf = std::numeric_limits<double>::infinity();

// A finite number in [lo, hi] (or (lo, hi] when `aboveLo`): the checks the
// hand-written parser made, as one CLI11 validator.
CLI::Validator numberIn(double lo, double hi, bool aboveLo = false) {
    return CLI::Validator(
        [=](const std::string& text) -> std::string {
            char* end = nullptr;
            const double n = std::strtod(text.c_str(), &end);
            const bool ok = !text.empty() && *end == '\0' && std::isfinite(n) &&
                            (aboveLo ? n > lo : n >= lo) && n <= hi;
            return ok ? std::string() : "bad value '" + text + "'";
        },
        "", "NUMBER");
}

void addRunOptions(CLI::App& app, Options& o) {
    app.add_option("--duration-s", o.durationS, "soak length (s, default 150)")
        ->check(numberIn(0, kInf, true));
    app.add_option("--output", o.output, "output folder (default soak-<UTC time>)");
    app.add_option("--source", o.source, "sim (default) or dc1394 (the real camera)")
        ->check(CLI::IsMember({"sim", "dc1394"}));
    app.add_option("--sim-path", o.simPath, "a canopy-sim --raw folder (default: rendered)");
    app.add_option("--width", o.widthPx, "image width (px, default 640)")
        ->check(numberIn(16, kInf));
    app.add_option("--height", o.heightPx, "image height (px, default 480)")
        ->check(numberIn(16, kInf));
    app.add_option("--fps", o.fps, "frame rate (Hz, default 15)")->check(numberIn(1, 60));
    app.add_option("--deadline-ms", o.deadlineMs, "service.deadline_ms (default: the shipped one)")
        ->check(numberIn(0, kInf, true));
    app.add_option("--faults", o.faults, "KIND[:S]@T,...: replaces the default schedule");
    app.add_option("--cycle-s", o.cycleS, "repeat the default schedule every S s")
        ->check(numberIn(0, kInf));
    app.add_option("--memory-mb", o.memoryMb, "memory fault size (MiB, default 1024)")
        ->check(numberIn(1, kInf));
    app.add_option("--tolerance-pct", o.tolerancePct, "allowed stray misses and gaps (% of maps)")
        ->check(numberIn(0, 100));
}

void addUnitOptions(CLI::App& app, Options& o) {
    app.add_option("--watchdog-s", o.watchdogS, "WatchdogSec (s, default 2)")
        ->check(numberIn(0.2, kInf));
    app.add_option("--restart-s", o.restartS, "RestartSec (s, default 1)")
        ->check(numberIn(0, kInf));
    app.add_option("--start-limit-burst", o.startLimitBurst, "StartLimitBurst (default 5)")
        ->check(numberIn(1, kInf));
    app.add_option("--start-limit-interval-s", o.startLimitIntervalS,
                   "StartLimitIntervalSec (s, default 120)")
        ->check(numberIn(0, kInf));
    app.add_option("--domain", o.domainId, "DDS domain (default from the pid)")
        ->check(numberIn(0, 232));
    app.add_option("--bin-dir", o.binDir, "where canopyd, canopy-view and canopy-sim are");
    app.add_flag("--normal-scheduling", o.normalScheduling,
                 "every daemon thread SCHED_OTHER, unpinned, no mlockall");
    app.add_flag("--interactive", o.interactive, "prompt for the unplug fault (real camera)");
    app.add_flag("--no-report", o.noReport, "do not run canopy-report at the end");
}

void addCameraOptions(CLI::App& app, Options& o) {
    app.add_option("--guid", o.guid, "the camera's GUID (hex)");
    app.add_option("--calibration", o.calibration, "calibration file (needed with dc1394)");
    app.add_option("--mount-height-m", o.mountHeightM, "camera height (m, default 0.9)")
        ->check(numberIn(-kInf, kInf));
    app.add_option("--mount-pitch-deg", o.mountPitchDeg, "camera pitch (deg, default -12)")
        ->check(numberIn(-kInf, kInf));
}

}  // namespace

std::optional<int> parseOptions(int argc, const char* const* argv, const std::string& defaultBinDir,
                                Options& o) {
    o.binDir = defaultBinDir;
    tools::CommandLine cli("canopy-soak", kSynopsis, kDescription);
    addRunOptions(cli.app(), o);
    addUnitOptions(cli.app(), o);
    addCameraOptions(cli.app(), o);
    if (auto exit = cli.parse(argc, argv)) return exit;
    if (o.deadlineMs < 0) o.deadlineMs = service::kDefaultDeadlineMs;
    if (o.source == "dc1394" && o.calibration.empty())
        return cli.usageError(
            "--source dc1394 needs --calibration FILE (raw camera frames are unrectified)");
    return std::nullopt;
}

}  // namespace canopy::soak
