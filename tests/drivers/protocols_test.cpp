// SPDX-License-Identifier: Apache-2.0
// The device parsers, fed byte vectors built from the documented layouts,
// including every corrupt case.
#include "fake_link.hpp"
#include "report_builders.hpp"

#include "relia/drivers/can/can_tracker.hpp"
#include "relia/drivers/hid/hydra.hpp"
#include "relia/drivers/hid/wintracker.hpp"
#include "relia/drivers/placement.hpp"
#include "relia/drivers/usb/latus.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <numbers>

namespace relia::drivers {
namespace {

using test::hydra_report;
using test::RawController;
using test::wintracker_report;

constexpr float kHalf = 0.70710678f;

void expect_near(const Eigen::Vector3f& actual, const Eigen::Vector3f& expected, float tolerance = 1e-4f)
{
    EXPECT_LT((actual - expected).norm(), tolerance) << actual.transpose() << " vs " << expected.transpose();
}

void expect_same_rotation(const Eigen::Quaternionf& a, const Eigen::Quaternionf& b, float tolerance = 1e-3f)
{
    EXPECT_GT(std::abs(a.dot(b)), 1.0f - tolerance) << a.coeffs().transpose() << " vs " << b.coeffs().transpose();
}

// What a protocol writes to the device when it starts it.
std::vector<std::vector<std::uint8_t>> written_by_start(Protocol& protocol)
{
    auto device = std::make_shared<test::FakeDevice>();
    test::FakeLink link(device);
    EXPECT_TRUE(protocol.start(link));
    return device->written;
}

// --- Razer Hydra -----------------------------------------------------------

TEST(Hydra, ParsesBothControllersIntoProjectAxes)
{
    RawController left{100, 200, 300, kHalf, kHalf, 0, 0, 0x05, 255};
    RawController right{-50, 0, 20, kHalf, 0, kHalf, 0, 0, 0};
    const Result<hydra::Report> report = hydra::parse_report(hydra_report(42, left, right));
    ASSERT_TRUE(report) << report.error().message;
    EXPECT_EQ(report->sequence, 42);
    // (p0, p1, p2) -> (p0, -p2, p1), millimetres -> metres.
    expect_near(report->controllers[0].pose.position, {0.1f, -0.3f, 0.2f});
    expect_near(report->controllers[1].pose.position, {-0.05f, -0.02f, 0.0f});
    // (w, x, y, z) -> (w, x, -y, -z).
    expect_same_rotation(report->controllers[0].pose.orientation, Eigen::Quaternionf(kHalf, kHalf, 0, 0));
    expect_same_rotation(report->controllers[1].pose.orientation, Eigen::Quaternionf(kHalf, 0, -kHalf, 0));
    EXPECT_TRUE(report->controllers[0].plausible);
    EXPECT_EQ(report->controllers[0].buttons, 0x05);
    EXPECT_FLOAT_EQ(report->controllers[0].trigger, 1.0f);
}

TEST(Hydra, RejectsReportsOfTheWrongLength)
{
    std::vector<std::uint8_t> bytes = hydra_report(1, {}, {});
    bytes.pop_back();
    EXPECT_EQ(hydra::parse_report(bytes).error().message, "Razer Hydra input report of 51 bytes, expected 52");
    bytes.resize(60);
    EXPECT_FALSE(hydra::parse_report(bytes));
    EXPECT_FALSE(hydra::parse_report({}));
}

TEST(Hydra, AnImpossibleQuaternionMakesThatControllerInvalid)
{
    RawController zero{10, 10, 10, 0, 0, 0, 0};
    RawController big{10, 10, 10, 0.9f, 0.9f, 0.9f, 0.9f};
    hydra::HydraProtocol protocol;
    protocol.feed(hydra_report(1, zero, big), 5);
    SensorFrame frame;
    ASSERT_TRUE(protocol.next(frame));
    EXPECT_EQ(frame.timestamp_ns, 5);
    EXPECT_TRUE(frame.sensors[0].present);
    EXPECT_FALSE(frame.sensors[0].valid);
    EXPECT_FALSE(frame.sensors[1].valid);
    EXPECT_FALSE(protocol.next(frame));  // one report, one frame
}

TEST(Hydra, SequenceWrapsAt255AndAGapMarksThatTickInvalid)
{
    hydra::HydraProtocol protocol;
    SensorFrame frame;
    const RawController c{0, 0, 100};
    for (int s : {254, 255, 0, 1}) {
        protocol.feed(hydra_report(static_cast<std::uint8_t>(s), c, c), 0);
        ASSERT_TRUE(protocol.next(frame));
        EXPECT_TRUE(frame.sensors[0].valid && frame.sensors[1].valid) << "sequence " << s;
    }
    protocol.feed(hydra_report(3, c, c), 0);  // 2 went missing
    ASSERT_TRUE(protocol.next(frame));
    EXPECT_FALSE(frame.sensors[0].valid);
    EXPECT_FALSE(frame.sensors[1].valid);
    EXPECT_EQ(protocol.sequence_gaps(), 1u);
    protocol.feed(hydra_report(4, c, c), 0);
    ASSERT_TRUE(protocol.next(frame));
    EXPECT_TRUE(frame.sensors[0].valid);
}

TEST(Hydra, AMalformedReportGivesATickWithNothingValid)
{
    hydra::HydraProtocol protocol;
    protocol.feed(std::vector<std::uint8_t>(20, 0), 0);
    SensorFrame frame;
    ASSERT_TRUE(protocol.next(frame));
    EXPECT_FALSE(frame.sensors[0].present);
    EXPECT_EQ(protocol.malformed_reports(), 1u);
}

TEST(Hydra, HemisphereFlipsAreUndone)
{
    hydra::Hemisphere hemisphere;
    // The first reading is taken in the upper hemisphere.
    expect_near(hemisphere.resolve({0.1f, -0.2f, 0.3f}), {-0.1f, 0.2f, -0.3f});
    expect_near(hemisphere.resolve({-0.11f, 0.2f, -0.3f}), {-0.11f, 0.2f, -0.3f});
    // Mirrored through the base: the sign closer to the last position wins.
    expect_near(hemisphere.resolve({0.12f, -0.2f, 0.3f}), {-0.12f, 0.2f, -0.3f});
    expect_near(hemisphere.resolve({-0.13f, 0.21f, -0.3f}), {-0.13f, 0.21f, -0.3f});
}

TEST(Hydra, ModeReportsAreTheDocumentedBytes)
{
    const auto motion = hydra::mode_report(true);
    const auto gamepad = hydra::mode_report(false);
    ASSERT_EQ(motion.size(), 91u);
    for (std::size_t i = 0; i < motion.size(); ++i) {
        const int expected_motion = i == 6 ? 1 : i == 8 ? 4 : i == 9 ? 3 : i == 89 ? 6 : 0;
        const int expected_gamepad = i == 6 ? 1 : i == 8 ? 4 : i == 89 ? 5 : 0;
        EXPECT_EQ(motion[i], expected_motion) << "byte " << i;
        EXPECT_EQ(gamepad[i], expected_gamepad) << "byte " << i;
    }
    auto device = std::make_shared<test::FakeDevice>();
    test::FakeLink link(device);
    hydra::HydraProtocol protocol;
    ASSERT_TRUE(protocol.start(link));
    protocol.stop(link);
    ASSERT_EQ(device->features_set.size(), 2u);
    EXPECT_TRUE(std::equal(motion.begin(), motion.end(), device->features_set[0].begin()));
    EXPECT_TRUE(std::equal(gamepad.begin(), gamepad.end(), device->features_set[1].begin()));
}

// --- WintrackerIII ---------------------------------------------------------

TEST(Wintracker, ParsesASensorRecord)
{
    const Result<wintracker::Record> record =
        wintracker::parse_report(wintracker_report(1, 1000, 2000, -3000, kHalf, 0, 0, kHalf));
    ASSERT_TRUE(record) << record.error().message;
    EXPECT_EQ(record->sensor, 1);
    EXPECT_TRUE(record->plausible);
    // 0.1 mm units; Polhemus axes (x forward, y right, z down) -> (-y, -z, x).
    expect_near(record->pose.position, {-0.2f, 0.3f, 0.1f});
    // A yaw about the device's z (down) is a yaw about the project's -y.
    expect_same_rotation(record->pose.orientation, Eigen::Quaternionf(Eigen::AngleAxisf(std::numbers::pi_v<float> / 2,
                                                                                        -Eigen::Vector3f::UnitY())));
}

TEST(Wintracker, RejectsCorruptReports)
{
    std::vector<std::uint8_t> bytes = wintracker_report(0, 0, 0, 0);
    bytes[1] = '7';
    EXPECT_EQ(wintracker::parse_report(bytes).error().message,
              "WintrackerIII report: byte 1 (sensor) is 55, expected '0' to '2'");
    bytes[1] = 0;
    EXPECT_FALSE(wintracker::parse_report(bytes));
    bytes = wintracker_report(0, 0, 0, 0);
    bytes.resize(23);
    EXPECT_EQ(wintracker::parse_report(bytes).error().message, "WintrackerIII report of 23 bytes, expected 24");
    const Result<wintracker::Record> zero = wintracker::parse_report(wintracker_report(0, 0, 0, 0, 0, 0, 0, 0));
    ASSERT_TRUE(zero);
    EXPECT_FALSE(zero->plausible);
}

TEST(Wintracker, OneFramePerRoundOfSensors)
{
    wintracker::WintrackerProtocol protocol(2);
    SensorFrame frame;
    protocol.feed(wintracker_report(0, 10, 0, 0), 1);
    protocol.feed(wintracker_report(1, 20, 0, 0), 2);
    EXPECT_FALSE(protocol.next(frame));
    protocol.feed(wintracker_report(2, 30, 0, 0), 3);
    ASSERT_TRUE(protocol.next(frame));
    EXPECT_EQ(frame.timestamp_ns, 3);
    for (int s = 0; s < 3; ++s) EXPECT_TRUE(frame.sensors[s].valid) << s;
    // Sensor 2 goes missing: the round ends when sensor 0 comes again.
    protocol.feed(wintracker_report(0, 10, 0, 0), 4);
    protocol.feed(wintracker_report(1, 20, 0, 0), 5);
    protocol.feed(wintracker_report(0, 11, 0, 0), 6);
    ASSERT_TRUE(protocol.next(frame));
    EXPECT_TRUE(frame.sensors[1].valid);
    EXPECT_FALSE(frame.sensors[2].present);
    // A corrupt report is dropped and counted.
    protocol.feed(std::vector<std::uint8_t>(5, 0), 7);
    EXPECT_EQ(protocol.malformed_reports(), 1u);
}

TEST(Wintracker, StartEnablesTheSensorsAndTheUpperHemisphere)
{
    wintracker::WintrackerProtocol protocol(1);
    const auto written = written_by_start(protocol);
    ASSERT_EQ(written.size(), 2u);
    EXPECT_EQ(written[0], (std::vector<std::uint8_t>{0, 'S', 'A', '1', '1', '0', '\n'}));
    EXPECT_EQ(written[1], (std::vector<std::uint8_t>{0, 'S', 'H', 'U', '\n'}));
}

// --- Polhemus Liberty Latus ------------------------------------------------

std::array<std::uint8_t, latus::kRecordSize> latus_record(int station, std::uint32_t frame, char status = ' ',
                                                          Eigen::Vector3f inches = {10, 20, 30},
                                                          Eigen::Quaternionf q = Eigen::Quaternionf::Identity())
{
    latus::Record record;
    record.station = station;
    record.status = status;
    record.frame_count = frame;
    record.timestamp_ms = frame * 4;
    return latus::encode_record(record, inches, q);
}

std::vector<std::uint8_t> join(std::initializer_list<std::span<const std::uint8_t>> parts)
{
    std::vector<std::uint8_t> out;
    for (auto part : parts) out.insert(out.end(), part.begin(), part.end());
    return out;
}

TEST(Latus, ParsesARecord)
{
    const auto bytes = latus_record(2, 77);
    const Result<latus::Record> record = latus::parse_record(bytes);
    ASSERT_TRUE(record) << record.error().message;
    EXPECT_EQ(record->station, 2);
    EXPECT_EQ(record->frame_count, 77u);
    EXPECT_EQ(record->timestamp_ms, 308u);
    // Inches -> metres; Polhemus axes -> (-y, -z, x).
    expect_near(record->pose.position, {-0.508f, -0.762f, 0.254f});
}

TEST(Latus, RejectsCorruptRecords)
{
    auto bytes = latus_record(1, 1);
    bytes[44] = 'x';
    EXPECT_EQ(latus::parse_record(bytes).error().message, "Latus record: byte 44 is 120, expected ' '");
    bytes = latus_record(1, 1);
    bytes[2] = 0;
    EXPECT_EQ(latus::parse_record(bytes).error().message, "Latus record: byte 2 (station) is 0, expected 1 to 15");
    bytes = latus_record(1, 1);
    bytes[0] = 'X';
    EXPECT_FALSE(latus::parse_record(bytes));
    EXPECT_FALSE(latus::parse_record(std::span(bytes).first(44)));
    bytes = latus_record(1, 1);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(bytes.data() + 8, &nan, 4);
    const Result<latus::Record> with_nan = latus::parse_record(bytes);
    ASSERT_TRUE(with_nan);
    EXPECT_FALSE(with_nan->plausible);
}

TEST(Latus, StreamResynchronisesOnLU)
{
    latus::RecordStream stream;
    auto corrupt = latus_record(1, 2);
    corrupt[44] = 0;  // a record whose end is damaged
    const std::vector<std::uint8_t> garbage = {'x', 'L', 'y', 'U', 'L'};
    const std::vector<std::uint8_t> bytes =
        join({garbage, latus_record(1, 1), corrupt, std::vector<std::uint8_t>{'L', 'U', 'L'}, latus_record(1, 3)});
    // Fed in awkward pieces: a record split across reads.
    for (std::size_t at = 0; at < bytes.size(); at += 7)
        stream.feed(std::span(bytes).subspan(at, std::min<std::size_t>(7, bytes.size() - at)));
    latus::Record record;
    ASSERT_TRUE(stream.next(record));
    EXPECT_EQ(record.frame_count, 1u);
    ASSERT_TRUE(stream.next(record));
    EXPECT_EQ(record.frame_count, 3u);
    EXPECT_FALSE(stream.next(record));
    EXPECT_GT(stream.skipped_bytes(), garbage.size() + latus::kRecordSize - 1);
}

TEST(Latus, WeakSignalAndFrameGapsMarkTheStationInvalid)
{
    latus::LatusProtocol protocol(3);
    SensorFrame frame;
    protocol.feed(join({latus_record(1, 10), latus_record(2, 10, 'B'), latus_record(3, 10)}), 1);
    ASSERT_TRUE(protocol.next(frame));
    EXPECT_TRUE(frame.sensors[1].valid);
    EXPECT_TRUE(frame.sensors[2].present);
    EXPECT_FALSE(frame.sensors[2].valid);  // weak signal
    EXPECT_TRUE(frame.sensors[3].valid);
    protocol.feed(join({latus_record(1, 11), latus_record(2, 11), latus_record(3, 13)}), 2);
    ASSERT_TRUE(protocol.next(frame));
    EXPECT_TRUE(frame.sensors[1].valid);
    EXPECT_TRUE(frame.sensors[2].valid);
    EXPECT_FALSE(frame.sensors[3].valid);  // frames 11 and 12 lost
    EXPECT_EQ(protocol.frame_gaps(), 1u);
    EXPECT_FALSE(protocol.next(frame));
}

TEST(Latus, StartSelectsBinaryOutputAndTheFields)
{
    latus::LatusProtocol protocol(3);
    const auto written = written_by_start(protocol);
    ASSERT_EQ(written.size(), 3u);
    EXPECT_EQ(std::string(written[0].begin(), written[0].end()), "F1\r");
    EXPECT_EQ(std::string(written[1].begin(), written[1].end()), "O*,2,7,8,9,0\r");
    EXPECT_EQ(std::string(written[2].begin(), written[2].end()), "C\r");
}

// --- CAN tracker protocol --------------------------------------------------

can_tracker::Sample can_sample(int tracker, std::uint8_t sequence, std::uint8_t status = 0)
{
    can_tracker::Sample sample;
    sample.tracker = tracker;
    sample.sequence = sequence;
    sample.status = status;
    sample.pose.position = {0.5f, 1.6f, -0.25f};
    sample.pose.orientation = Eigen::Quaternionf(Eigen::AngleAxisf(0.7f, Eigen::Vector3f(1, 2, 3).normalized()));
    return sample;
}

std::span<const std::uint8_t> bytes_of(const can_frame& frame)
{
    return {reinterpret_cast<const std::uint8_t*>(&frame), sizeof frame};
}

TEST(CanTracker, EncodedSamplesDecodeInEitherOrder)
{
    can_tracker::CanTrackerProtocol protocol(can_tracker::kDefaultBaseId, 1);
    const auto a = can_tracker::encode(can_sample(0, 9));
    const auto b = can_tracker::encode(can_sample(1, 9));
    EXPECT_EQ(a[0].can_id, 0x300u);
    EXPECT_EQ(a[1].can_id, 0x301u);
    EXPECT_EQ(b[0].can_id, 0x302u);
    protocol.feed(bytes_of(a[1]), 1);  // orientation first
    protocol.feed(bytes_of(a[0]), 2);
    protocol.feed(bytes_of(b[0]), 3);
    SensorFrame frame;
    EXPECT_FALSE(protocol.next(frame));
    protocol.feed(bytes_of(b[1]), 4);
    ASSERT_TRUE(protocol.next(frame));
    for (int t = 0; t < 2; ++t) {
        EXPECT_TRUE(frame.sensors[t].valid) << t;
        expect_near(frame.sensors[t].pose.position, {0.5f, 1.6f, -0.25f}, 1e-3f);
        expect_same_rotation(frame.sensors[t].pose.orientation, can_sample(0, 0).pose.orientation);
    }
}

TEST(CanTracker, RejectsFramesThatAreNotTrackers)
{
    can_frame frame = can_tracker::encode(can_sample(0, 1))[0];
    frame.can_id = 0x2ff;
    EXPECT_EQ(can_tracker::parse_frame(frame).error().message, "CAN frame id 767 is not a tracker's (base 768)");
    frame.can_id = 0x300 + 32;
    EXPECT_FALSE(can_tracker::parse_frame(frame));
    frame.can_id = 0x300;
    frame.len = 7;
    EXPECT_EQ(can_tracker::parse_frame(frame).error().message, "CAN frame id 768: 7 data bytes, expected 8");
    frame.len = 8;
    frame.can_id = 0x300 | CAN_EFF_FLAG;
    EXPECT_FALSE(can_tracker::parse_frame(frame));
    frame.can_id = 0x300 | CAN_RTR_FLAG;
    EXPECT_FALSE(can_tracker::parse_frame(frame));
    can_tracker::CanTrackerProtocol protocol(can_tracker::kDefaultBaseId, 0);
    protocol.feed(std::vector<std::uint8_t>(15, 0), 0);
    EXPECT_EQ(protocol.malformed_frames(), 1u);
}

TEST(CanTracker, SequenceWrapGapStatusAndImpossibleQuaternion)
{
    can_tracker::CanTrackerProtocol protocol(can_tracker::kDefaultBaseId, 0);
    SensorFrame frame;
    const auto feed = [&](const can_tracker::Sample& sample) {
        for (const can_frame& f : can_tracker::encode(sample)) protocol.feed(bytes_of(f), 0);
        EXPECT_TRUE(protocol.next(frame));
        return frame.sensors[0].valid;
    };
    EXPECT_TRUE(feed(can_sample(0, 254)));
    EXPECT_TRUE(feed(can_sample(0, 255)));
    EXPECT_TRUE(feed(can_sample(0, 0)));      // wraps
    EXPECT_FALSE(feed(can_sample(0, 2)));     // 1 lost
    EXPECT_FALSE(feed(can_sample(0, 3, 1)));  // weak signal
    EXPECT_TRUE(feed(can_sample(0, 4)));
    auto frames = can_tracker::encode(can_sample(0, 5));
    for (int i = 0; i < 6; ++i) frames[1].data[i] = i % 2 ? 0x7f : 0xff;  // x = y = z = 1: |v| > 1
    for (const can_frame& f : frames) protocol.feed(bytes_of(f), 0);
    ASSERT_TRUE(protocol.next(frame));
    EXPECT_TRUE(frame.sensors[0].present);
    EXPECT_FALSE(frame.sensors[0].valid);
}

// --- Placement -------------------------------------------------------------

TEST(Placement, BaseTransformRolesAndPlausibility)
{
    Placement placement;
    placement.base.position = {0, 1, 0};
    placement.base.orientation = Eigen::AngleAxisf(std::numbers::pi_v<float> / 2, Eigen::Vector3f::UnitY());
    placement.sensor_of_role = {2, 0, -1, 1};
    SensorFrame device;
    device.clear(123);
    device.sensors[0] = {{Eigen::Vector3f(1, 0, 0), Eigen::Quaternionf::Identity()}, true, true};
    device.sensors[1] = {{Eigen::Vector3f(20, 0, 0), Eigen::Quaternionf::Identity()}, true, true};  // too far
    device.sensors[2] = {{Eigen::Vector3f(std::nanf(""), 0, 0), Eigen::Quaternionf::Identity()}, true, true};
    TrackerFrame frame;
    place(placement, device, 7, frame);
    EXPECT_EQ(frame.timestamp_ns, 123);
    EXPECT_EQ(frame.sequence, 7u);
    EXPECT_EQ(frame.validity_mask(), 1u << 1);  // only the left hand (sensor 0)
    expect_near(frame[TrackerRole::LeftHand].pose.position, {0, 1, -1});
    expect_same_rotation(frame[TrackerRole::LeftHand].pose.orientation, placement.base.orientation);
    // Refused readings say why, so that reliad counts them (relia watch shows the cause).
    EXPECT_EQ(frame.refusals[static_cast<int>(TrackerRole::Head)], Refusal::NotFinite);
    EXPECT_EQ(frame.refusals[static_cast<int>(TrackerRole::Pelvis)], Refusal::TooFar);
    EXPECT_EQ(frame.refusals[static_cast<int>(TrackerRole::LeftHand)], Refusal::None);
    device.sensors[0].valid = false;  // the device itself says not valid: lost, not refused
    place(placement, device, 8, frame);
    EXPECT_EQ(frame.validity_mask(), 0u);
    EXPECT_EQ(frame.refusals[static_cast<int>(TrackerRole::LeftHand)], Refusal::None);
}

}  // namespace
}  // namespace relia::drivers
