// SPDX-License-Identifier: Apache-2.0
// The consumer client against publishers that lie: hostile segments made by
// a fake publisher process, and a real reliad that hangs (SIGSTOP). A reader
// must never crash, hang, or take a frame from a dead or hung publisher.
#include "child_process.hpp"
#include "fake_publisher.hpp"
#include "relia/relia_client.h"

#include <gtest/gtest.h>

#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>

namespace {

using namespace std::chrono_literals;
using relia::test::FakePublisher;
using relia::test::header_of;
using relia::test::kSegmentSize;
using relia::test::segment_path;

std::string segment_name(const char* what) { return "relia-client-test-" + std::to_string(getpid()) + "-" + what; }

// Runs `read` on a thread and fails (instead of hanging the suite) if it
// does not return within a second.
int bounded(const std::function<int()>& read)
{
    std::atomic<int> result{-1};
    std::atomic<bool> done{false};
    std::thread reader([&] {
        result = read();
        done = true;
    });
    const auto until = std::chrono::steady_clock::now() + 1s;
    while (!done && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(1ms);
    if (!done) {
        ADD_FAILURE() << "the read did not return within 1 s";
        reader.detach();  // the process ends with the test binary
        return -1;
    }
    reader.join();
    return result;
}

TEST(HostileSegment, ASpinningSourceSequenceOrAWrongLatestFrameNeverHangsAReader)
{
    const std::string name = segment_name("spin");
    FakePublisher publisher(name, [](unsigned char* map) {
        relia_header* h = header_of(map);
        h->source_count = 1;
        h->sources[0].sequence = 1;  // odd forever: "being written"
        h->latest_frame = 3;         // but slot 3 holds another frame number
    });
    ASSERT_TRUE(publisher.started());
    relia_client client;
    ASSERT_EQ(relia_open(&client, name.c_str()), RELIA_OK);
    relia_source_status status;
    EXPECT_NE(bounded([&] { return relia_read_source(&client, 0, &status); }), RELIA_OK);
    relia_frame frame;
    EXPECT_EQ(bounded([&] { return relia_read_latest(&client, &frame); }), RELIA_NO_FRAME);
    relia_close(&client);
}

TEST(HostileSegment, SizesThatDoNotFitAreRefusedAtAttach)
{
    for (const auto& [what, spoil] : std::vector<std::pair<std::string, std::function<void(unsigned char*)>>>{
             {"no-slots", [](unsigned char* map) { header_of(map)->slot_count = 0; }},
             {"huge-header", [](unsigned char* map) { header_of(map)->header_size = 0x7fffffff; }},
             {"huge-slots", [](unsigned char* map) { header_of(map)->slot_size = 0x7fffffff; }},
             {"frame-rate", [](unsigned char* map) { header_of(map)->frame_rate = 0.0f; }},
         }) {
        const std::string name = segment_name(what.c_str());
        FakePublisher publisher(name, spoil);
        ASSERT_TRUE(publisher.started()) << what;
        relia_client client;
        EXPECT_EQ(relia_open(&client, name.c_str()), RELIA_INCOMPATIBLE) << what;
        relia_frame frame;
        EXPECT_NE(relia_read_latest(&client, &frame), RELIA_OK) << what;
        relia_close(&client);
    }
}

TEST(HostileSegment, ATruncatedOrWritableSegmentIsRefused)
{
    {
        const std::string name = segment_name("truncated");
        FakePublisher publisher(
            name, [](unsigned char*) {}, sizeof(relia_header) + 8);
        ASSERT_TRUE(publisher.started());
        relia_client client;
        EXPECT_EQ(relia_open(&client, name.c_str()), RELIA_INCOMPATIBLE);
        relia_close(&client);
    }
    {
        // Anyone may write it: anyone may forge poses in it.
        const std::string name = segment_name("writable");
        FakePublisher publisher(
            name, [](unsigned char*) {}, kSegmentSize, 0666);
        ASSERT_TRUE(publisher.started());
        relia_client client;
        EXPECT_EQ(relia_open(&client, name.c_str()), RELIA_INCOMPATIBLE);
        relia_close(&client);
    }
}

// Another local user's segment under the name: not believed. (Needs root to
// give the segment to another user; skipped otherwise.)
TEST(HostileSegment, ASegmentOfAnotherUserIsNotBelieved)
{
    if (geteuid() != 0) GTEST_SKIP() << "needs root to create a segment owned by another user";
    const std::string name = segment_name("foreign");
    FakePublisher publisher(name, [](unsigned char*) {});
    ASSERT_TRUE(publisher.started());
    ASSERT_EQ(chown(segment_path(name).c_str(), 4242, 4242), 0);
    relia_client client;
    EXPECT_EQ(relia_open(&client, name.c_str()), RELIA_UNTRUSTED);
    relia_frame frame;
    EXPECT_EQ(relia_read_latest(&client, &frame), RELIA_UNTRUSTED);
    relia_close(&client);
}

// A segment forged by its trusted owner names another process as its
// publisher: `relia calibrate` (often run by root) used to send SIGUSR1 to
// whatever pid it named. It signals only a process that holds the segment
// open and runs as its owner.
TEST(HostileSegment, CalibrateSignalsNoProcessButThePublisher)
{
    relia::test::ChildProcess bystander({"/bin/sleep", "30"});
    ASSERT_TRUE(bystander.started());
    const pid_t target = bystander.pid();
    const std::string name = segment_name("forged-pid");
    FakePublisher publisher(name, [target](unsigned char* map) { header_of(map)->publisher_pid = target; });
    ASSERT_TRUE(publisher.started());
    const std::string output = ::testing::TempDir() + "/" + name + ".txt";
    std::filesystem::remove(output);
    relia::test::ChildProcess tool({RELIA_PATH, "calibrate", "--name", name, "--delay", "0"}, {}, output);
    EXPECT_EQ(tool.wait(10s), std::optional<int>(1));
    std::ifstream in(output);
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    EXPECT_NE(text.find("not signalling pid " + std::to_string(target) +
                        ", named by the segment: it does not publish the segment"),
              std::string::npos)
        << text;
    EXPECT_FALSE(bystander.wait(100ms)) << "the bystander was signalled (SIGUSR1 ends a sleep)";
    std::filesystem::remove(output);
}

TEST(HostileSegment, AFifoUnderTheNameDoesNotHangOpen)
{
    const std::string name = segment_name("fifo");
    const std::string path = segment_path(name);
    ASSERT_EQ(mkfifo(path.c_str(), 0600), 0);
    relia_client client;
    EXPECT_EQ(bounded([&] { return relia_open(&client, name.c_str()); }), RELIA_INCOMPATIBLE);
    relia_close(&client);
    unlink(path.c_str());
}

// A real reliad stopped for a second: no reader may get an OK frame that is
// more than 200 ms old while it is stopped, however often it re-attaches.
TEST(HungDaemon, NoStaleFrameIsEverOk)
{
    const std::string name = segment_name("hung");
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / name;
    std::filesystem::create_directories(dir);
    std::ofstream(dir / "reliad.toml") << "[output]\nname = \"" << name
                                       << "\"\n[realtime]\nenabled = false\n[sources.replay]\ndriver = \"replay\"\n"
                                       << "[roles.head]\nsource = \"replay\"\n";
    relia::test::ChildProcess daemon({RELIAD_PATH, "--config", (dir / "reliad.toml").string()}, {},
                                     (dir / "reliad.log").string());
    relia_client client;
    relia_open(&client, name.c_str());
    relia_frame frame;
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (relia_read_latest(&client, &frame) != RELIA_OK && std::chrono::steady_clock::now() < until)
        std::this_thread::sleep_for(1ms);
    ASSERT_EQ(relia_read_latest(&client, &frame), RELIA_OK);

    daemon.signal(SIGSTOP);
    long stale_ok = 0, dead = 0;
    const auto stopped_until = std::chrono::steady_clock::now() + 1s;
    while (std::chrono::steady_clock::now() < stopped_until) {
        const int state = relia_read_latest(&client, &frame);
        if (state == RELIA_OK && relia_now_ns() - frame.publish_time_ns > 200'000'000) ++stale_ok;
        dead += state == RELIA_DEAD;
        std::this_thread::sleep_for(200us);
    }
    daemon.signal(SIGCONT);
    EXPECT_EQ(stale_ok, 0) << "OK frames from a hung publisher";
    EXPECT_GT(dead, 0);
    // And it recovers once the daemon runs again.
    const auto back = std::chrono::steady_clock::now() + 2s;
    int state = RELIA_DEAD;
    while ((state = relia_read_latest(&client, &frame)) != RELIA_OK && std::chrono::steady_clock::now() < back)
        std::this_thread::sleep_for(1ms);
    EXPECT_EQ(state, RELIA_OK);
    relia_close(&client);
    // A clean stop, so that the test leaves no segment behind (kill -9 would).
    daemon.signal(SIGTERM);
    EXPECT_EQ(daemon.wait(5s), std::optional<int>(0));
    EXPECT_FALSE(std::filesystem::exists(segment_path(name))) << "the test left its segment behind";
    std::filesystem::remove_all(dir);
}

}  // namespace
