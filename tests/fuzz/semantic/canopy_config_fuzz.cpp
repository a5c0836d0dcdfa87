// canopy-config-fuzz: the semantic fuzzer (issue 19). Generated configs and
// sequence.yaml / timestamps.txt files go through `canopyd --check-config`
// and, when accepted, a short replay run of the daemon:
//   - neither run may crash (exit by a signal) or hang;
//   - a config the check accepts must start and exit 0;
//   - a config the check refuses (exit 1, with a message) must be refused
//     by the daemon too (exit 1): parity.
// A failure prints the seed, the case and its files, kept in --out.
//   canopy-config-fuzz [--seed N] [--cases N] [--max-seconds S] [--case K]
//                      [--out DIR] [--canopyd PATH] [--sequence DIR]
//                      [--cyclonedds-uri URI] [--domain-base D] [--keep] [--no-parity]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <string>

#include "canopy/test/dds_domains.h"
#include "canopy/tools/cli.h"
#include "case_generator.h"
#include "child_run.h"

#ifndef CANOPY_FUZZ_CANOPYD
#define CANOPY_FUZZ_CANOPYD "canopyd"
#endif
#ifndef CANOPY_FUZZ_SEQUENCE
#define CANOPY_FUZZ_SEQUENCE ""
#endif
#ifndef CANOPY_FUZZ_CYCLONEDDS_URI
#define CANOPY_FUZZ_CYCLONEDDS_URI ""
#endif

namespace canopy::fuzz {
namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr int kExitAccepted = 0;
constexpr int kExitRefused = 1;
constexpr double kCheckKillS = 20.0;   // --check-config: longest allowed run
constexpr double kDaemonTermS = 10.0;  // run_duration_s is ~1 s; then SIGTERM
constexpr double kDaemonKillS = 25.0;  // no exit 15 s after SIGTERM: hung
// One DDS domain per case: base .. base + kDomainCount - 1 (tests/dds_domains.cmake).
constexpr uint32_t kDomainCount = canopy::test::domain::kFuzzSemanticCount;
constexpr size_t kLogTailBytes = 1500;

struct Options {
    std::optional<uint64_t> seed;
    std::optional<uint64_t> onlyCase;
    uint64_t cases = 40;
    double maxSeconds = 60;
    fs::path out = "canopy-config-fuzz-out";
    std::string canopyd = CANOPY_FUZZ_CANOPYD;
    fs::path sequence = CANOPY_FUZZ_SEQUENCE;
    std::string cycloneUri = CANOPY_FUZZ_CYCLONEDDS_URI;
    uint32_t domainBase = canopy::test::domain::kFuzzSemanticFirst;
    bool keep = false;
    bool parity = true;
};

constexpr uint32_t kLastDomain = 232;  // DDS domain ids with a port in range
constexpr const char* kSynopsis =
    "usage: canopy-config-fuzz [--seed N] [--cases N] [--max-seconds S] [--case K]\n"
    "         [--out DIR] [--canopyd PATH] [--sequence DIR] [--cyclonedds-uri URI]\n"
    "         [--domain-base D] [--keep] [--no-parity]\n";

// Fills `o` from argv; nullopt to run, otherwise the exit code.
std::optional<int> parseArgs(int argc, char** argv, Options& o) {
    canopy::tools::CommandLine cli("canopy-config-fuzz", kSynopsis,
                                   "Semantic fuzzer: generated configs through canopyd "
                                   "--check-config and a short daemon run, checked for parity.");
    CLI::App& app = cli.app();
    uint64_t seed = 0;
    uint64_t onlyCase = 0;
    bool noParity = false;
    app.add_option("--seed", seed, "the run's seed (default: random)")
        ->check(canopy::tools::kUnsigned);
    app.add_option("--case", onlyCase, "run only case K of the seed")
        ->check(canopy::tools::kUnsigned);
    app.add_option("--cases", o.cases, "cases to run (default 40)")
        ->check(canopy::tools::kUnsigned);
    app.add_option("--max-seconds", o.maxSeconds, "stop starting cases after S seconds");
    app.add_option("--out", o.out, "where cases and failures are kept");
    app.add_option("--canopyd", o.canopyd, "the canopyd to test");
    app.add_option("--sequence", o.sequence, "the replay sequence of the cases");
    app.add_option("--cyclonedds-uri", o.cycloneUri, "CYCLONEDDS_URI of the daemon runs");
    app.add_option("--domain-base", o.domainBase, "first of the DDS domains used, one per case")
        ->check(canopy::tools::kUnsigned & CLI::Range(0U, kLastDomain - kDomainCount));
    app.add_flag("--keep", o.keep, "keep the folders of passing cases");
    app.add_flag("--no-parity", noParity,
                 "do not require the daemon to refuse what the check refuses");
    if (auto exit = cli.parse(argc, argv)) return exit;
    if (app.count("--seed") > 0) o.seed = seed;
    if (app.count("--case") > 0) o.onlyCase = onlyCase;
    o.parity = !noParity;
    return std::nullopt;
}

std::string readTail(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::string s((std::istreambuf_iterator<char>(in)), {});
    return s.size() > kLogTailBytes ? "..." + s.substr(s.size() - kLogTailBytes) : s;
}

struct Tally {
    uint64_t run = 0, accepted = 0, refused = 0, cameraSkipped = 0, failures = 0;
};

class Runner {
  public:
    Runner(const Options& o, uint64_t seed) : o_(o), seed_(seed) {
        root_ = fs::absolute(o.out) / ("seed-" + std::to_string(seed));
    }
    bool runCase(uint64_t index, Tally& tally);
    const fs::path& root() const { return root_; }

