// SPDX-License-Identifier: Apache-2.0
// relia watch's screen when the daemon dies between reading the frame and
// reading the sources: the client detaches midway, and the screen must still
// be drawn from what was read (it dereferenced the detached header before).
#include "watch_screen.hpp"
#include "fake_publisher.hpp"
#include "relia/core/skeleton.hpp"
#include "skeleton_view.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>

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

// Samples reliad refused show, by role and cause, with a warning; none, no line.
TEST(WatchScreen, RefusedSamplesAreShownWithTheirCause)
{
    const std::string name = "relia-watch-refusals-" + std::to_string(getpid());
    relia::test::FakePublisher publisher(name, [](unsigned char* map) {
        relia::test::publish_one_frame(map);
        relia::test::header_of(map)->refused[0][RELIA_REFUSED_TOO_FAR] = 7;
        relia::test::header_of(map)->refused[2][RELIA_REFUSED_NOT_FINITE] = 2;
    });
    ASSERT_TRUE(publisher.started());
    relia_client client;
    ASSERT_EQ(relia_open(&client, name.c_str()), RELIA_OK);
    relia_frame frame;
    ASSERT_EQ(relia_read_latest(&client, &frame), RELIA_OK);
    const std::string screen = relia::cli::watch_screen(client, frame, 60.0, 1.0);
    EXPECT_NE(screen.find("WARNING: samples refused: head 7 too far, right_hand 2 not finite"), std::string::npos)
        << screen;
    relia_close(&client);

    const std::string clean_name = name + "-none";
    relia::test::FakePublisher clean(clean_name, [](unsigned char* map) { relia::test::publish_one_frame(map); });
    ASSERT_TRUE(clean.started());
    ASSERT_EQ(relia_open(&client, clean_name.c_str()), RELIA_OK);
    ASSERT_EQ(relia_read_latest(&client, &frame), RELIA_OK);
    EXPECT_EQ(relia::cli::watch_screen(client, frame, 60.0, 1.0).find("refused"), std::string::npos);
    relia_close(&client);
}

}  // namespace

TEST(SkeletonView, DrawsAStandingBodyFromTheFrontAndTheSide)
{
    using namespace relia;
    // A T-pose standing at (0.3, 0, -0.5): from the front the arms span
    // the view; from the side the body is a narrow column.
    LocalPose pose = LocalPose::rest(Eigen::Vector3f(0.3f, 0.95f, -0.5f));
    const GlobalPose global = Skeleton().forward(pose);
    relia_frame frame{};
    for (int j = 0; j < kJointCount; ++j)
        for (int k = 0; k < 3; ++k) frame.positions[j][k] = global.positions[j][k];
    const std::vector<std::string> rows = relia::cli::skeleton_view(frame, 16, 12);
    ASSERT_EQ(rows.size(), 13u);  // a label and 12 rows
    EXPECT_NE(rows[0].find("front"), std::string::npos);
    // Each row: 16 cells, " | ", 16 cells; a cell is a space or a 3-byte braille character.
    const auto cells = [](const std::string& half) {
        std::vector<bool> inked;
        for (std::size_t i = 0; i < half.size();) {
            inked.push_back(half[i] != ' ');
            i += half[i] == ' ' ? 1 : 3;
        }
        return inked;
    };
    int front_widest = 0, side_widest = 0, inked_rows = 0;
    for (std::size_t r = 1; r < rows.size(); ++r) {
        const auto bar = rows[r].find(" | ");
        ASSERT_NE(bar, std::string::npos);
        const auto front = cells(rows[r].substr(0, bar)), side = cells(rows[r].substr(bar + 3));
        ASSERT_EQ(front.size(), 16u);
        ASSERT_EQ(side.size(), 16u);
        front_widest = std::max(front_widest, static_cast<int>(std::count(front.begin(), front.end(), true)));
        side_widest = std::max(side_widest, static_cast<int>(std::count(side.begin(), side.end(), true)));
        inked_rows += std::count(front.begin(), front.end(), true) > 0;
    }
    EXPECT_GE(front_widest, 12);  // the arms, 1.6 m of view across 16 cells
    EXPECT_LE(side_widest, 4);
    EXPECT_GE(inked_rows, 9);                                              // feet to head: about 1.5 m of the 2 m
    for (const std::string& row : rows) std::printf("%s\n", row.c_str());  // what a person sees, in the log
}
