// relia watch's screen when the daemon dies between reading the frame and
// reading the sources: the client detaches midway, and the screen must still
// be drawn from what was read (it dereferenced the detached header before).
#include "watch_screen.hpp"
#include "fake_publisher.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

namespace {

TEST(WatchScreen, ADaemonThatDiesMidScreenDoesNotCrashIt)
{
    const std::string name = "relia-watch-test-" + std::to_string(getpid());
    relia::test::FakePublisher publisher(name, [](unsigned char* map) {
        relia::test::publish_one_frame(map);
        relia::test::header_of(map)->source_count = 1;
    });
    ASSERT_TRUE(publisher.started());
    relia_client client;
    ASSERT_EQ(relia_open(&client, name.c_str()), RELIA_OK);
    relia_frame frame;
    ASSERT_EQ(relia_read_latest(&client, &frame), RELIA_OK);
    publisher.die();  // now reading the sources finds it gone and detaches
    const std::string screen = relia::cli::watch_screen(client, frame, 60.0, 1.0);
    EXPECT_EQ(client.header, nullptr) << "the sources read detached the client";
    EXPECT_NE(screen.find("frame 1 "), std::string::npos) << screen;
    relia_close(&client);
}

}  // namespace
