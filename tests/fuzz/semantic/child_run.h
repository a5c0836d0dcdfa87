// canopy-config-fuzz: runs one child process (canopyd) with its output in a
// log file and a deadline, and says how it ended. Called from the fuzzer's
// only thread.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace canopy::fuzz {

enum class EndKind { kExited, kSignalled, kHung, kSpawnFailed };

struct ChildEnd {
    EndKind kind = EndKind::kSpawnFailed;
    int code = -1;          // exit code (kExited) or signal number (kSignalled)
    bool termSent = false;  // SIGTERM was sent at the soft deadline
    double elapsedS = 0.0;
};

struct ChildLimits {
    double termAfterS = 0.0;   // > 0: SIGTERM after this long (a daemon that runs on)
    double killAfterS = 30.0;  // SIGKILL after this long: the child hung
};

// Runs argv with `env` added to (or, for an empty value, removed from) the
// fuzzer's environment, stdout and stderr to `log`.
ChildEnd runChild(const std::vector<std::string>& argv,
                  const std::map<std::string, std::string>& env, const std::filesystem::path& log,
                  const ChildLimits& limits);

std::string describe(const ChildEnd& end);

}  // namespace canopy::fuzz
