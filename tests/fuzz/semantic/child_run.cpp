// canopy-config-fuzz: child processes with deadlines (pidfd + poll, no
// sleep loops).
#include "child_run.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>

namespace canopy::fuzz {
namespace {

using Clock = std::chrono::steady_clock;
constexpr int kExecFailedExit = 127;
constexpr double kMsPerS = 1000.0;

[[noreturn]] void execChild(const std::vector<std::string>& argv,
                            const std::map<std::string, std::string>& env,
                            const std::filesystem::path& log) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd >= 0) {
        ::dup2(fd, STDOUT_FILENO);
        ::dup2(fd, STDERR_FILENO);
    }
    const int null = ::open("/dev/null", O_RDONLY);
    if (null >= 0) ::dup2(null, STDIN_FILENO);
    for (const auto& [name, value] : env) {
        if (value.empty()) {
            ::unsetenv(name.c_str());
        } else {
            ::setenv(name.c_str(), value.c_str(), 1);
        }
    }
    // canopyd blocks signals itself; the child starts with none blocked.
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execv(args[0], args.data());
    std::fprintf(stderr, "exec %s: %s\n", args[0], std::strerror(errno));
    ::_exit(kExecFailedExit);
}

double secondsSince(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

// Waits until the child exits or `untilS` (seconds since start) passes.
bool waitExit(int pidfd, Clock::time_point start, double untilS) {
    while (true) {
        const double leftS = untilS - secondsSince(start);
        if (leftS <= 0) return false;
        pollfd p{pidfd, POLLIN, 0};
        const int n = ::poll(&p, 1, static_cast<int>(leftS * kMsPerS) + 1);
        if (n > 0) return true;
        if (n < 0 && errno != EINTR) return false;
    }
}

ChildEnd reap(pid_t pid, ChildEnd end) {
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (end.kind == EndKind::kHung) return end;
    if (WIFSIGNALED(status)) {
        end.kind = EndKind::kSignalled;
        end.code = WTERMSIG(status);
    } else {
        end.kind = EndKind::kExited;
        end.code = WEXITSTATUS(status);
    }
    return end;
}

}  // namespace

ChildEnd runChild(const std::vector<std::string>& argv,
                  const std::map<std::string, std::string>& env, const std::filesystem::path& log,
                  const ChildLimits& limits) {
    ChildEnd end;
    const auto start = Clock::now();
    const pid_t pid = ::fork();
    if (pid < 0) return end;
    if (pid == 0) execChild(argv, env, log);
    const int pidfd = static_cast<int>(::syscall(SYS_pidfd_open, pid, 0));
    if (pidfd < 0) {
        ::kill(pid, SIGKILL);
        return reap(pid, end);
    }
    bool exited = false;
    if (limits.termAfterS > 0) {
        exited = waitExit(pidfd, start, limits.termAfterS);
        if (!exited) {
            ::kill(pid, SIGTERM);
            end.termSent = true;
        }
    }
    if (!exited && !waitExit(pidfd, start, limits.killAfterS)) {
        ::kill(pid, SIGKILL);
        end.kind = EndKind::kHung;
    }
    ::close(pidfd);
    end.elapsedS = secondsSince(start);
    return reap(pid, end);
}

std::string describe(const ChildEnd& end) {
    std::string s;
    switch (end.kind) {
        case EndKind::kExited:
            s = "exit " + std::to_string(end.code);
            break;
        case EndKind::kSignalled:
            s = "killed by signal " + std::to_string(end.code) + " (" + strsignal(end.code) + ")";
            break;
        case EndKind::kHung:
            s = "hung (SIGKILL after the deadline)";
            break;
        case EndKind::kSpawnFailed:
            s = "could not start";
            break;
    }
    if (end.termSent) s += ", after SIGTERM";
    return s;
}

}  // namespace canopy::fuzz
