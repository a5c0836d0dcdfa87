// A child process for the multi-process DDS tests: spawned with
// posix_spawn, stdout/stderr in files, reaped with a bounded wait, killed
// if the test ends first.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "dds_test_util.h"

extern char** environ;

namespace canopy::dds::test {

inline std::string readFile(const std::filesystem::path& path) {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

// A child process with stdout and stderr in files.
class Child {
  public:
    static std::optional<Child> spawn(const std::vector<std::string>& args,
                                      const std::filesystem::path& logDir) {
        Child child;
        child.stdout_ = logDir / "stdout.txt";
        child.stderr_ = logDir / "stderr.txt";
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, child.stdout_.c_str(),
                                         O_WRONLY | O_CREAT | O_TRUNC, 0644);
        posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, child.stderr_.c_str(),
                                         O_WRONLY | O_CREAT | O_TRUNC, 0644);
        std::vector<char*> argv;
        argv.reserve(args.size() + 1);
        for (const std::string& arg : args) {
            // posix_spawn takes char* const[] but does not modify the strings.
            argv.push_back(const_cast<char*>(arg.c_str()));
        }
        argv.push_back(nullptr);
        const int rc = posix_spawn(&child.pid_, argv[0], &actions, nullptr, argv.data(), environ);
        posix_spawn_file_actions_destroy(&actions);
        return rc == 0 ? std::optional<Child>(std::move(child)) : std::nullopt;
    }

    Child(Child&& other) noexcept
        : pid_(std::exchange(other.pid_, 0)),
          stdout_(std::move(other.stdout_)),
          stderr_(std::move(other.stderr_)) {}
    Child(const Child&) = delete;
    Child& operator=(const Child&) = delete;
    Child& operator=(Child&&) = delete;
    ~Child() {
        if (pid_ > 0) {  // a test failed half-way: do not leave it running
            kill(pid_, SIGKILL);
            waitpid(pid_, nullptr, 0);
        }
    }

    // Exit status if the child has ended (reaps it), nothing if still running.
    std::optional<int> poll() {
        int status = 0;
        if (pid_ <= 0 || waitpid(pid_, &status, WNOHANG) != pid_) {
            return exitCode_;
        }
        reaped(status);
        return exitCode_;
    }

    std::optional<int> waitExit(int64_t timeoutNs) {
        waitUntil([&] { return poll().has_value(); }, timeoutNs);
        return poll();
    }

    // Only while running: pid 0 (reaped or moved from) would signal our own group.
    void signal(int number) const {
        if (pid_ > 0) {
            kill(pid_, number);
        }
    }
    // SIGSTOP, returning true once every thread of the child has stopped
    // (the group stop is complete). False if it ended instead (then reaped).
    bool stop() {
        int status = 0;
        if (pid_ <= 0 || kill(pid_, SIGSTOP) != 0 || waitpid(pid_, &status, WUNTRACED) != pid_) {
            return false;
        }
        if (WIFSTOPPED(status)) {
            return true;
        }
        reaped(status);
        return false;
    }
    std::string out() const { return readFile(stdout_); }
    std::string err() const { return readFile(stderr_); }

  private:
    Child() = default;
    // waitpid reported the end: keep the exit code, forget the pid.
    void reaped(int status) {
        pid_ = 0;
        exitCode_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    pid_t pid_ = 0;
    std::optional<int> exitCode_;
    std::filesystem::path stdout_;
    std::filesystem::path stderr_;
};

}  // namespace canopy::dds::test
