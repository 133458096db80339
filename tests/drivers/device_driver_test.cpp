// SPDX-License-Identifier: Apache-2.0
// DeviceDriver's state machine against a scripted device, the CAN driver
// through a socketpair behind the real socket Link, and device recordings.
#include "fake_link.hpp"
#include "report_builders.hpp"

#include "relia/drivers/can/can_link.hpp"
#include "relia/drivers/can/can_tracker.hpp"
#include "relia/drivers/device_driver.hpp"
#include "relia/drivers/device_recording.hpp"
#include "relia/drivers/devices.hpp"

#include <gtest/gtest.h>

#include <sys/socket.h>

#include <filesystem>
#include <fstream>
#include <thread>

namespace relia::drivers {
namespace {

using namespace std::chrono_literals;

Placement hands_on_sensors_0_and_1()
{
    Placement placement;
    placement.sensor_of_role[static_cast<int>(TrackerRole::LeftHand)] = 0;
    placement.sensor_of_role[static_cast<int>(TrackerRole::RightHand)] = 1;
    return placement;
}

constexpr std::uint8_t kBothHands = 0b110;

std::vector<std::uint8_t> hydra_at(std::uint8_t sequence)
{
    return test::hydra_report(sequence, {100, 0, -200}, {-100, 0, -200});  // above the base
}

DeviceDriver hydra_driver(const std::shared_ptr<test::FakeDevice>& device, const DriverTimings& timings = {})
{
    return DeviceDriver("hydra", std::make_unique<hydra::HydraProtocol>(), test::fake_connector(device),
                        hands_on_sensors_0_and_1(), timings);
}

// Polls until a frame comes or `limit` passes.
PollResult poll_for(DeviceDriver& driver, TrackerFrame& frame, std::chrono::milliseconds limit = 2000ms)
{
    const auto give_up = std::chrono::steady_clock::now() + limit;
    PollResult result = PollResult::Timeout;
    while (std::chrono::steady_clock::now() < give_up)
        if ((result = driver.poll(frame, 10ms)) != PollResult::Timeout) return result;
    return result;
}

TEST(DeviceDriver, ConnectsStartsStreamsAndRestoresTheDeviceOnExit)
{
    auto device = std::make_shared<test::FakeDevice>();
    {
        DeviceDriver driver = hydra_driver(device);
        EXPECT_EQ(driver.status().state, DeviceState::Lost);
        TrackerFrame frame;
        EXPECT_EQ(driver.poll(frame, 5ms), PollResult::Timeout);
        EXPECT_EQ(driver.phase(), DeviceDriver::Phase::Starting);
        ASSERT_EQ(device->features_set.size(), 1u);  // motion mode
        EXPECT_EQ(device->features_set[0][9], 0x03);
        device->push(hydra_at(1));
        ASSERT_EQ(poll_for(driver, frame), PollResult::Frame);
        EXPECT_EQ(driver.phase(), DeviceDriver::Phase::Streaming);
        EXPECT_EQ(driver.status().state, DeviceState::Connected);
        EXPECT_EQ(frame.validity_mask(), kBothHands);
        EXPECT_NEAR(frame[TrackerRole::LeftHand].pose.position.x(), 0.1f, 1e-4f);
    }
    ASSERT_EQ(device->features_set.size(), 2u);
    EXPECT_EQ(device->features_set[1][89], 0x05);  // gamepad mode again
}

TEST(DeviceDriver, UnplugMarksTrackersLostAndReconnectResumes)
{
    auto device = std::make_shared<test::FakeDevice>();
    DriverTimings timings;
    timings.retry_interval = 20ms;
    DeviceDriver driver = hydra_driver(device, timings);
    TrackerFrame frame;
    device->push(hydra_at(1));
    ASSERT_EQ(poll_for(driver, frame), PollResult::Frame);
    EXPECT_EQ(frame.validity_mask(), kBothHands);

    device->unplugged = true;
    ASSERT_EQ(poll_for(driver, frame), PollResult::Frame);
    EXPECT_EQ(frame.validity_mask(), 0u) << "lost, not frozen";
    EXPECT_EQ(driver.status().state, DeviceState::Lost);
    EXPECT_NE(driver.status().message.find("unplugged"), std::string::npos) << driver.status().message;
    EXPECT_EQ(poll_for(driver, frame, 100ms), PollResult::Timeout);
    EXPECT_NE(driver.status().message.find("not connected"), std::string::npos) << driver.status().message;

    {
        std::lock_guard lock(device->mutex);
        device->unplugged = false;
        device->pending.push_back(hydra_at(200));  // a new session: no gap against the old one
    }
    ASSERT_EQ(poll_for(driver, frame), PollResult::Frame);
    EXPECT_EQ(frame.validity_mask(), kBothHands);
    EXPECT_EQ(device->opens, 2);
    EXPECT_EQ(device->features_set.size(), 2u);  // motion mode sent again
    EXPECT_EQ(driver.status().state, DeviceState::Connected);
}

TEST(DeviceDriver, SilenceMarksTrackersInvalidThenRestartsTheDevice)
{
    auto device = std::make_shared<test::FakeDevice>();
    DriverTimings timings;
    timings.stale_after = 30ms;
    timings.silent_after = 120ms;
    DeviceDriver driver = hydra_driver(device, timings);
    TrackerFrame frame;
    device->push(hydra_at(1));
    ASSERT_EQ(poll_for(driver, frame), PollResult::Frame);
    ASSERT_EQ(poll_for(driver, frame), PollResult::Frame);  // the stale frame
    EXPECT_EQ(frame.validity_mask(), 0u);
    EXPECT_EQ(poll_for(driver, frame, 300ms), PollResult::Timeout);  // once, not every poll
    EXPECT_EQ(driver.phase(), DeviceDriver::Phase::Starting);
    EXPECT_NE(driver.status().message.find("stopped sending"), std::string::npos) << driver.status().message;
    EXPECT_EQ(device->features_set.size(), 2u);  // motion mode re-sent
}

// --- CAN through a socketpair behind the real socket Link ------------------

TEST(CanDriver, StreamsFromASeqpacketSocketAndSeesThePeerGo)
{
    int fds[2];
    ASSERT_EQ(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, fds), 0);
    UniqueFd bus(fds[0]);
    auto driver_end = std::make_shared<UniqueFd>(fds[1]);
    Placement placement;
    placement.sensor_of_role = {0, 1, 2, -1};
    Connector connector = [driver_end]() {
        if (!*driver_end) return Connection{nullptr, {DeviceState::Lost, "gone"}};
        return Connection{std::make_unique<can::CanSocketLink>(std::move(*driver_end), "socketpair"), {}};
    };
    DeviceDriver driver("can", std::make_unique<can_tracker::CanTrackerProtocol>(0x300, 2), connector, placement);
    for (int tracker = 0; tracker < 3; ++tracker) {
        can_tracker::Sample sample;
        sample.tracker = tracker;
        sample.sequence = 1;
        sample.pose.position = {0.1f * tracker, 1.5f, 0};
        for (const can_frame& f : can_tracker::encode(sample))
            ASSERT_EQ(send(bus.get(), &f, sizeof f, 0), static_cast<ssize_t>(sizeof f));
    }
    TrackerFrame frame;
    ASSERT_EQ(poll_for(driver, frame), PollResult::Frame);
    EXPECT_EQ(frame.validity_mask(), 0b111);
    EXPECT_NEAR(frame[TrackerRole::RightHand].pose.position.x(), 0.2f, 1e-3f);
    EXPECT_EQ(driver.status().state, DeviceState::Connected);
    bus.reset();  // the bus goes away
    ASSERT_EQ(poll_for(driver, frame), PollResult::Frame);
    EXPECT_EQ(frame.validity_mask(), 0u);
    EXPECT_EQ(driver.status().state, DeviceState::Lost);
}

TEST(CanDriver, RealSocketCanSetupErrorsSayWhatToDo)
{
    const Connection connection = can::connect_socketcan("relia-test0");
    ASSERT_EQ(connection.link, nullptr);
    const std::string& message = connection.status.message;
    // This machine's kernel may or may not have AF_CAN; either way the message says what to do.
    const bool no_af_can = message.find("this kernel has no SocketCAN") != std::string::npos &&
                           message.find("modprobe can-raw") != std::string::npos;
    const bool no_interface = message.find("no CAN interface \"relia-test0\"") != std::string::npos &&
                              message.find("ip link set relia-test0 up type can") != std::string::npos;
    EXPECT_TRUE(no_af_can || no_interface) << message;
    EXPECT_EQ(can::connect_socketcan("").status.state, DeviceState::Error);
}

// --- Device recordings -----------------------------------------------------

class DeviceRecordingTest : public ::testing::Test {
protected:
    std::filesystem::path file(const std::string& name) const
    {
        return std::filesystem::path(::testing::TempDir()) / (std::to_string(getpid()) + "-" + name);
    }
};

TEST_F(DeviceRecordingTest, RecordedSessionReplaysThroughTheDriver)
{
    // Record a session as `relia record-device` does: the driver's tap.
    const std::filesystem::path path = file("hydra.rdev");
    auto device = std::make_shared<test::FakeDevice>();
    for (int s = 1; s <= 5; ++s) device->push(hydra_at(static_cast<std::uint8_t>(s)));
    device->push(test::hydra_report(7, {0, 0, 0, 0, 0, 0, 0}, {}));  // a gap and a bad quaternion
    {
        Result<DeviceRecordingWriter> writer = DeviceRecordingWriter::create(path, "hydra");
        ASSERT_TRUE(writer) << writer.error().message;
        DeviceDriver driver = hydra_driver(device);
        driver.set_tap([&](std::span<const std::uint8_t> m, std::int64_t t) { writer->add(m, t); });
        TrackerFrame frame;
        for (int i = 0; i < 6; ++i) ASSERT_EQ(poll_for(driver, frame), PollResult::Frame);
        ASSERT_TRUE(writer->close());
        EXPECT_EQ(writer->count(), 6u);
    }
    // Replay it: the same frames come out, then the session ends.
    DeviceOptions options;
    options.kind = DeviceKind::Hydra;
    options.placement = hands_on_sensors_0_and_1();
    options.recording = path;
    options.recording_paced = false;
    Result<std::unique_ptr<DeviceDriver>> replayed = make_device_driver("hydra", options);
    ASSERT_TRUE(replayed) << replayed.error().message;
    TrackerFrame frame;
    std::vector<std::uint8_t> masks;
    while (poll_for(**replayed, frame) == PollResult::Frame) masks.push_back(frame.validity_mask());
    EXPECT_EQ(masks, (std::vector<std::uint8_t>{kBothHands, kBothHands, kBothHands, kBothHands, kBothHands, 0}));
    EXPECT_EQ((*replayed)->status().state, DeviceState::Finished);

    options.kind = DeviceKind::Latus;
    EXPECT_EQ(make_device_driver("latus", options).error().message,
              path.string() + ": records a \"hydra\" device, not a \"latus\"");
}

TEST_F(DeviceRecordingTest, CandumpLogsAreCanRecordings)
{
    const Result<DeviceRecording> recording = parse_device_recording(
        "(1702450000.000100) can0 300#0a000b000c000100\n(1702450000.000200) can0 1FFFFFFF#\n", "log");
    ASSERT_TRUE(recording) << recording.error().message;
    EXPECT_EQ(recording->device, "can");
    ASSERT_EQ(recording->messages.size(), 2u);
    can_frame frame;
    ASSERT_EQ(recording->messages[0].bytes.size(), sizeof frame);
    std::memcpy(&frame, recording->messages[0].bytes.data(), sizeof frame);
    EXPECT_EQ(frame.can_id, 0x300u);
    EXPECT_EQ(frame.len, 8);
    EXPECT_EQ(frame.data[6], 1);
    std::memcpy(&frame, recording->messages[1].bytes.data(), sizeof frame);
    EXPECT_EQ(frame.can_id, 0x1FFFFFFFu | CAN_EFF_FLAG);
}

TEST_F(DeviceRecordingTest, BadFilesSayWhereAndWhy)
{
    EXPECT_EQ(parse_device_recording("# relia device recording 2\n", "x.rdev").error().message,
              "x.rdev:1: recording format 2 is newer than this Relia reads (1); update Relia");
    EXPECT_EQ(parse_device_recording("# device hydra\n(1.000001) 0g\n", "x.rdev").error().message,
              "x.rdev:2: expected hex bytes or a candump frame (IFACE ID#DATA) after the time");
    EXPECT_EQ(parse_device_recording("# device hydra\n1.0 00\n", "x.rdev").error().message,
              "x.rdev:2: expected a time such as (1702450000.123456), got \"1.0\"");
    // Found by the fuzzer: a time whose microseconds overflow 64 bits.
    EXPECT_EQ(parse_device_recording("# device hydra\n(176500000000000.008000) 00\n", "x.rdev").error().message,
              "x.rdev:2: expected a time such as (1702450000.123456), got \"(176500000000000.008000)\"");
    EXPECT_EQ(parse_device_recording("# device hydra\n(2.000000) 00\n(1.000000) 00\n", "x.rdev").error().message,
              "x.rdev:3: time goes backwards");
    EXPECT_EQ(parse_device_recording("(1.000000) 00\n", "x.rdev").error().message,
              "x.rdev: no '# device NAME' line: which device sent this?");
    EXPECT_FALSE(read_device_recording(file("missing.rdev")));
}

// The device table is in DeviceKind order: every kind finds itself by name.
TEST(DeviceTable, EveryKindFindsItselfByItsName)
{
    for (DeviceKind kind : kDeviceKinds) {
        const auto found = device_kind_named(device_kind_name(kind));
        ASSERT_TRUE(found.has_value());
        EXPECT_EQ(*found, kind) << device_kind_name(kind);
    }
}

}  // namespace
}  // namespace relia::drivers
