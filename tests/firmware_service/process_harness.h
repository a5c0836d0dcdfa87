// Test harness for running canopyd as a real child process: a temporary
// folder, a real AF_UNIX datagram NOTIFY_SOCKET the test listens on, and
// process spawning with a chosen environment. Waits are bounded by
// deadlines on conditions (never sleep-and-hope).
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

extern char** environ;

namespace canopy::test {

inline int64_t steadyNowNs() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

class TempDir {
  public:
    TempDir() {
        std::string tmpl = (std::filesystem::temp_directory_path() / "canopy-test-XXXXXX").string();
        path_ = mkdtemp(tmpl.data());
    }
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(path_, ec);
    }
    const std::filesystem::path& path() const { return path_; }

  private:
    std::filesystem::path path_;
};

inline void writeFile(const std::filesystem::path& p, const std::string& text) {
    std::ofstream out(p, std::ios::trunc);
    out << text;
}

inline std::string readFile(const std::filesystem::path& p) {
    std::ifstream in(p);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// One sd_notify datagram as received, with its arrival time.
struct NotifyMessage {
    int64_t atNs = 0;
    std::string text;
};

// The systemd side of sd_notify: a datagram socket at a path.
class NotifyListener {
  public:
    explicit NotifyListener(const std::filesystem::path& socketPath) : path_(socketPath) {
        fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
        sockaddr_un addr{};
        addr.sun_family = AF_UNIX;
        std::strncpy(addr.sun_path, path_.c_str(), sizeof(addr.sun_path) - 1);
        bound_ = bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0;
    }
    ~NotifyListener() {
        if (fd_ >= 0) close(fd_);
        std::error_code ec;
        std::filesystem::remove(path_, ec);
    }
    bool bound() const { return bound_; }
    const std::filesystem::path& path() const { return path_; }

    // Reads what arrived, waiting at most timeoutMs for the first datagram.
    void pump(int timeoutMs) {
        pollfd pfd{fd_, POLLIN, 0};
        int wait = timeoutMs;
        while (poll(&pfd, 1, wait) > 0) {
            char buf[4096];
            const ssize_t n = recv(fd_, buf, sizeof(buf), 0);
            if (n <= 0) break;
            messages_.push_back({steadyNowNs(), std::string(buf, static_cast<size_t>(n))});
            wait = 0;
        }
    }

    // Waits until some message received after index `from` contains `needle`.
    // Returns its index.
    std::optional<size_t> waitFor(const std::string& needle, int64_t timeoutNs, size_t from = 0) {
        const int64_t until = steadyNowNs() + timeoutNs;
        for (;;) {
            for (size_t i = from; i < messages_.size(); ++i) {
                if (messages_[i].text.find(needle) != std::string::npos) return i;
            }
            const int64_t left = until - steadyNowNs();
            if (left <= 0) return std::nullopt;
            pump(static_cast<int>(std::max<int64_t>(1, left / 1'000'000)));
        }
    }

    // Reads everything that arrives until `untilNs` (steady clock), so each
    // datagram is stamped when it arrives, not when the test looks.
    void pumpUntil(int64_t untilNs) {
        for (int64_t left = untilNs - steadyNowNs(); left > 0; left = untilNs - steadyNowNs()) {
            pump(static_cast<int>(std::max<int64_t>(1, left / 1'000'000)));
        }
    }

    const std::vector<NotifyMessage>& messages() const { return messages_; }

    std::vector<int64_t> timesOf(const std::string& needle, size_t from = 0) const {
        std::vector<int64_t> out;
        for (size_t i = from; i < messages_.size(); ++i) {
            if (messages_[i].text.find(needle) != std::string::npos)
                out.push_back(messages_[i].atNs);
        }
        return out;
    }

  private:
    std::filesystem::path path_;
    int fd_ = -1;
    bool bound_ = false;
    std::vector<NotifyMessage> messages_;
};

// The argv and envp arrays of a posix_spawn call: `argv`, and our
// environment with `env` added to (or replacing in) it. The arrays point
// into strings this object owns, so it must outlive the call.
class SpawnArgs {
  public:
    SpawnArgs(const std::vector<std::string>& argv, const std::map<std::string, std::string>& env)
        : argvStrings_(argv) {
        for (char** e = environ; *e != nullptr; ++e) {
            const std::string kv = *e;
            if (env.count(kv.substr(0, kv.find('='))) == 0) envStrings_.push_back(kv);
        }
        for (const auto& [k, v] : env) envStrings_.push_back(k + "=" + v);
        for (auto& a : argvStrings_) args_.push_back(a.data());
        args_.push_back(nullptr);
        for (auto& e : envStrings_) envp_.push_back(e.data());
        envp_.push_back(nullptr);
    }
    SpawnArgs(const SpawnArgs&) = delete;
    SpawnArgs& operator=(const SpawnArgs&) = delete;

    const char* path() const { return args_[0]; }
    char* const* argv() const { return args_.data(); }
    char* const* envp() const { return envp_.data(); }

  private:
    std::vector<std::string> argvStrings_;
    std::vector<std::string> envStrings_;
    std::vector<char*> args_;
    std::vector<char*> envp_;
};

// A child process with stdout+stderr captured to a file.
class ChildProcess {
  public:
    ChildProcess(const std::vector<std::string>& argv,
                 const std::map<std::string, std::string>& env,
                 const std::filesystem::path& logFile)
        : logFile_(logFile) {
        const SpawnArgs spawn(argv, env);
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, logFile.c_str(),
                                         O_WRONLY | O_CREAT | O_TRUNC, 0644);
        posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
        spawned_ =
            posix_spawn(&pid_, spawn.path(), &actions, nullptr, spawn.argv(), spawn.envp()) == 0;
        posix_spawn_file_actions_destroy(&actions);
    }
    ~ChildProcess() {
        if (spawned_ && !exited_) {
            kill(pid_, SIGKILL);
            waitpid(pid_, nullptr, 0);
        }
    }
    bool spawned() const { return spawned_; }
    pid_t pid() const { return pid_; }
    void signal(int signo) const { kill(pid_, signo); }

    // Exit code, or -1 on timeout (the child is then killed), or 128+signal.
    int waitExit(int64_t timeoutNs) {
        const int64_t until = steadyNowNs() + timeoutNs;
        for (;;) {
            if (!running()) return exitCode_;
            if (steadyNowNs() > until) {
                kill(pid_, SIGKILL);
                waitpid(pid_, nullptr, 0);
                exited_ = true;
                exitCode_ = -1;
                return exitCode_;
            }
            // Child exit cannot be waited on with a timeout portably; poll on
            // a pipe-less 20 ms tick is bounded by the deadline above.
            usleep(20'000);
        }
    }
    // False once the child has exited; its status is kept for waitExit().
    bool running() {
        if (exited_) return false;
        int status = 0;
        if (waitpid(pid_, &status, WNOHANG) != pid_) return true;
        exited_ = true;
        exitCode_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        return false;
    }
    std::string log() const { return readFile(logFile_); }

  private:
    std::filesystem::path logFile_;
    pid_t pid_ = -1;
    bool spawned_ = false;
    bool exited_ = false;
    int exitCode_ = -1;
};

inline std::string envOr(const char* name, const char* fallback) {
    const char* v = std::getenv(name);
    return v && *v ? v : fallback;
}

#ifndef CANOPY_DEFAULT_BIN_DIR
#define CANOPY_DEFAULT_BIN_DIR "."
#endif
#ifndef CANOPY_DEFAULT_TEST_SEQ
#define CANOPY_DEFAULT_TEST_SEQ ""
#endif
#ifndef CANOPY_DEFAULT_CYCLONEDDS_URI
#define CANOPY_DEFAULT_CYCLONEDDS_URI ""
#endif
#ifndef CANOPY_DEFAULT_OSRF_INTERPOSE
#define CANOPY_DEFAULT_OSRF_INTERPOSE ""
#endif

// Built tools: CANOPY_BIN_DIR, else the build's bin/ compiled in by CMake.
inline std::string binPath(const char* tool) {
    return envOr("CANOPY_BIN_DIR", CANOPY_DEFAULT_BIN_DIR) + "/" + tool;
}
inline std::string testSequence() {
    return envOr("CANOPY_TEST_SEQ", CANOPY_DEFAULT_TEST_SEQ);
}
inline std::string osrfInterposer() {
    return envOr("CANOPY_OSRF_INTERPOSE", CANOPY_DEFAULT_OSRF_INTERPOSE);
}

// Every DDS participant of a test (ours and the children's) uses the
// loopback-only configuration. Set before the first participant exists.
inline void useLoopbackDds() {
    setenv("CYCLONEDDS_URI", envOr("CYCLONEDDS_URI", CANOPY_DEFAULT_CYCLONEDDS_URI).c_str(), 1);
}

// canopyd refuses [test] config keys (fault injection) without this flag.
inline const std::string kAllowTestKeysFlag = "--allow-test-keys";

// A canopyd config for the integration tests: the fixture's replay sequence
// (looped, real-time pace) at 320x240, state in `stateDir`, DDS on `domain`,
// capture and perception at normal priority; `extra` tables appended.
inline std::string replayDaemonConfig(const std::filesystem::path& stateDir, uint32_t domain,
                                      const std::string& extra = "") {
    return "[service]\nstate_dir = \"" + stateDir.string() +
           "\"\nstatus_interval_ms = 250\nlock_memory = false\n"
           "[camera]\nimage_width = 320\nimage_height = 240\n"
           "[source.replay]\npath = \"" +
           testSequence() +
           "\"\nloop = true\npace = \"realtime\"\n"
           "[dds]\ndomain_id = " +
           std::to_string(domain) +
           "\n[threads.capture]\npolicy = \"other\"\n[threads.perception]\npolicy = \"other\"\n" +
           extra;
}

}  // namespace canopy::test
