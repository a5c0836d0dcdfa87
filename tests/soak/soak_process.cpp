// Process plumbing for canopy-soak (soak_process.h).
#include "soak_process.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <sched.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

// SpawnArgs: the argv/envp plumbing shared with the daemon tests' ChildProcess.
#include "../firmware_service/process_harness.h"

namespace canopy::soak {
namespace {

constexpr int64_t kPageBytes = 4096;
constexpr int64_t kBytesPerMiB = int64_t{1024} * 1024;
constexpr double kNsPerS = 1e9;

double monotonicS() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) / kNsPerS;
}

}  // namespace

pid_t spawnLogged(const std::vector<std::string>& argv,
                  const std::map<std::string, std::string>& env,
                  const std::filesystem::path& logFile) {
    const test::SpawnArgs spawn(argv, env);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, logFile.c_str(),
                                     O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    // The child starts with default signal dispositions and an empty mask.
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    sigset_t none, all;
    sigemptyset(&none);
    sigfillset(&all);
    posix_spawnattr_setsigmask(&attr, &none);
    posix_spawnattr_setsigdefault(&attr, &all);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, spawn.path(), &actions, &attr, spawn.argv(), spawn.envp());
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attr);
    if (rc != 0) {
        errno = rc;
        return -1;
    }
    return pid;
}

bool reaped(pid_t pid, int& status) {
    return pid > 0 && waitpid(pid, &status, WNOHANG) == pid;
}

std::string describeWaitStatus(int status) {
    if (WIFEXITED(status)) return "exit " + std::to_string(WEXITSTATUS(status));
    if (WIFSIGNALED(status)) {
        return "signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) +
               ")";
    }
    return "status " + std::to_string(status);
}

// The children below only spin, touch memory and _exit: nothing that is
// unsafe after fork() in a threaded parent.
pid_t forkCpuHog(double seconds) {
    const pid_t pid = fork();
    if (pid != 0) return pid;
    const double until = monotonicS() + seconds;
    volatile uint64_t spin = 0;
    while (monotonicS() < until) spin = spin + 1;
    _exit(0);
}

pid_t forkMemoryHog(int64_t mebibytes, double seconds) {
    const pid_t pid = fork();
    if (pid != 0) return pid;
    const auto bytes = static_cast<size_t>(mebibytes * kBytesPerMiB);
    void* block = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (block == MAP_FAILED) _exit(1);
    auto* bytesPtr = static_cast<volatile char*>(block);
    for (size_t i = 0; i < bytes; i += kPageBytes) bytesPtr[i] = 1;
    const double until = monotonicS() + seconds;
    while (monotonicS() < until) {
        const timespec tick{0, 50'000'000};
        nanosleep(&tick, nullptr);
    }
    _exit(0);
}

ProcSample sampleProc(pid_t pid) {
    ProcSample s;
    const std::string base = "/proc/" + std::to_string(pid);
    std::ifstream status(base + "/status");
    for (std::string line; std::getline(status, line);) {
        if (line.rfind("VmRSS:", 0) == 0) s.rssKb = std::stoll(line.substr(6));
    }
    std::error_code ec;
    int fds = 0;
    for (auto it = std::filesystem::directory_iterator(base + "/fd", ec);
         !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) {
        ++fds;
    }
    if (!ec) s.fds = fds;
    return s;
}

std::vector<std::string> otherRealtimeThreads(pid_t except) {
    constexpr int kPolicyField = 41, kPriorityField = 40, kCpuField = 39;  // proc(5), 1-based
    std::vector<std::string> out;
    std::error_code ec;
    for (const auto& proc : std::filesystem::directory_iterator("/proc", ec)) {
        const std::string pid = proc.path().filename().string();
        if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
        if (pid == std::to_string(except)) continue;
        std::error_code taskEc;
        for (const auto& task : std::filesystem::directory_iterator(proc.path() / "task", taskEc)) {
            std::ifstream in(task.path() / "stat");
            std::string stat((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
            const size_t open = stat.find('('), close = stat.rfind(')');
            if (open == std::string::npos || close == std::string::npos) continue;
            // Fields after "(comm)" start at field 3.
            std::istringstream rest(stat.substr(close + 2));
            std::vector<std::string> fields(3);
            for (std::string f; rest >> f;) fields.push_back(f);
            if (fields.size() <= kPolicyField) continue;
            const int policy = std::atoi(fields[kPolicyField].c_str());
            const int prio = std::atoi(fields[kPriorityField].c_str());
            if ((policy != SCHED_FIFO && policy != SCHED_RR) || prio == 0) continue;
            const std::string comm = stat.substr(open + 1, close - open - 1);
            if (comm.rfind("migration", 0) == 0 || comm.rfind("watchdog", 0) == 0 ||
                comm.rfind("irq/", 0) == 0)
                continue;  // kernel threads
            out.push_back(pid + "/" + task.path().filename().string() + " " + comm + " prio " +
                          std::to_string(prio) + " cpu " + fields[kCpuField]);
        }
    }
    return out;
}

NotifySocket::NotifySocket(std::filesystem::path path) : path_(std::move(path)) {
    sockaddr_un addr{};
    if (path_.string().size() >= sizeof(addr.sun_path)) return;
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (fd_ < 0) return;
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path_.c_str(), sizeof(addr.sun_path) - 1);
    std::filesystem::remove(path_);
    if (bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
        close(fd_);
        fd_ = -1;
    }
}

NotifySocket::~NotifySocket() {
    if (fd_ >= 0) close(fd_);
    std::error_code ec;
    std::filesystem::remove(path_, ec);
}

std::vector<std::string> NotifySocket::read() {
    std::vector<std::string> out;
    for (;;) {
        char buf[4096];
        const ssize_t n = recv(fd_, buf, sizeof(buf), 0);
        if (n <= 0) break;
        out.emplace_back(buf, static_cast<size_t>(n));
    }
    return out;
}

}  // namespace canopy::soak
