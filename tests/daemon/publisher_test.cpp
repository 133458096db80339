// SPDX-License-Identifier: Apache-2.0
#include "relia/daemon/publisher.hpp"
#include "relia/core/latest_value.hpp"

#include "fake_publisher.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <optional>

#include <csignal>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace relia::daemon {
namespace {

std::string unique_name()
{
    static int counter = 0;
    return "relia-test-" + std::to_string(getpid()) + "-" + std::to_string(counter++);
}

OutputConfig output_named(const std::string& name, std::uint32_t slots = 8)
{
    OutputConfig output;
    output.name = name;
    output.slots = slots;
    return output;
}

model::BodyFrame frame_at(std::int64_t sample_time_ns)
{
    model::BodyFrame frame;
    frame.body = model::BodyPose::rest();
    frame.sample_time_ns = sample_time_ns;
    frame.body.positions[15][1] = 1.5f;
    return frame;
}

TEST(Publisher, SegmentHasExactlyTheConfiguredMode)
{
    const mode_t old_umask = umask(0077);  // would strip the group bits from open's mode
    Result<Publisher> publisher = Publisher::create(output_named(unique_name()), 60.0, 0b111);
    umask(old_umask);
    ASSERT_TRUE(publisher.ok()) << publisher.error().message;
    struct stat st {};
    ASSERT_EQ(stat(publisher->path().c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 07777, 0640u);
}

TEST(Publisher, UnknownGroupIsAnErrorThatSaysWhatToDo)
{
    OutputConfig output = output_named(unique_name());
    output.group = "no-such-group-relia";
    Result<Publisher> publisher = Publisher::create(output, 60.0, 1);
    ASSERT_FALSE(publisher.ok());
    EXPECT_NE(publisher.error().message.find("output.group 'no-such-group-relia': no such group"), std::string::npos);
    EXPECT_NE(access(relia::test::segment_path(output.name).c_str(), F_OK), 0)
        << "a failed start leaves nothing behind";
}

TEST(Publisher, ClientReadsWhatWasPublished)
{
    const std::string name = unique_name();
    relia_client client;
    EXPECT_EQ(relia_open(&client, name.c_str()), RELIA_NOT_FOUND);
    Result<Publisher> publisher = Publisher::create(output_named(name), 60.0, 0b111);
    ASSERT_TRUE(publisher.ok()) << publisher.error().message;
    publisher->heartbeat(relia_now_ns());
    relia_frame out;
    EXPECT_EQ(relia_read_latest(&client, &out), RELIA_NO_FRAME);  // attaches now; nothing published yet
    EXPECT_EQ(client.epoch, publisher->epoch());
    EXPECT_EQ(client.header->configured_mask, 0b111u);
    EXPECT_EQ(client.header->frame_rate, 60.0f);
    EXPECT_EQ(client.header->publisher_pid, getpid());

    for (int i = 1; i <= 20; ++i) {
        const model::BodyFrame frame = frame_at(i * 1000);
        publisher->publish(frame);
    }
    publisher->heartbeat(relia_now_ns());
    ASSERT_EQ(relia_read_latest(&client, &out), RELIA_OK);
    EXPECT_EQ(out.frame_number, 20u);
    EXPECT_EQ(out.sample_time_ns, 20000);
    EXPECT_EQ(out.checksum, relia_frame_checksum(&out));
    EXPECT_EQ(out.positions[15][1], 1.5f);

    // 8 slots: the newest 7 are safe to read by time, older ones are gone.
    ASSERT_EQ(relia_read_at_or_before(&client, 15500, &out), RELIA_OK);
    EXPECT_EQ(out.frame_number, 15u);
    ASSERT_EQ(relia_read_at_or_before(&client, 14000, &out), RELIA_OK);
    EXPECT_EQ(out.frame_number, 14u);
    EXPECT_EQ(relia_read_at_or_before(&client, 13999, &out), RELIA_NO_FRAME);
    relia_close(&client);
}

TEST(Publisher, ClientSeesTheDaemonGoneAndAHungOne)
{
    const std::string name = unique_name();
    relia_client client;
    relia_frame out;
    {
        Result<Publisher> publisher = Publisher::create(output_named(name), 60.0, 1);
        ASSERT_TRUE(publisher.ok());
        const model::BodyFrame frame = frame_at(1);
        publisher->publish(frame);
        publisher->heartbeat(relia_now_ns());
        ASSERT_EQ(relia_open(&client, name.c_str()), RELIA_OK);
        ASSERT_EQ(relia_read_latest(&client, &out), RELIA_OK);
        // No heartbeat for longer than six periods (100 ms at 60 Hz): hung.
        publisher->heartbeat(relia_now_ns() - 200'000'000);
        EXPECT_EQ(relia_read_latest(&client, &out), RELIA_DEAD);
        publisher->heartbeat(relia_now_ns());
        EXPECT_EQ(relia_read_latest(&client, &out), RELIA_OK) << "re-attaches once it beats again";
    }
    EXPECT_EQ(relia_read_latest(&client, &out), RELIA_DEAD);
    EXPECT_EQ(relia_read_latest(&client, &out), RELIA_NOT_FOUND);
    relia_close(&client);
}

TEST(Publisher, ASecondPublisherOnALiveSegmentIsRefused)
{
    const std::string name = unique_name();
    Result<Publisher> first = Publisher::create(output_named(name), 60.0, 1);
    ASSERT_TRUE(first.ok());
    Result<Publisher> second = Publisher::create(output_named(name), 60.0, 1);
    ASSERT_FALSE(second.ok());
    EXPECT_NE(second.error().message.find("is published by a running reliad"), std::string::npos)
        << second.error().message;
    EXPECT_NE(second.error().message.find("set output.name"), std::string::npos);
}

TEST(Publisher, AStaleSegmentIsReplaced)
{
    const std::string name = unique_name();
    // What a crashed daemon leaves: a segment nobody holds a lock on.
    const int fd = open(relia::test::segment_path(name).c_str(), O_RDWR | O_CREAT | O_EXCL, 0600);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(ftruncate(fd, 100), 0);
    close(fd);
    relia_client client;
    EXPECT_EQ(relia_open(&client, name.c_str()), RELIA_NOT_FOUND) << "too small to be a segment";
    Result<Publisher> publisher = Publisher::create(output_named(name), 60.0, 1);
    ASSERT_TRUE(publisher.ok()) << publisher.error().message;
    publisher->heartbeat(relia_now_ns());
    relia_frame out;
    EXPECT_EQ(relia_read_latest(&client, &out), RELIA_NO_FRAME);
    relia_close(&client);
}

// A publisher whose name now belongs to another segment (its own was removed
// and a new daemon created one) must not unlink the newcomer's when it goes.
TEST(Publisher, GoingAwayNeverRemovesSomeoneElsesSegment)
{
    const std::string name = unique_name();
    auto first = std::make_unique<Result<Publisher>>(Publisher::create(output_named(name), 60.0, 0b111));
    ASSERT_TRUE(*first);
    ASSERT_EQ(unlink(relia::test::segment_path(name).c_str()), 0);  // e.g. an administrator's cleanup
    Result<Publisher> second = Publisher::create(output_named(name), 60.0, 0b111);
    ASSERT_TRUE(second) << second.error().message;
    first.reset();
    struct stat info {};
    EXPECT_EQ(stat(relia::test::segment_path(name).c_str(), &info), 0) << "the second publisher's segment was removed";
}

// A child process that, once told to go, opens `path` and holds a lock of
// `type` on it until it goes (with the holder), as a squatter or a lingering
// reader would; with `wait`, it waits for the lock (F_SETLKW). It is forked
// before any publisher is made: an inherited mapping would keep the
// publisher's lock alive.
class LockHolder {
public:
    LockHolder(const std::string& path, short type, bool wait = false)
    {
        int ready[2], go[2];
        if (pipe(ready) != 0 || pipe(go) != 0) return;
        pid_ = fork();
        if (pid_ == 0) {
            char c = 0;
            if (read(go[0], &c, 1) != 1) _exit(1);
            const int fd = open(path.c_str(), type == F_WRLCK ? O_RDWR : O_RDONLY);
            if (write(ready[1], fd >= 0 ? "o" : "-", 1) != 1) _exit(1);
            struct flock lock {};
            lock.l_type = type;
            lock.l_whence = SEEK_SET;
            const bool locked = fd >= 0 && fcntl(fd, wait ? F_SETLKW : F_SETLK, &lock) == 0;
            if (write(ready[1], locked ? "l" : "-", 1) != 1) _exit(1);
            pause();
            _exit(0);
        }
        close(ready[1]);
        close(go[0]);
        ready_ = ready[0];
        go_ = go[1];
    }
    ~LockHolder()
    {
        if (pid_ > 0) {
            kill(pid_, SIGKILL);
            waitpid(pid_, nullptr, 0);
        }
        for (int fd : {ready_, go_})
            if (fd >= 0) close(fd);
    }
    LockHolder(const LockHolder&) = delete;
    LockHolder& operator=(const LockHolder&) = delete;

    // Opens the file: true once it has.
    bool open_file() { return write(go_, "g", 1) == 1 && next() == 'o'; }
    bool locked() { return next() == 'l'; }  // waits until it is, with `wait`

private:
    char next()
    {
        char c = 0;
        return read(ready_, &c, 1) == 1 ? c : 0;
    }
    pid_t pid_ = -1;
    int ready_ = -1, go_ = -1;
};

// The segment's folder is reliad's user's alone, so a file there that is not
// that user's is never a running reliad, even with a write lock on it: it is
// replaced. (Needs root to give the file to another user.)
TEST(Publisher, AFileOfAnotherUserUnderTheNameIsNeverARunningReliad)
{
    if (geteuid() != 0) GTEST_SKIP() << "needs root to make a file owned by another user";
    const std::string name = unique_name(), path = relia::test::segment_path(name);
    const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_EXCL, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(ftruncate(fd, 4096), 0);
    ASSERT_EQ(fchown(fd, 4242, 4242), 0);
    close(fd);
    std::optional<LockHolder> squatter(std::in_place, path, F_WRLCK);
    ASSERT_TRUE(squatter->open_file() && squatter->locked());
    Result<Publisher> publisher = Publisher::create(output_named(name), 60.0, 1);
    squatter.reset();
    ASSERT_TRUE(publisher.ok()) << publisher.error().message;
    struct stat st {};
    ASSERT_EQ(stat(path.c_str(), &st), 0);
    EXPECT_EQ(st.st_uid, geteuid());
}

// A reader may wait for a read lock on the segment (anyone who can read it
// can), and so hold one the moment the daemon dies: that lock must not pass
// for a live daemon, to a new reliad (which would refuse to start) or to
// other readers.
TEST(Publisher, AReadersLockNeverPassesForALiveDaemon)
{
    const std::string name = unique_name(), path = relia::test::segment_path(name);
    LockHolder reader(path, F_RDLCK, true);
    {
        Result<Publisher> first = Publisher::create(output_named(name), 60.0, 1);
        ASSERT_TRUE(first.ok()) << first.error().message;
        first->heartbeat(relia_now_ns());
        ASSERT_TRUE(reader.open_file());
        // A crash leaves the segment under its name: keep it so, as kill -9 would.
        ASSERT_EQ(link(path.c_str(), (path + ".kept").c_str()), 0);
    }
    ASSERT_TRUE(reader.locked());
    ASSERT_EQ(rename((path + ".kept").c_str(), path.c_str()), 0);
    relia_client client;
    EXPECT_EQ(relia_open(&client, name.c_str()), RELIA_DEAD) << "another reader's lock looked like the daemon's";
    relia_close(&client);
    Result<Publisher> restarted = Publisher::create(output_named(name), 60.0, 1);
    EXPECT_TRUE(restarted.ok()) << restarted.error().message;
}

TEST(LatestValue, ReaderGetsOnlyNewValuesAndTheNewest)
{
    LatestValue<int> slot;
    int out = -1;
    EXPECT_FALSE(slot.take(out));
    slot.publish(1);
    slot.publish(2);
    ASSERT_TRUE(slot.take(out));
    EXPECT_EQ(out, 2);
    EXPECT_FALSE(slot.take(out));
    EXPECT_EQ(out, 2);
    slot.publish(3);
    ASSERT_TRUE(slot.take(out));
    EXPECT_EQ(out, 3);
}

TEST(LatestValue, NeverTornAcrossThreads)
{
    struct Pair {
        std::uint64_t a = 0, b = 0;  // always equal when whole
    };
    LatestValue<Pair> slot;
    std::atomic<bool> done{false};
    std::thread writer([&] {
        for (std::uint64_t i = 1; i <= 2'000'000; ++i) slot.publish({i, i});
        done = true;
    });
    std::uint64_t last = 0, taken = 0;
    Pair pair;
    for (;;) {
        const bool finished = done.load();
        if (!slot.take(pair)) {
            if (finished) break;  // the writer is done and its last value was taken
            continue;
        }
        ASSERT_EQ(pair.a, pair.b);
        ASSERT_GT(pair.a, last);
        last = pair.a;
        ++taken;
    }
    writer.join();
    EXPECT_EQ(last, 2'000'000u);
    EXPECT_GT(taken, 0u);
}

}  // namespace
}  // namespace relia::daemon
