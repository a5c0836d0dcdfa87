// Child processes for the DDS Security tests: each participant runs in its own
// process with its own CYCLONEDDS_URI (Cyclone reads the security settings
// once per process and domain), stdout and stderr in one log file. Waits are
// bounded by deadlines on conditions, never sleep-and-hope.
#pragma once

#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/if_ether.h>
#include <linux/if_packet.h>
#include <net/if.h>
#include <netinet/ip.h>
#include <netinet/udp.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "canopy/common/clock.h"

extern char** environ;

namespace canopy::security_test {

inline constexpr int64_t kPollNs = 10 * kNsPerMs;

inline std::string readText(const std::filesystem::path& path) {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

// A fresh directory under the build's temp folder, removed at the end.
class ScratchDir {
  public:
    explicit ScratchDir(const std::string& name) {
        std::string pattern =
            (std::filesystem::temp_directory_path() / ("canopy-sec-" + name + "-XXXXXX")).string();
        path_ = mkdtemp(pattern.data()) != nullptr ? pattern : std::string();
    }
    ~ScratchDir() {
        std::error_code ignored;
        if (!path_.empty()) std::filesystem::remove_all(path_, ignored);
    }
    ScratchDir(const ScratchDir&) = delete;
    ScratchDir& operator=(const ScratchDir&) = delete;
    const std::filesystem::path& path() const { return path_; }

  private:
    std::filesystem::path path_;
};

// One child process; killed (SIGKILL) and reaped if the test ends first.
class Child {
  public:
    Child(const std::vector<std::string>& argv, const std::map<std::string, std::string>& env,
          std::filesystem::path logFile)
        : logFile_(std::move(logFile)) {
        std::vector<std::string> environment;
        for (char** entry = environ; *entry != nullptr; ++entry) {
            const std::string pair = *entry;
            if (env.count(pair.substr(0, pair.find('='))) == 0) environment.push_back(pair);
        }
        for (const auto& [key, value] : env) {
            std::string pair = key;
            pair += '=';
            pair += value;
            environment.push_back(std::move(pair));
        }
        std::vector<char*> args;
        args.reserve(argv.size() + 1);
        // posix_spawn takes char* const[] but does not modify the strings.
        for (const std::string& arg : argv) args.push_back(const_cast<char*>(arg.c_str()));
        args.push_back(nullptr);
        std::vector<char*> envp;
        envp.reserve(environment.size() + 1);
        for (std::string& entry : environment) envp.push_back(entry.data());
        envp.push_back(nullptr);
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, logFile_.c_str(),
                                         O_WRONLY | O_CREAT | O_TRUNC, 0644);
        posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
        spawned_ = posix_spawn(&pid_, args[0], &actions, nullptr, args.data(), envp.data()) == 0;
        posix_spawn_file_actions_destroy(&actions);
    }
    ~Child() {
        if (spawned_ && !exitCode_) {
            kill(pid_, SIGKILL);
            waitpid(pid_, nullptr, 0);
        }
    }
    Child(const Child&) = delete;
    Child& operator=(const Child&) = delete;

    bool spawned() const { return spawned_; }
    void signal(int number) const {
        if (spawned_ && !exitCode_) kill(pid_, number);
    }

    // Exit code (128 + signal if killed) once ended; nothing while running.
    std::optional<int> poll() {
        int status = 0;
        if (spawned_ && !exitCode_ && waitpid(pid_, &status, WNOHANG) == pid_) {
            exitCode_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        }
        return exitCode_;
    }
    // Waits at most timeoutNs for the exit; kills the child on timeout and
    // returns nothing.
    std::optional<int> waitExit(int64_t timeoutNs) {
        const int64_t deadlineNs = monotonicNs() + timeoutNs;
        while (!poll() && monotonicNs() < deadlineNs) {
            std::this_thread::sleep_for(std::chrono::nanoseconds(kPollNs));
        }
        if (poll()) return exitCode_;
        kill(pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
        exitCode_ = -1;
        return std::nullopt;
    }
    // Waits until the log contains `needle` (true) or the child ends or
    // timeoutNs passes (false).
    bool waitForLog(const std::string& needle, int64_t timeoutNs) {
        const int64_t deadlineNs = monotonicNs() + timeoutNs;
        for (;;) {
            if (log().find(needle) != std::string::npos) return true;
            if (poll() || monotonicNs() >= deadlineNs)
                return log().find(needle) != std::string::npos;
            std::this_thread::sleep_for(std::chrono::nanoseconds(kPollNs));
        }
    }
    std::string log() const { return readText(logFile_); }

  private:
    std::filesystem::path logFile_;
    pid_t pid_ = -1;
    bool spawned_ = false;
    std::optional<int> exitCode_;
};

// "key=value" fields of the last log line starting with `prefix`, e.g. the
// children's summary "planner: maps=15 fake=0 ...".
inline std::map<std::string, long long> summaryFields(const std::string& log,
                                                      const std::string& prefix) {
    std::map<std::string, long long> fields;
    std::istringstream lines(log);
    std::string line;
    std::string last;
    while (std::getline(lines, line)) {
        if (line.rfind(prefix, 0) == 0) last = line;
    }
    std::istringstream words(last);
    std::string word;
    while (words >> word) {
        const size_t eq = word.find('=');
        if (eq == std::string::npos || eq == 0) continue;
        fields[word.substr(0, eq)] = std::strtoll(word.c_str() + eq + 1, nullptr, 10);
    }
    return fields;
}

// Reads every UDP datagram on the loopback interface (AF_PACKET, needs
// CAP_NET_RAW) to the ports of one DDS domain, and counts the ones whose
// payload contains a needle: what anyone on the host, or on the wire, could
// read without joining DDS.
class LoopbackSniffer {
  public:
    static constexpr int kSocketBufferBytes = 8 << 20;  // a few hundred ms of maps at 4 MB/s
    static constexpr size_t kFrameBytes = 70'000;       // > MaxMessageSize 65000 B + headers
    // DDSI default port mapping: PB 7400 + DG 250 * domain, every port of a
    // domain below the next domain's base.
    static constexpr uint32_t kPortBase = 7400;
    static constexpr uint32_t kPortsPerDomain = 250;

    LoopbackSniffer(uint32_t domainId, std::vector<std::string> needles)
        : firstPort_(kPortBase + kPortsPerDomain * domainId),
          needles_(std::move(needles)),
          hits_(needles_.size(), 0),
          frame_(kFrameBytes) {
        fd_ = socket(AF_PACKET, SOCK_DGRAM | SOCK_CLOEXEC, htons(ETH_P_IP));
        if (fd_ < 0) return;
        setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &kSocketBufferBytes, sizeof(kSocketBufferBytes));
        sockaddr_ll address{};
        address.sll_family = AF_PACKET;
        address.sll_protocol = htons(ETH_P_IP);
        address.sll_ifindex = static_cast<int>(if_nametoindex("lo"));
        if (bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
            close(fd_);
            fd_ = -1;
        }
    }
    ~LoopbackSniffer() {
        if (fd_ >= 0) close(fd_);
    }
    LoopbackSniffer(const LoopbackSniffer&) = delete;
    LoopbackSniffer& operator=(const LoopbackSniffer&) = delete;

    bool open() const { return fd_ >= 0; }

    // Reads datagrams for at most timeoutMs (returns earlier when idle).
    void pump(int timeoutMs) {
        pollfd pfd{fd_, POLLIN, 0};
        int waitMs = timeoutMs;
        while (poll(&pfd, 1, waitMs) > 0) {
            const ssize_t n = recv(fd_, frame_.data(), frame_.size(), 0);
            if (n <= 0) break;
            inspect(static_cast<size_t>(n));
            waitMs = 0;
        }
    }

    long long udpBytes() const { return udpBytes_; }
    long long hits(size_t needle) const { return hits_[needle]; }

  private:
    void inspect(size_t length) {
        if (length < sizeof(iphdr)) return;
        iphdr ip{};
        std::memcpy(&ip, frame_.data(), sizeof(ip));
        const size_t ipBytes = static_cast<size_t>(ip.ihl) * 4;
        if (ip.protocol != IPPROTO_UDP || length < ipBytes + sizeof(udphdr)) return;
        udphdr udp{};
        std::memcpy(&udp, frame_.data() + ipBytes, sizeof(udp));
        const uint32_t port = ntohs(udp.dest);
        if (port < firstPort_ || port >= firstPort_ + kPortsPerDomain) return;
        const size_t payloadAt = ipBytes + sizeof(udphdr);
        const std::string_view payload(reinterpret_cast<const char*>(frame_.data()) + payloadAt,
                                       length - payloadAt);
        udpBytes_ += static_cast<long long>(payload.size());
        for (size_t i = 0; i < needles_.size(); ++i) {
            if (payload.find(needles_[i]) != std::string_view::npos) ++hits_[i];
        }
    }

    uint32_t firstPort_;
    std::vector<std::string> needles_;
    std::vector<long long> hits_;
    std::vector<uint8_t> frame_;
    int fd_ = -1;
    long long udpBytes_ = 0;
};

}  // namespace canopy::security_test
