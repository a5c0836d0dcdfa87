// Process plumbing for canopy-soak: spawning children with a log file and
// an environment, the systemd side of sd_notify (an AF_UNIX datagram
// socket), /proc sampling and the load generators (CPU hog, memory
// pressure) as forked children.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace canopy::soak {

// posix_spawn with stdout+stderr appended to logFile and `env` added to (or
// replacing in) our environment. Returns the pid, or -1 (errno set).
pid_t spawnLogged(const std::vector<std::string>& argv,
                  const std::map<std::string, std::string>& env,
                  const std::filesystem::path& logFile);

// waitpid(WNOHANG): true when `pid` exited; `status` is the wait status.
bool reaped(pid_t pid, int& status);
// "exit 1", "signal 6 (Aborted)".
std::string describeWaitStatus(int status);

// Busy loop in a forked child for `seconds` (one per call: one core).
pid_t forkCpuHog(double seconds);
// A forked child that maps and touches `mebibytes` MiB and holds them for `seconds`.
pid_t forkMemoryHog(int64_t mebibytes, double seconds);

struct ProcSample {
    int64_t rssKb = -1;  // VmRSS
    int fds = -1;        // entries of /proc/PID/fd
};
ProcSample sampleProc(pid_t pid);

// Real-time (SCHED_FIFO / SCHED_RR) user threads on this machine outside
// process `except`, as "pid/tid comm prio P cpu C" lines: another canopyd
// (another soak, a test) at the same priority on the same CPU starves ours.
std::vector<std::string> otherRealtimeThreads(pid_t except);

// The systemd end of NOTIFY_SOCKET. read() returns the datagrams waiting.
class NotifySocket {
  public:
    explicit NotifySocket(std::filesystem::path path);
    ~NotifySocket();
    NotifySocket(const NotifySocket&) = delete;
    NotifySocket& operator=(const NotifySocket&) = delete;
    bool ok() const { return fd_ >= 0; }
    int fd() const { return fd_; }
    const std::filesystem::path& path() const { return path_; }
    std::vector<std::string> read();

  private:
    std::filesystem::path path_;
    int fd_ = -1;
};

}  // namespace canopy::soak
