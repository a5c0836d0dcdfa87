// canopy-soak's command line (soak_options.h).
#include "soak_options.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "canopy/service/config.h"

namespace canopy::soak {
namespace {

void usage(FILE *out) {
  std::fputs(
      "usage: canopy-soak [--duration-s N] [--output DIR] [--source "
      "sim|dc1394]\n"
      "                   [--sim-path DIR] [--width PX --height PX] [--fps HZ] "
      "[--deadline-ms "
      "MS]\n"
      "                   [--faults KIND[:S]@T,...] [--cycle-s S] [--memory-mb "
      "MB]\n"
      "                   [--watchdog-s S] [--restart-s S] "
      "[--start-limit-burst N]\n"
      "                   [--start-limit-interval-s S] [--domain N] [--bin-dir "
      "DIR]\n"
      "                   [--guid HEX --calibration FILE --mount-height-m M\n"
      "                    --mount-pitch-deg D] [--interactive] [--no-report]\n"
      "                   [--normal-scheduling] [--tolerance-pct P]\n"
      "--tolerance-pct P: stray misses and missing frames outside fault "
      "windows\n"
      "  allowed, in % of maps (default 0: none).\n"
      "Fault kinds: bus-reset unplug timeout corrupt sighup-bad sighup-good "
      "cpu-hog memory\n"
      "  subscriber-stall subscriber-vanish perception-stall sigterm "
      "corrupt-config.\n"
      "Default schedule: every kind once, spread over the run (--cycle-s S "
      "repeats it).\n"
      "--source dc1394: the real camera; unplug is prompted with "
      "--interactive, else\n"
      "  skipped; bus-reset, timeout and corrupt are sim-only and skipped.\n"
      "Exit 0 all checks passed, 1 a check failed, 2 usage or set-up error.\n",
      out);
}

bool parseNumber(const std::string &text, double &out) {
  char *end = nullptr;
  out = std::strtod(text.c_str(), &end);
  return !text.empty() && *end == '\0' && std::isfinite(out);
}

// Returns "" or what is wrong with the arguments.
std::string parseArgs(int argc, const char *const *argv, Options &o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--interactive") {
      o.interactive = true;
      continue;
    }
    if (a == "--no-report") {
      o.noReport = true;
      continue;
    }
    if (a == "--normal-scheduling") {
      o.normalScheduling = true;
      continue;
    }
    if (i + 1 >= argc)
      return a + ": unknown flag or missing value";
    const std::string v = argv[++i];
    double n = 0;
    const bool num = parseNumber(v, n);
    auto need = [&](bool ok) {
      return ok ? std::string() : a + ": bad value '" + v + "'";
    };
    std::string err;
    if (a == "--duration-s")
      err = need(num && n > 0), o.durationS = n;
    else if (a == "--output")
      o.output = v;
    else if (a == "--source")
      err = need(v == "sim" || v == "dc1394"), o.source = v;
    else if (a == "--sim-path")
      o.simPath = v;
    else if (a == "--width")
      err = need(num && n >= 16), o.widthPx = static_cast<int>(n);
    else if (a == "--height")
      err = need(num && n >= 16), o.heightPx = static_cast<int>(n);
    else if (a == "--fps")
      err = need(num && n >= 1 && n <= 60), o.fps = n;
    else if (a == "--faults")
      o.faults = v;
    else if (a == "--deadline-ms")
      err = need(num && n > 0), o.deadlineMs = n;
    else if (a == "--tolerance-pct")
      err = need(num && n >= 0 && n <= 100), o.tolerancePct = n;
    else if (a == "--cycle-s")
      err = need(num && n >= 0), o.cycleS = n;
    else if (a == "--memory-mb")
      err = need(num && n >= 1), o.memoryMb = static_cast<int64_t>(n);
    else if (a == "--watchdog-s")
      err = need(num && n >= 0.2), o.watchdogS = n;
    else if (a == "--restart-s")
      err = need(num && n >= 0), o.restartS = n;
    else if (a == "--start-limit-burst")
      err = need(num && n >= 1), o.startLimitBurst = static_cast<int>(n);
    else if (a == "--start-limit-interval-s")
      err = need(num && n >= 0), o.startLimitIntervalS = n;
    else if (a == "--domain")
      err = need(num && n >= 0 && n <= 232), o.domainId = static_cast<int>(n);
    else if (a == "--bin-dir")
      o.binDir = v;
    else if (a == "--guid")
      o.guid = v;
    else if (a == "--calibration")
      o.calibration = v;
    else if (a == "--mount-height-m")
      err = need(num), o.mountHeightM = n;
    else if (a == "--mount-pitch-deg")
      err = need(num), o.mountPitchDeg = n;
    else
      return a + ": unknown flag";
    if (!err.empty())
      return err;
  }
  return {};
}

} // namespace

std::optional<int> parseOptions(int argc, const char *const *argv,
                                const std::string &defaultBinDir, Options &o) {
  constexpr int kExitOk = 0, kExitUsage = 2;
  o.binDir = defaultBinDir;
  if (argc == 2 &&
      (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    usage(stdout);
    return kExitOk;
  }
  std::string why = parseArgs(argc, argv, o);
  if (why.empty() && o.source == "dc1394" && o.calibration.empty())
    why = "--source dc1394 needs --calibration FILE (raw camera frames are "
          "unrectified)";
  if (!why.empty()) {
    std::fprintf(stderr, "canopy-soak: %s\n", why.c_str());
    usage(stderr);
    return kExitUsage;
  }
  if (o.deadlineMs < 0)
    o.deadlineMs = service::kDefaultDeadlineMs;
  return std::nullopt;
}

} // namespace canopy::soak
