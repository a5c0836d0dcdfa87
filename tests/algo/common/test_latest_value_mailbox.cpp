// LatestValueMailbox: the supervisor -> capture-thread hand-off of camera
// settings. Single-threaded semantics, then a writer and a reader racing
// (run under TSan too): the reader only ever sees whole, posted values.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "canopy/common/latest_value_mailbox.h"

namespace canopy {
namespace {

struct Pair {
    int64_t a = 0;
    int64_t b = 0;  // always -a when posted: a torn read would break it
};

TEST(LatestValueMailbox, EmptyUntilPostedThenOnlyOnce) {
    LatestValueMailbox<Pair> sut;
    Pair out{7, 7};

    EXPECT_FALSE(sut.take(out));
    sut.post({1, -1});
    EXPECT_TRUE(sut.take(out));
    EXPECT_FALSE(sut.take(out));

    EXPECT_EQ(out.a, 1);
}

TEST(LatestValueMailbox, KeepsOnlyTheNewest) {
    LatestValueMailbox<Pair> sut;
    constexpr int kPosts = 5;
    for (int i = 1; i <= kPosts; ++i) sut.post({i, -i});
    Pair out;

    ASSERT_TRUE(sut.take(out));

    EXPECT_EQ(out.a, kPosts);
    EXPECT_FALSE(sut.take(out));
}

TEST(LatestValueMailbox, ConcurrentWriterAndReaderSeeWholeIncreasingValues) {
    LatestValueMailbox<Pair> sut;
    constexpr int64_t kPosts = 20'000;
    std::atomic<bool> done{false};
    std::thread writer([&] {
        for (int64_t i = 1; i <= kPosts; ++i) sut.post({i, -i});
        done.store(true, std::memory_order_release);
    });
    int64_t last = 0;
    bool torn = false;
    bool backwards = false;
    Pair out;
    for (;;) {
        const bool finished = done.load(std::memory_order_acquire);
        if (sut.take(out)) {
            torn = torn || out.b != -out.a;
            backwards = backwards || out.a <= last;
            last = out.a;
        } else if (finished) {
            break;  // the writer's last post happened before `done`: nothing left
        }
    }
    writer.join();

    EXPECT_FALSE(torn);
    EXPECT_FALSE(backwards);
    EXPECT_EQ(last, kPosts);  // the final value is never lost
}

}  // namespace
}  // namespace canopy