  private:
    std::vector<std::string> argv(const char* mode, const GeneratedCase& c) const {
        std::vector<std::string> a{o_.canopyd, mode, c.configPath.string()};
        a.insert(a.end(), c.flags.begin(), c.flags.end());
        return a;
    }
    void fail(uint64_t index, const GeneratedCase& c, const fs::path& dir, const std::string& why,
              const fs::path& log);

    const Options& o_;
    uint64_t seed_;
    fs::path root_;
};

void Runner::fail(uint64_t index, const GeneratedCase& c, const fs::path& dir,
                  const std::string& why, const fs::path& log) {
    std::printf("\n=== FAILURE seed %llu case %llu: %s\n", static_cast<unsigned long long>(seed_),
                static_cast<unsigned long long>(index), why.c_str());
    std::printf("files: %s\nreplay: canopy-config-fuzz --seed %llu --case %llu\nmutations:\n",
                dir.c_str(), static_cast<unsigned long long>(seed_),
                static_cast<unsigned long long>(index));
    for (const auto& m : c.mutations) std::printf("  %s\n", m.c_str());
    std::printf("flags:");
    for (const auto& f : c.flags) std::printf(" %s", f.c_str());
    std::printf("\n--- %s\n%s\n--- log %s\n%s\n===\n", c.configPath.c_str(),
                c.configText.size() < 4096 ? c.configText.c_str() : "(large, see the file)",
                log.c_str(), readTail(log).c_str());
    std::fflush(stdout);
}

bool Runner::runCase(uint64_t index, Tally& tally) {
    char name[32];
    std::snprintf(name, sizeof name, "case-%04llu", static_cast<unsigned long long>(index));
    const fs::path dir = root_ / name;
    fs::remove_all(dir);
    fs::create_directories(dir / "env-state");
    CaseGenerator gen(seed_, index);
    const uint32_t domain = o_.domainBase + static_cast<uint32_t>(index % kDomainCount);
    const GeneratedCase c = gen.generate({dir, o_.sequence, domain}, index != 0);
    // STATE_DIRECTORY keeps state_dir = "" inside the case folder.
    const std::map<std::string, std::string> env{{"CYCLONEDDS_URI", o_.cycloneUri},
                                                 {"STATE_DIRECTORY", (dir / "env-state").string()},
                                                 {"NOTIFY_SOCKET", ""},
                                                 {"WATCHDOG_USEC", ""}};
    ++tally.run;
    const ChildEnd check =
        runChild(argv("--check-config", c), env, dir / "check.log", {0.0, kCheckKillS});
    bool ok = true;
    const bool accepted = check.kind == EndKind::kExited && check.code == kExitAccepted;
    const bool refused = check.kind == EndKind::kExited && check.code == kExitRefused;
    if (!accepted && !refused) {
        fail(index, c, dir, "--check-config: " + describe(check), dir / "check.log");
        ok = false;
    } else if (refused && readTail(dir / "check.log").empty()) {
        fail(index, c, dir, "--check-config refused without a message", dir / "check.log");
        ok = false;
    }
    if (accepted) ++tally.accepted;
    if (refused) ++tally.refused;
    if (ok && accepted && c.needsCamera) {
        ++tally.cameraSkipped;
    } else if (ok && (accepted || (refused && o_.parity))) {
        const ChildEnd run =
            runChild(argv("--config", c), env, dir / "daemon.log", {kDaemonTermS, kDaemonKillS});
        const int want = accepted ? kExitAccepted : kExitRefused;
        if (run.kind != EndKind::kExited || run.code != want || (refused && run.termSent)) {
            fail(index, c, dir,
                 std::string(accepted ? "check accepted" : "check refused") +
                     ", daemon: " + describe(run),
                 dir / "daemon.log");
            ok = false;
        }
    }
    if (ok && !o_.keep) fs::remove_all(dir);
    if (!ok) ++tally.failures;
    return ok;
}

int fuzzMain(const Options& o) {
    if (o.sequence.empty() || !fs::exists(o.sequence / "sequence.yaml")) {
        std::fprintf(stderr, "canopy-config-fuzz: no sequence at '%s' (--sequence)\n",
                     o.sequence.c_str());
        return canopy::tools::kExitUsage;
    }
    const uint64_t seed =
        o.seed ? *o.seed : (uint64_t{std::random_device{}()} << 32) | std::random_device{}();
    Runner runner(o, seed);
    std::printf("canopy-config-fuzz: seed %llu (replay: --seed %llu), output %s\n",
                static_cast<unsigned long long>(seed), static_cast<unsigned long long>(seed),
                runner.root().c_str());
    std::fflush(stdout);
    const auto start = Clock::now();
    Tally tally;
    const uint64_t first = o.onlyCase ? *o.onlyCase : 0;
    const uint64_t last = o.onlyCase ? *o.onlyCase + 1 : o.cases;
    for (uint64_t i = first; i < last; ++i) {
        if (std::chrono::duration<double>(Clock::now() - start).count() >= o.maxSeconds) break;
        runner.runCase(i, tally);
    }
    const double elapsedS = std::chrono::duration<double>(Clock::now() - start).count();
    std::printf(
        "canopy-config-fuzz: seed %llu: %llu cases (%llu accepted, %llu refused, %llu "
        "dc1394 not run) in %.1f s, %llu failures\n",
        static_cast<unsigned long long>(seed), static_cast<unsigned long long>(tally.run),
        static_cast<unsigned long long>(tally.accepted),
        static_cast<unsigned long long>(tally.refused),
        static_cast<unsigned long long>(tally.cameraSkipped), elapsedS,
        static_cast<unsigned long long>(tally.failures));
    if (tally.failures == 0 && !o.keep) fs::remove_all(runner.root());
    return tally.failures == 0 ? 0 : 1;
}

}  // namespace
}  // namespace canopy::fuzz

int main(int argc, char** argv) {
    canopy::fuzz::Options options;
    if (auto exit = canopy::fuzz::parseArgs(argc, argv, options)) return *exit;
    return canopy::fuzz::fuzzMain(options);
}
