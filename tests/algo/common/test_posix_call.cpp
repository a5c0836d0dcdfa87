// posixCall (canopy/common/posix_call.h) on real calls: a success, an errno
// failure (close(-1) -> EBADF), the error-number convention of pthread_*, an
// outcome errno, and EINTR retried or reported. EINTR is made deterministic:
// SIGUSR1 is raised while blocked, and ppoll's own signal mask unblocks it,
// so the first ppoll is interrupted and a repeat is not.
#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <ctime>

#include <gtest/gtest.h>

#include "canopy/common/posix_call.h"

namespace canopy {
namespace {

constexpr int kBadFd = -1;
constexpr PosixCall kOpen{.name = "open"};
constexpr PosixCall kClose{.name = "close"};
constexpr PosixCall kSigmask{.name = "pthread_sigmask", .failure = PosixFailure::kReturnsErrno};
constexpr PosixCall kRead{.name = "read"};
constexpr PosixCall kReadNonBlocking{.name = "read", .outcomeErrnos = {EAGAIN}};
constexpr PosixCall kPpollOnce{.name = "ppoll"};
constexpr PosixCall kPpollRetrying{.name = "ppoll", .retryEintr = true};

TEST(PosixCall, SuccessCarriesTheValueAndNoErrno) {
    const auto opened = posixCall(kOpen, ::open, "/dev/null", O_RDONLY | O_CLOEXEC);
    ASSERT_TRUE(opened.ok());
    EXPECT_GE(opened.value(), 0);
    EXPECT_EQ(opened.errnum(), 0);

    const auto sut = posixCall(kClose, ::close, opened.value());

    EXPECT_TRUE(sut.ok());
    EXPECT_EQ(sut.value(), 0);
    EXPECT_TRUE(sut.toStatus().ok());
}

TEST(PosixCall, MinusOneBecomesAnErrorNamingTheCallAndErrno) {
    const auto sut = posixCall(kClose, ::close, kBadFd);

    EXPECT_FALSE(sut.ok());
    EXPECT_EQ(sut.value(), -1);
    EXPECT_EQ(sut.errnum(), EBADF);
    EXPECT_STREQ(sut.call(), "close");
    EXPECT_EQ(sut.error().message, "close: Bad file descriptor");
    const Result<int> asResult = sut.toResult();
    ASSERT_FALSE(asResult.ok());
    EXPECT_EQ(asResult.error().message, "close: Bad file descriptor");
}

TEST(PosixCall, ReturnedErrorNumberIsTheErrno) {
    constexpr int kNoSuchHow = 12345;
    sigset_t none;
    sigemptyset(&none);
    sigset_t old;

    const auto sut = posixCall(kSigmask, ::pthread_sigmask, kNoSuchHow, &none, &old);
    const auto query = posixCall(kSigmask, ::pthread_sigmask, SIG_BLOCK, nullptr, &old);

    EXPECT_FALSE(sut.ok());
    EXPECT_EQ(sut.errnum(), EINVAL);
    EXPECT_EQ(sut.toStatus().error().message, "pthread_sigmask: Invalid argument");
    EXPECT_TRUE(query.ok());
    EXPECT_EQ(query.errnum(), 0);
}

TEST(PosixCall, OutcomeErrnoIsReportedButNotAFailure) {
    std::array<int, 2> fds{};
    ASSERT_EQ(::pipe2(fds.data(), O_NONBLOCK | O_CLOEXEC), 0);
    char byte = 0;

    const auto sut = posixCall(kReadNonBlocking, ::read, fds[0], &byte, sizeof(byte));
    const auto strict = posixCall(kRead, ::read, fds[0], &byte, sizeof(byte));

    EXPECT_TRUE(sut.ok());
    EXPECT_EQ(sut.value(), -1);
    EXPECT_EQ(sut.errnum(), EAGAIN);
    EXPECT_FALSE(strict.ok());
    EXPECT_EQ(strict.errnum(), EAGAIN);
    ::close(fds[0]);
    ::close(fds[1]);
}

// SIGUSR1 blocked and pending; ppoll's mask unblocks it. Restores all at exit.
class PendingSignal : public ::testing::Test {
  protected:
    static void onSignal(int /*signo*/) { ++handled; }

    void SetUp() override {
        handled = 0;
        struct sigaction action {};
        action.sa_handler = &PendingSignal::onSignal;  // no SA_RESTART
        sigemptyset(&action.sa_mask);
        ASSERT_EQ(sigaction(SIGUSR1, &action, &oldAction_), 0);
        sigset_t block;
        sigemptyset(&block);
        sigaddset(&block, SIGUSR1);
        ASSERT_EQ(pthread_sigmask(SIG_BLOCK, &block, &oldMask_), 0);
        unblocked_ = oldMask_;
        sigdelset(&unblocked_, SIGUSR1);
        ASSERT_EQ(::pipe2(fds_.data(), O_CLOEXEC), 0);
        ASSERT_EQ(raise(SIGUSR1), 0);  // pending until ppoll unblocks it
    }

    void TearDown() override {
        ::close(fds_[0]);
        ::close(fds_[1]);
        pthread_sigmask(SIG_SETMASK, &oldMask_, nullptr);
        sigaction(SIGUSR1, &oldAction_, nullptr);
    }

    // One ppoll on the empty pipe that returns at once unless interrupted
    // first; counts its attempts.
    auto pollOnce() {
        return [this] {
            ++attempts;
            pollfd pfd{fds_[0], POLLIN, 0};
            const timespec noWait{};
            return ::ppoll(&pfd, 1, &noWait, &unblocked_);
        };
    }

    static inline std::atomic<int> handled{0};  // lock-free: safe in a handler
    int attempts = 0;

  private:
    std::array<int, 2> fds_{};
    sigset_t oldMask_{};
    sigset_t unblocked_{};
    struct sigaction oldAction_ {};
};

TEST_F(PendingSignal, EintrIsAFailureWithoutRetry) {
    const auto sut = posixCall(kPpollOnce, pollOnce());

    EXPECT_FALSE(sut.ok());
    EXPECT_EQ(sut.errnum(), EINTR);
    EXPECT_EQ(attempts, 1);
    EXPECT_EQ(handled, 1);
}

TEST_F(PendingSignal, EintrIsRetriedUntilTheCallCompletes) {
    const auto sut = posixCall(kPpollRetrying, pollOnce());

    EXPECT_TRUE(sut.ok());
    EXPECT_EQ(sut.value(), 0);  // the repeat ran to its (zero) timeout
    EXPECT_EQ(sut.errnum(), 0);
    EXPECT_EQ(attempts, 2);
    EXPECT_EQ(handled, 1);
}

}  // namespace
}  // namespace canopy
