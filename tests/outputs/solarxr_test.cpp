// SPDX-License-Identifier: Apache-2.0
// The SolarXR server against a stand-in for Monado's solarxr driver that
// does what the driver's code does: the same socket lookup, the exact bytes
// it sends (docs/outputs.md, "SolarXR": the handshake and the steady state), the same framing, and
// flatc-generated readers (with the Verifier) to decode what comes back.
#include "relia/daemon/source_thread.hpp"
#include "relia/drivers/runtime_devices.hpp"
#include "relia/outputs/solarxr_server.hpp"

#include "solarxr_runtime.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <sys/inotify.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <thread>
#include <vector>

using namespace relia;
using namespace relia::daemon;
using namespace relia::drivers;
using namespace relia::outputs;
using namespace relia::testing::solarxr;
using solarxr_protocol::datatypes::BodyPart;

namespace {

// A user facing the runtime's -z (the SMPL root turned a half turn about y),
// left arm raised 50 degrees forward and up, at (0.5, 0, -1).
model::BodyFrame facing_forward()
{
    LocalPose pose = LocalPose::rest(Eigen::Vector3f(0.5f, 0.95f, -1.0f));
    pose.rotations[joints::kPelvis] =
        Eigen::Quaternionf(Eigen::AngleAxisf(std::numbers::pi_v<float>, Eigen::Vector3f::UnitY()));
    pose.rotations[joints::kLeftShoulder] =
        Eigen::Quaternionf(Eigen::AngleAxisf(0.9f, Eigen::Vector3f(0.2f, 1.0f, 0.3f).normalized()));
    model::BodyFrame f;
    f.body = model::BodyPose::from_local(pose);
    return f;
}

constexpr float kPi = std::numbers::pi_v<float>;

class Solarxr : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir_ = std::filesystem::temp_directory_path() / ("relia-solarxr-" + std::to_string(getpid()));
        std::filesystem::remove_all(dir_);
        std::filesystem::create_directories(dir_);
        setenv("XDG_RUNTIME_DIR", dir_.c_str(), 1);
    }
    void TearDown() override { std::filesystem::remove_all(dir_); }
    std::unique_ptr<SolarxrServer> start()
    {
        auto server = SolarxrServer::open({}, Skeleton::kMeanShapeHeight);
        EXPECT_TRUE(server.ok()) << server.error().message;
        return std::move(server).value();
    }
    std::filesystem::path dir_;
};

}  // namespace

TEST_F(Solarxr, AnswersTheDriversHandshakeThenStreamsAndAnswersPolls)
{
    const auto server = start();
    EXPECT_EQ(server->rpc_path(), dir_ / "SlimeVRRpc");
    server->offer(facing_forward());
    Runtime runtime;
    ASSERT_TRUE(runtime.connected());
    runtime.send_bytes(kHandshake);

    // First: exactly one DataFeedUpdate, with every bone and the synthetic trackers.
    auto first = runtime.receive();
    ASSERT_TRUE(first);
    const auto* update = update_of(verified(*first));
    ASSERT_NE(update, nullptr);
    ASSERT_NE(update->bones(), nullptr);
    EXPECT_EQ(update->bones()->size(), 22u);
    ASSERT_NE(update->synthetic_trackers(), nullptr);
    EXPECT_EQ(update->synthetic_trackers()->size(), 8u);
    for (const auto* tracker : *update->synthetic_trackers()) {
        EXPECT_EQ(tracker->tracker_id()->device_id(), nullptr);  // the driver skips trackers with a device id
        EXPECT_NE(tracker->info()->display_name(), nullptr);
    }
    // Then the SettingsResponse that switches the generic trackers on.
    auto second = runtime.receive();
    ASSERT_TRUE(second);
    const auto* rpc = verified(*second)->rpc_msgs();
    ASSERT_TRUE(rpc && rpc->size() == 1);
    const auto* settings = rpc->Get(0)->message_as_SettingsResponse();
    ASSERT_NE(settings, nullptr);
    EXPECT_TRUE(settings->steam_vr_trackers()->waist());
    EXPECT_TRUE(settings->steam_vr_trackers()->left_foot());
    EXPECT_TRUE(settings->steam_vr_trackers()->right_elbow());

    // The pose: heads at the SMPL joints, global rotations in the runtime's
    // frame; standing facing -z the head's is the identity and each foot's
    // SlimeVR's (horizontal, forward); tails where the next joint is.
    const model::BodyFrame frame = facing_forward();
    const auto joint = [&](int j) { return frame.body.positions[j]; };
    const auto* hip = bone(update, BodyPart::HIP);
    EXPECT_TRUE(vec(hip->head_position_g()).isApprox(joint(joints::kPelvis), 1e-5f));
    EXPECT_LT(quat(bone(update, BodyPart::HEAD)->rotation_g()).angularDistance(Eigen::Quaternionf::Identity()), 1e-4f);
    // HEAD starts at the headset, as SlimeVR's does: 9 cm ahead of the head joint (-z), a cm below it,
    // and is as long as from there to the head joint.
    const auto* head_bone = bone(update, BodyPart::HEAD);
    const Eigen::Vector3f eyes = joint(joints::kHead) + frame.body.global_rotations[joints::kHead] * kEyesInHeadJoint;
    EXPECT_TRUE(vec(head_bone->head_position_g()).isApprox(eyes, 1e-5f)) << vec(head_bone->head_position_g());
    EXPECT_NEAR(vec(head_bone->head_position_g()).z() - joint(joints::kHead).z(), -0.09f, 1e-4f);
    EXPECT_NEAR(head_bone->bone_length(), (eyes - joint(joints::kHead)).norm(), 1e-5f);
    const Eigen::Quaternionf slimevr_foot(Eigen::AngleAxisf(kPi / 2, Eigen::Vector3f::UnitX()));
    for (BodyPart foot : {BodyPart::LEFT_FOOT, BodyPart::RIGHT_FOOT})
        EXPECT_LT(quat(bone(update, foot)->rotation_g()).angularDistance(slimevr_foot), 1e-4f);
    const auto* upper_arm = bone(update, BodyPart::LEFT_UPPER_ARM);
    const Eigen::Vector3f tail = vec(upper_arm->head_position_g()) +
                                 quat(upper_arm->rotation_g()) * Eigen::Vector3f(0, -upper_arm->bone_length(), 0);
    EXPECT_TRUE(tail.isApprox(joint(joints::kLeftElbow), 1e-4f)) << tail.transpose();
    EXPECT_NEAR(upper_arm->bone_length(), 0.261f, 0.002f);  // the mean shape's (docs/outputs.md)
    // SMPL's left is SolarXR's LEFT_*: facing -z, the body's left is -x.
    EXPECT_LT(vec(upper_arm->head_position_g()).x(), vec(hip->head_position_g()).x());

    // Streamed: each new frame, with the same length bits.
    server->offer(frame);
    auto streamed = runtime.receive();
    ASSERT_TRUE(streamed);
    const auto* next = update_of(verified(*streamed));
    ASSERT_NE(next, nullptr);
    const float a = bone(next, BodyPart::LEFT_UPPER_ARM)->bone_length(), b = upper_arm->bone_length();
    EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0);
    // And polled (driver A).
    runtime.send_bytes(kPoll);
    auto polled = runtime.receive();
    ASSERT_TRUE(polled);
    EXPECT_NE(update_of(verified(*polled)), nullptr);
    EXPECT_GE(server->counts().updates, 3u);
    EXPECT_EQ(server->counts().clients, 1u);
}

// Every bone reaches the next joint with rotation_g * (0, -length, 0), as a
// SlimeVR-style viewer draws it, in any pose: the spine's tails too, though
// SMPL turns the segment below a spine joint with the joint below. The head
// (which must nod with the headset) and the feet (horizontal, as SlimeVR's)
// are the documented exceptions.
TEST_F(Solarxr, EveryBonesTailReachesTheNextJointInAnyPose)
{
    using namespace joints;
    const auto server = start();
    Runtime runtime;
    ASSERT_TRUE(handshake(runtime));
    const std::vector<std::pair<BodyPart, int>> tails = {{BodyPart::NECK, kSpine3},
                                                         {BodyPart::UPPER_CHEST, kSpine2},
                                                         {BodyPart::CHEST, kSpine1},
                                                         {BodyPart::WAIST, kPelvis},
                                                         {BodyPart::LEFT_HIP, kLeftHip},
                                                         {BodyPart::RIGHT_HIP, kRightHip},
                                                         {BodyPart::LEFT_UPPER_LEG, kLeftKnee},
                                                         {BodyPart::RIGHT_UPPER_LEG, kRightKnee},
                                                         {BodyPart::LEFT_LOWER_LEG, kLeftAnkle},
                                                         {BodyPart::RIGHT_LOWER_LEG, kRightAnkle},
                                                         {BodyPart::LEFT_SHOULDER, kLeftShoulder},
                                                         {BodyPart::RIGHT_SHOULDER, kRightShoulder},
                                                         {BodyPart::LEFT_UPPER_ARM, kLeftElbow},
                                                         {BodyPart::RIGHT_UPPER_ARM, kRightElbow},
                                                         {BodyPart::LEFT_LOWER_ARM, kLeftWrist},
                                                         {BodyPart::RIGHT_LOWER_ARM, kRightWrist}};
    std::mt19937 random(7);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    float worst = 0.0f, head_worst = 0.0f;
    for (int trial = 0; trial < 20; ++trial) {
        // Every joint turned up to 40 degrees about a random axis, the body at a random heading.
        LocalPose pose = LocalPose::rest(Eigen::Vector3f(0.3f, 0.9f, -0.5f));
        for (auto& rotation : pose.rotations)
            rotation = Eigen::AngleAxisf(0.7f * unit(random),
                                         Eigen::Vector3f(unit(random), unit(random), unit(random)).normalized());
        pose.rotations[kPelvis] =
            Eigen::AngleAxisf(kPi * unit(random), Eigen::Vector3f::UnitY()) * pose.rotations[kPelvis];
        model::BodyFrame frame;
        frame.body = model::BodyPose::from_local(pose);
        server->offer(frame);
        const fb::data_feed::DataFeedUpdate* update = nullptr;
        std::optional<std::vector<std::uint8_t>> message;
        while (!update && (message = runtime.receive())) update = update_of(verified(*message));
        ASSERT_NE(update, nullptr);
        const auto tail_of = [&](BodyPart part) {
            const auto* b = bone(update, part);
            return Eigen::Vector3f(vec(b->head_position_g()) +
                                   quat(b->rotation_g()) * Eigen::Vector3f(0, -b->bone_length(), 0));
        };
        const auto& joints = frame.body.positions;
        for (const auto& [part, next] : tails) {
            const float miss = (tail_of(part) - joints[next]).norm();
            worst = std::max(worst, miss);
            EXPECT_LT(miss, 1e-3f) << "bone " << static_cast<int>(part) << " trial " << trial;
        }
        EXPECT_LT((tail_of(BodyPart::HIP) - 0.5f * (joints[kLeftHip] + joints[kRightHip])).norm(), 1e-3f);
        head_worst = std::max(head_worst, (tail_of(BodyPart::HEAD) - joints[kHead]).norm());
        // The head bone turns as the head joint does (SolarXR's identity faces -z: SMPL's frame turned
        // half a turn), so OpenXR's head joint nods and turns with the headset.
        const Eigen::Quaternionf head_joint =
            frame.body.global_rotations[kHead] * Eigen::Quaternionf(Eigen::AngleAxisf(kPi, Eigen::Vector3f::UnitY()));
        EXPECT_LT(quat(bone(update, BodyPart::HEAD)->rotation_g()).angularDistance(head_joint), 1e-4f);
    }
    std::printf(
        "tails: at most %.2f mm off the next joint; the head's %.1f cm off the head joint (it turns with the head)\n",
        worst * 1e3f, head_worst * 1e2f);
}

TEST_F(Solarxr, ABadClientIsDroppedAndNothingElseDisturbed)
{
    const auto server = start();
    Runtime good;
    good.send_bytes(kHandshake);
    ASSERT_TRUE(good.receive());
    ASSERT_TRUE(good.receive());
    const auto expect_dropped = [&](const std::vector<std::uint8_t>& bytes, const char* what) {
        Runtime bad;
        ASSERT_TRUE(bad.connected());
        bad.send_bytes(bytes);
        EXPECT_TRUE(bad.closed_by_server()) << what;
    };
    expect_dropped({2, 0, 0, 0}, "a length under 4");
    expect_dropped({0x08, 0x00, 0x20, 0x00}, "a length over 1 MiB");
    expect_dropped({12, 0, 0, 0, 0xde, 0xad, 0xbe, 0xef, 0xff, 0xff, 0xff, 0x7f}, "not a MessageBundle");
    EXPECT_EQ(server->counts().dropped, 3u);
    // The good client is still served.
    server->offer(facing_forward());
    auto update = good.receive();
    ASSERT_TRUE(update);
    EXPECT_NE(update_of(verified(*update)), nullptr);
}

TEST_F(Solarxr, AMessageInPiecesIsReassembled)
{
    const auto server = start();
    Runtime runtime;
    for (std::size_t at = 0; at < kHandshake.size(); at += 7) {
        const std::vector<std::uint8_t> piece(kHandshake.begin() + at,
                                              kHandshake.begin() + std::min(at + 7, kHandshake.size()));
        runtime.send_bytes(piece);
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    auto first = runtime.receive();
    ASSERT_TRUE(first);
    EXPECT_NE(update_of(verified(*first)), nullptr);
}

TEST_F(Solarxr, ARuntimeThatReconnectsIsServedAgain)
{
    const auto server = start();
    for (int session = 0; session < 3; ++session) {
        Runtime runtime;
        runtime.send_bytes(kHandshake);
        auto first = runtime.receive();
        ASSERT_TRUE(first) << "session " << session;
        EXPECT_NE(update_of(verified(*first)), nullptr);
    }
}

TEST_F(Solarxr, AStaleSocketIsReplacedAndALiveServerRefused)
{
    // A socket file left by a server that died: nobody answers on it.
    {
        const int fd = socket(AF_UNIX, SOCK_STREAM, 0);
        sockaddr_un address{};
        address.sun_family = AF_UNIX;
        std::strncpy(address.sun_path, (dir_ / "SlimeVRRpc").c_str(), sizeof address.sun_path - 1);
        ASSERT_EQ(bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address), 0);
        close(fd);
    }
    const auto server = start();
    Runtime runtime;
    EXPECT_TRUE(runtime.connected());
    // A second server while the first listens: refused, the first untouched.
    auto second = SolarxrServer::open({}, Skeleton::kMeanShapeHeight);
    ASSERT_FALSE(second);
    EXPECT_NE(second.error().message.find("another SolarXR server (SlimeVR Server?) is listening there"),
              std::string::npos)
        << second.error().message;
    runtime.send_bytes(kHandshake);
    EXPECT_TRUE(runtime.receive());
}

TEST_F(Solarxr, TheFeederSocketIsAlwaysDrained)
{
    // Newer drivers write the headset's poses to SlimeVRInput with blocking
    // sends: 4 MB must go through (a socket buffer holds a few hundred kB).
    const auto server = start();
    Runtime feeder("SlimeVRInput");
    ASSERT_TRUE(feeder.connected());
    const std::vector<std::uint8_t> chunk(64 * 1024, 0x42);
    std::size_t sent = 0;
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (sent < (4u << 20) && std::chrono::steady_clock::now() < give_up) {
        const ssize_t n = send(feeder.fd(), chunk.data(), chunk.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
        if (n > 0)
            sent += static_cast<std::size_t>(n);
        else
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    EXPECT_GE(sent, 4u << 20);
}

TEST_F(Solarxr, TheSocketFilesGoWithTheServer)
{
    {
        const auto server = start();
        EXPECT_TRUE(std::filesystem::exists(dir_ / "SlimeVRRpc"));
        EXPECT_TRUE(std::filesystem::exists(dir_ / "SlimeVRInput"));
    }
    EXPECT_FALSE(std::filesystem::exists(dir_ / "SlimeVRRpc"));
    EXPECT_FALSE(std::filesystem::exists(dir_ / "SlimeVRInput"));
    // Without XDG_RUNTIME_DIR or socket_dir it says what to do.
    unsetenv("XDG_RUNTIME_DIR");
    auto server = SolarxrServer::open({}, Skeleton::kMeanShapeHeight);
    ASSERT_FALSE(server);
    EXPECT_NE(server.error().message.find("set outputs.solarxr.socket_dir"), std::string::npos);
}

// One folder, one spelling: a socket_dir respelled with a trailing slash
// (or a dot) is the folder reliad already serves, so a reload keeps its
// server instead of blaming "another SolarXR server"; a folder that does not
// exist is refused by --check, not at bind.
TEST_F(Solarxr, TheSocketFolderIsOneSpellingAndMustExist)
{
    const auto plain = solarxr_socket_dir({dir_});
    ASSERT_TRUE(plain) << plain.error().message;
    for (const std::filesystem::path& spelling : {std::filesystem::path(dir_.string() + "/"), dir_ / "." / ""}) {
        const auto respelled = solarxr_socket_dir({spelling});
        ASSERT_TRUE(respelled) << respelled.error().message;
        EXPECT_EQ(respelled->string(), plain->string()) << spelling;
    }
    const auto missing = solarxr_socket_dir({dir_ / "nowhere"});
    ASSERT_FALSE(missing);
    EXPECT_NE(missing.error().message.find((dir_ / "nowhere").string() + " does not exist"), std::string::npos)
        << missing.error().message;
}

// The headset feeds the head, the controllers the hands.
RuntimeSource::DeviceOfRole each_device_its_own_role()
{
    RuntimeSource::DeviceOfRole device_of_role{};
    for (TrackerRole role : kHeadAndHandRoles) device_of_role[static_cast<int>(role)] = role;
    return device_of_role;
}

// The runtime's poses by the OpenXR spec, for a user who stands facing -z,
// faces +x, turns round, and raises the hands: the view pose (at the eyes,
// looking along its -z) and the grip poses (-z from the little finger to the
// thumb, +x out of the left palm and into the right one) become SMPL's head
// joint (facing its +z, +x to the subject's left) and wrists (+x along the
// left arm to the fingers, -x along the right; the palm on -y; the thumb +z).
TEST(RuntimeDevices, TheRuntimesPosesBecomeTheJointsTheSpecDescribes)
{
    struct Stance {
        const char* name;
        float yaw;          // radians about +y: 0 faces -z
        bool hands_raised;  // straight up (the arms turned half a turn forward), else hanging
    };
    for (const Stance& stance : {Stance{"facing -z", 0.0f, false}, Stance{"facing +x", -kPi / 2, false},
                                 Stance{"turned round", kPi, false}, Stance{"hands raised", 0.0f, true}}) {
        SCOPED_TRACE(stance.name);
        const Eigen::Quaternionf heading(Eigen::AngleAxisf(stance.yaw, Eigen::Vector3f::UnitY()));
        const Eigen::Vector3f forward = heading * Eigen::Vector3f(0, 0, -1), right = heading * Eigen::Vector3f::UnitX();
        const Eigen::Vector3f up = Eigen::Vector3f::UnitY();

        // The headset: the eyes 1.52 m up, looking ahead.
        const RigidPose view{Eigen::Vector3f(0.3f, 1.52f, -0.4f), heading};
        const RigidPose head = openxr_pose_to_joint(TrackerRole::Head, view);
        EXPECT_LT((head.orientation * Eigen::Vector3f::UnitZ() - forward).norm(), 1e-5f);  // faces ahead
        EXPECT_LT((head.orientation * Eigen::Vector3f::UnitX() + right).norm(), 1e-5f);    // +x: the user's left
        // The head joint is behind the eyes (9 cm) and about at their height.
        EXPECT_NEAR((view.position - head.position).dot(forward), 0.09f, 1e-5f);
        EXPECT_NEAR((head.position - view.position).dot(up), 0.01f, 1e-5f);

        // The controllers, palms in, thumbs forward (raised: thumbs back).
        const Eigen::Quaternionf arm_turn(Eigen::AngleAxisf(stance.hands_raised ? kPi : 0.0f, right));
        const Eigen::Vector3f along_arm = stance.hands_raised ? up : -up;  // from the wrist to the fingers
        for (TrackerRole hand : {TrackerRole::LeftHand, TrackerRole::RightHand}) {
            const bool left = hand == TrackerRole::LeftHand;
            const Eigen::Vector3f inward = left ? right : -right;  // where the palm faces
            const RigidPose grip{Eigen::Vector3f(0.3f, 0.8f, -0.4f), arm_turn * heading};
            const RigidPose wrist = openxr_pose_to_joint(hand, grip);
            const Eigen::Vector3f fingers = wrist.orientation * Eigen::Vector3f(left ? 1.0f : -1.0f, 0, 0);
            EXPECT_LT((fingers - along_arm).norm(), 1e-5f);
            EXPECT_LT((wrist.orientation * Eigen::Vector3f(0, -1, 0) - inward).norm(), 1e-5f);             // the palm
            EXPECT_LT((wrist.orientation * Eigen::Vector3f::UnitZ() - arm_turn * forward).norm(), 1e-5f);  // thumb
            // The wrist is 8 cm up the arm from the handle and 2.5 cm out from the palm.
            const Eigen::Vector3f wrist_from_grip = wrist.position - grip.position;
            EXPECT_NEAR(wrist_from_grip.dot(-along_arm), 0.08f, 1e-5f);
            EXPECT_NEAR(wrist_from_grip.dot(-inward), 0.025f, 1e-5f);
        }
    }
}

TEST(RuntimeDevices, TheFeedersByteStreamBecomesTrackerSamples)
{
    FeederStream feeder;
    auto devices = std::make_shared<RuntimeDevices>();
    const RuntimeSource::DeviceOfRole device_of_role = each_device_its_own_role();
    RuntimeSource source(devices, device_of_role, "runtime");
    EXPECT_EQ(source.status().state, DeviceState::Lost);

    std::vector<std::uint8_t> stream;
    const auto append = [&](const std::vector<std::uint8_t>& bytes) {
        stream.insert(stream.end(), bytes.begin(), bytes.end());
    };
    append(feeder.tracker_added(0, FeederStream::kHmd, "WiVRn-HMD", "WiVRn HMD"));
    append(feeder.tracker_added(1, FeederStream::kLeftController, "WiVRn-L", "Left controller"));
    append(feeder.tracker_added(2, FeederStream::kRightController, "WiVRn-R", "Right controller"));
    append(feeder.tracker_added(3, 21, "puck", "A generic controller"));  // not a role Relia uses
    const Eigen::Quaternionf turned(Eigen::AngleAxisf(0.4f, Eigen::Vector3f::UnitY()));
    append(feeder.position(0, turned, Eigen::Vector3f(0.1f, 1.6f, -0.2f)));
    append(feeder.position(1, Eigen::Quaternionf::Identity(), Eigen::Vector3f(0.3f, 1.0f, -0.1f)));
    append(feeder.position(2, Eigen::Quaternionf::Identity(), std::nullopt));  // its position not valid
    append(feeder.position(3, Eigen::Quaternionf::Identity(), Eigen::Vector3f(9, 9, 9)));

    {
        RuntimeDevices::Feed feed(*devices);
        std::string error;
        // A connection that wrote part of a message is not the runtime: the source stays lost.
        ASSERT_TRUE(feed.consume(std::span(stream).first(3), error)) << error;
        EXPECT_EQ(source.status().state, DeviceState::Lost) << "a partial writer showed the runtime connected";
        stream.erase(stream.begin(), stream.begin() + 3);
        // As the socket delivers it: in pieces of any size.
        for (std::size_t at = 0; at < stream.size(); at += 13)
            ASSERT_TRUE(
                feed.consume(std::span(stream).subspan(at, std::min<std::size_t>(13, stream.size() - at)), error))
                << error;
        EXPECT_EQ(source.status().state, DeviceState::Connected);
        TrackerFrame frame;
        ASSERT_EQ(source.poll(frame, std::chrono::milliseconds(100)), PollResult::Frame);
        EXPECT_TRUE(frame[TrackerRole::Head].valid());
        // The headset's view pose and the controller's grip pose as SMPL's head joint and wrist.
        const RigidPose head = openxr_pose_to_joint(TrackerRole::Head, {Eigen::Vector3f(0.1f, 1.6f, -0.2f), turned});
        EXPECT_TRUE(frame[TrackerRole::Head].pose.position.isApprox(head.position));
        EXPECT_LT(frame[TrackerRole::Head].pose.orientation.angularDistance(head.orientation), 1e-5f);
        const RigidPose wrist = openxr_pose_to_joint(
            TrackerRole::LeftHand, {Eigen::Vector3f(0.3f, 1.0f, -0.1f), Eigen::Quaternionf::Identity()});
        EXPECT_TRUE(frame[TrackerRole::LeftHand].pose.position.isApprox(wrist.position));
        EXPECT_LT(frame[TrackerRole::LeftHand].pose.orientation.angularDistance(wrist.orientation), 1e-5f);
        EXPECT_TRUE(frame[TrackerRole::LeftHand].valid());
        EXPECT_FALSE(frame[TrackerRole::RightHand].valid());
        EXPECT_FALSE(frame[TrackerRole::Pelvis].valid());
        EXPECT_EQ(source.poll(frame, std::chrono::milliseconds(10)), PollResult::Timeout);

        // The runtime says the left controller is gone.
        const auto gone = feeder.status(1, FeederStream::kDisconnected);
        ASSERT_TRUE(feed.consume(gone, error));
        ASSERT_EQ(source.poll(frame, std::chrono::milliseconds(100)), PollResult::Frame);
        EXPECT_FALSE(frame[TrackerRole::LeftHand].valid());
        EXPECT_TRUE(frame[TrackerRole::Head].valid());

        // A pose no runtime reports (not a rotation): invalid, by the one plausibility rule.
        ASSERT_TRUE(
            feed.consume(feeder.position(0, Eigen::Quaternionf(0, 0, 0, 0), Eigen::Vector3f(0, 1.6f, 0)), error));
        ASSERT_EQ(source.poll(frame, std::chrono::milliseconds(100)), PollResult::Frame);
        EXPECT_FALSE(frame[TrackerRole::Head].valid());

        // Not the driver's framing: refused.
        RuntimeDevices::Feed bad(*devices);
        const std::vector<std::uint8_t> junk{0xff, 0xff, 0xff, 0x7f};
        EXPECT_FALSE(bad.consume(junk, error));
        EXPECT_NE(error.find("a message length of 2147483647 on SlimeVRInput"), std::string::npos) << error;
    }
    // The connection gone: its devices are lost, and so is the source.
    TrackerFrame frame;
    ASSERT_EQ(source.poll(frame, std::chrono::milliseconds(100)), PollResult::Frame);
    EXPECT_FALSE(frame[TrackerRole::Head].valid());
    EXPECT_EQ(source.status().state, DeviceState::Lost);
}

// The runtime's devices fed by one SlimeVRInput stream that announced a
// headset and two controllers (ids 0, 1, 2), as the driver does.
struct AnnouncedFeed {
    FeederStream feeder;
    std::shared_ptr<RuntimeDevices> devices = std::make_shared<RuntimeDevices>();
    RuntimeDevices::Feed feed{*devices};

    AnnouncedFeed()
    {
        send(feeder.tracker_added(0, FeederStream::kHmd, "HMD", "HMD"));
        send(feeder.tracker_added(1, FeederStream::kLeftController, "L", "Left"));
        send(feeder.tracker_added(2, FeederStream::kRightController, "R", "Right"));
    }
    void send(const std::vector<std::uint8_t>& bytes)
    {
        std::string error;
        EXPECT_TRUE(feed.consume(bytes, error)) << error;
    }
};

// Each device keeps its own age: the runtime's messages about one device
// never refresh another's sample (a headset that falls silent while the
// controllers stream goes lost), and a device whose id is re-announced as
// something else, or reported not tracked, takes its role with it.
TEST(RuntimeDevices, ASilentOrReannouncedDeviceNeverStaysValid)
{
    AnnouncedFeed runtime;
    const FeederStream& feeder = runtime.feeder;
    const auto& devices = runtime.devices;
    const auto send = [&](const std::vector<std::uint8_t>& bytes) { runtime.send(bytes); };
    const RuntimeSource::DeviceOfRole device_of_role = each_device_its_own_role();
    TrackerInputs inputs;
    const Eigen::Quaternionf q = Eigen::Quaternionf::Identity();
    const auto stream_all = [&](int id_from) {
        for (int id = id_from; id < 3; ++id) send(feeder.position(id, q, Eigen::Vector3f(0.1f * id, 1.2f, 0)));
    };

    SourceThread thread(std::make_unique<RuntimeSource>(devices, device_of_role, "runtime"), kHeadAndHands, inputs);
    thread.start();
    for (int i = 0; i < 5; ++i) {
        stream_all(0);
        std::this_thread::sleep_for(std::chrono::milliseconds(11));
    }
    // Then the headset falls silent while the controllers go on at 90 Hz for 300 ms.
    const std::int64_t silent_from = monotonic_now_ns();
    for (int i = 0; i < 27; ++i) {
        stream_all(1);
        std::this_thread::sleep_for(std::chrono::milliseconds(11));
    }
    TrackerReading head, left;
    ASSERT_TRUE(inputs[0].take(head));
    ASSERT_TRUE(inputs[1].take(left));
    const std::int64_t now = monotonic_now_ns();
    EXPECT_LT(head.timestamp_ns, silent_from) << "the controllers' messages refreshed the headset";
    EXPECT_FALSE(head.fresh_at(now)) << "a silent headset stays valid";
    EXPECT_TRUE(left.fresh_at(now));

    // Id 1 re-announced as a generic tracker, then closed: no ghost left hand.
    send(feeder.tracker_added(1, 21, "puck", "A generic tracker"));
    send(feeder.status(1, FeederStream::kDisconnected));
    send(feeder.position(2, q, Eigen::Vector3f(0.2f, 1.2f, 0)));
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    ASSERT_TRUE(inputs[1].take(left));
    EXPECT_FALSE(left.sample.valid()) << "a re-announced id kept its old role";

    // Every status but OK is not tracked: BUSY, ERROR, OCCLUDED.
    for (int status : {2, 3, FeederStream::kOccluded}) {
        send(feeder.position(2, q, Eigen::Vector3f(0.2f, 1.2f, 0)));
        send(feeder.status(2, status));
        std::this_thread::sleep_for(std::chrono::milliseconds(30));
        TrackerReading right;
        ASSERT_TRUE(inputs[2].take(right));
        EXPECT_FALSE(right.sample.valid()) << "status " << status;
    }
}

// A source made at a reload starts at the devices' current reports: a device
// that reported before it and then fell silent is not fresh (it came back
// valid for 83 ms after each SIGHUP, 503 with max_sample_age_ms = 500). Each
// role carries its own device's time, not the newest device's.
TEST(RuntimeDevices, ASourceMadeAtAReloadTakesNothingOldAndEachRoleHasItsOwnTime)
{
    AnnouncedFeed runtime;
    const FeederStream& feeder = runtime.feeder;
    const auto send = [&](const std::vector<std::uint8_t>& bytes) { runtime.send(bytes); };
    const Eigen::Quaternionf q = Eigen::Quaternionf::Identity();
    for (int id = 0; id < 3; ++id) send(feeder.position(id, q, Eigen::Vector3f(0.1f * id, 1.2f, 0)));

    RuntimeSource reloaded(runtime.devices, each_device_its_own_role(), "runtime");
    TrackerFrame frame;
    EXPECT_EQ(reloaded.poll(frame, std::chrono::milliseconds(20)), PollResult::Timeout)
        << "reports from before the source counted as new";
    send(feeder.position(0, q, Eigen::Vector3f(0, 1.6f, 0)));
    const std::int64_t head_sent = monotonic_now_ns();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    send(feeder.position(1, q, Eigen::Vector3f(0.1f, 1.2f, 0)));
    ASSERT_EQ(reloaded.poll(frame, std::chrono::milliseconds(100)), PollResult::Frame);
    EXPECT_EQ(frame.updated_mask, role_bit(TrackerRole::Head) | role_bit(TrackerRole::LeftHand));
    EXPECT_LE(frame.measured_ns(0), head_sent);
    EXPECT_GE(frame.measured_ns(1) - frame.measured_ns(0), 15'000'000) << "the head took the hand's time";
    EXPECT_EQ(frame.timestamp_ns, frame.measured_ns(1));
}

// NaN, inf and non-unit quaternions from the runtime were dropped and never
// counted, so relia watch showed the head lost with no cause; and a position
// right after a status other than OK made the tracker valid again.
TEST(RuntimeDevices, RefusedPosesAreCountedAndANotTrackedDeviceStaysLostUntilOk)
{
    AnnouncedFeed runtime;
    const FeederStream& feeder = runtime.feeder;
    const auto send = [&](const std::vector<std::uint8_t>& bytes) { runtime.send(bytes); };
    TrackerInputs inputs;
    LoopStats stats;
    SourceThread thread(std::make_unique<RuntimeSource>(runtime.devices, each_device_its_own_role(), "runtime"),
                        kHeadAndHands, inputs, "runtime", nullptr, 0, 0, &stats);
    thread.start();
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const Eigen::Vector3f at(0, 1.6f, 0);
    send(feeder.position(0, Eigen::Quaternionf(nan, 0, 0, 0), at));
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    send(feeder.position(0, Eigen::Quaternionf(0, 0, 0, 0), at));
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    send(feeder.position(0, Eigen::Quaternionf::Identity(),
                         Eigen::Vector3f(std::numeric_limits<float>::infinity(), 1, 0)));
    const auto settled = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (stats.refused_total(0) < 3 && std::chrono::steady_clock::now() < settled)
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    EXPECT_EQ(stats.refused[0][static_cast<int>(Refusal::NotFinite) - 1].load(), 2u);
    EXPECT_EQ(stats.refused[0][static_cast<int>(Refusal::NotARotation) - 1].load(), 1u);
    EXPECT_EQ(stats.describe_refusals(), "head 2 not finite, head 1 not a unit quaternion");
    TrackerReading head;
    ASSERT_TRUE(inputs[0].take(head));
    EXPECT_FALSE(head.sample.valid());

    const Eigen::Quaternionf q = Eigen::Quaternionf::Identity();
    const auto right_after = [&](const std::vector<std::uint8_t>& message) {
        send(message);
        send(feeder.position(2, q, Eigen::Vector3f(0.2f, 1.2f, 0)));
        std::this_thread::sleep_for(std::chrono::milliseconds(30));
        TrackerReading right;
        EXPECT_TRUE(inputs[2].take(right));
        return right.sample.valid();
    };
    EXPECT_FALSE(right_after(feeder.status(2, FeederStream::kOccluded))) << "a position made an occluded device valid";
    EXPECT_FALSE(right_after({}));  // still not tracked
    EXPECT_TRUE(right_after(feeder.status(2, FeederStream::kOk)));
    EXPECT_EQ(stats.refused_total(2), 0u);
}

// Idle connections (no handshake) never lock the real runtime out: each
// socket has its own few places, a newcomer takes an idle one's, and an idle
// one goes after the handshake deadline.
TEST_F(Solarxr, IdleConnectionsNeverLockTheRuntimeOut)
{
    const auto server = start();
    std::vector<std::unique_ptr<Runtime>> idle;
    for (int i = 0; i < 8; ++i) {
        idle.push_back(std::make_unique<Runtime>());
        idle.push_back(std::make_unique<Runtime>("SlimeVRInput"));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    EXPECT_EQ(server->counts().clients, 0u) << "a connection is not a runtime until its handshake";
    Runtime runtime;
    ASSERT_TRUE(handshake(runtime));
    const auto counted = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    while (server->counts().clients == 0 && std::chrono::steady_clock::now() < counted)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    EXPECT_EQ(server->counts().clients, 1u);
    Runtime feeder("SlimeVRInput");
    FeederStream stream;
    feeder.send_bytes(stream.tracker_added(0, FeederStream::kHmd, "HMD", "HMD"));
    // The idle ones go once the deadline has passed; the runtime and the feeder stay.
    std::this_thread::sleep_for(std::chrono::milliseconds(5600));
    for (auto& connection : idle) EXPECT_TRUE(connection->closed_by_server());
    model::BodyFrame frame = facing_forward();
    server->offer(frame);
    bool updated = false;
    for (int i = 0; i < 5 && !updated; ++i)
        if (const auto message = runtime.receive()) updated = update_of(verified(*message)) != nullptr;
    EXPECT_TRUE(updated);
    feeder.send_bytes(stream.position(0, Eigen::Quaternionf::Identity(), Eigen::Vector3f(0, 1.6f, 0)));
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    EXPECT_LE(server->counts().dropped, 16u) << "the runtime or its feeder was dropped";
    EXPECT_EQ(server->counts().clients, 1u);
}

// Runtimes that did the handshake and then stopped reading held every place
// for good ("4 runtimes already on SlimeVRRpc", the real one refused). When
// the socket is full, a newcomer takes the place of the one whose output has
// waited longest; and whoever takes nothing for 2 s is dropped. On
// SlimeVRInput a connection counts only after a whole, valid message: four
// that wrote one byte each locked the runtime's feeder out.
TEST_F(Solarxr, ClientsThatStopReadingLoseTheirPlaceAndPartialFeedersAreIdle)
{
    {
        const auto server = start();
        std::vector<std::unique_ptr<Runtime>> stalled;
        for (int i = 0; i < 4; ++i) {
            stalled.push_back(std::make_unique<Runtime>());
            ASSERT_TRUE(handshake(*stalled.back()));
        }
        model::BodyFrame frame = facing_forward();
        const auto stream_for = [&](std::chrono::milliseconds span) {
            for (const auto until = std::chrono::steady_clock::now() + span;
                 std::chrono::steady_clock::now() < until;) {
                server->offer(frame);
                std::this_thread::sleep_for(std::chrono::milliseconds(2));
            }
        };
        stream_for(std::chrono::milliseconds(700));  // their sockets fill: the output waits
        Runtime newcomer;
        ASSERT_TRUE(handshake(newcomer)) << "a full socket of stalled runtimes refused the real one";
        std::atomic<bool> done{false};
        std::thread reading([&] {
            while (!done) newcomer.receive();
        });
        stream_for(std::chrono::milliseconds(2600));
        done = true;
        reading.join();
        for (auto& client : stalled) EXPECT_TRUE(client->closed_by_server());
        EXPECT_EQ(server->counts().clients, 1u);
        server->offer(frame);
        EXPECT_TRUE(newcomer.receive()) << "the runtime that reads was dropped";
    }
    // With a solarxr source, so that SlimeVRInput is read, not drained.
    auto opened = SolarxrServer::open({}, Skeleton::kMeanShapeHeight, std::make_shared<RuntimeDevices>());
    ASSERT_TRUE(opened) << opened.error().message;
    std::vector<std::unique_ptr<Runtime>> partial;
    for (int i = 0; i < 4; ++i) {
        partial.push_back(std::make_unique<Runtime>("SlimeVRInput"));
        partial.back()->send_bytes({0x10});  // the first byte of a length, and no more
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    Runtime feeder("SlimeVRInput");
    ASSERT_TRUE(feeder.connected());
    FeederStream stream;
    feeder.send_bytes(stream.tracker_added(0, FeederStream::kHmd, "HMD", "HMD"));
    EXPECT_FALSE(feeder.closed_by_server()) << "the feeder was refused";
    // One made room for the feeder; the others, never a runtime, went at the handshake deadline.
    int closed = 0;
    for (auto& connection : partial) closed += connection->closed_by_server() ? 1 : 0;
    EXPECT_EQ(closed, 4);
}

// One client writing as fast as it can on SlimeVRInput does not slow the
// body's stream to the runtime: each client is read a bounded amount a pass.
TEST_F(Solarxr, AFastWriterDoesNotStarveTheRuntimesStream)
{
    const auto server = start();
    Runtime runtime;
    ASSERT_TRUE(handshake(runtime));
    Runtime flood("SlimeVRInput");
    std::atomic<bool> stop{false};
    std::thread writer([&] {
        const std::vector<std::uint8_t> chunk(64 * 1024, 0x42);
        while (!stop.load()) send(flood.fd(), chunk.data(), chunk.size(), MSG_NOSIGNAL);
    });
    // 60 frames at 60 Hz while the writer floods.
    std::thread offering([&] {
        model::BodyFrame frame = facing_forward();
        for (int i = 0; i < 60; ++i) {
            server->offer(frame);
            std::this_thread::sleep_for(std::chrono::microseconds(16667));
        }
    });
    int updates = 0;
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(1300);
    while (std::chrono::steady_clock::now() < until && updates < 60) {
        const auto message = runtime.receive();
        if (!message) break;
        updates += update_of(verified(*message)) != nullptr;
    }
    offering.join();
    stop.store(true);
    shutdown(flood.fd(), SHUT_RDWR);
    writer.join();
    // Before the read budget, the same flood left 24 of 60 (the audit's figure).
    EXPECT_GE(updates, 55) << "of 60 frames offered";
    std::printf("updates to the runtime under a flood: %d of 60\n", updates);
}

// A connection storm leaves a few log lines with counts, not one per connection.
TEST_F(Solarxr, AConnectionStormIsLoggedAtARateWithACount)
{
    const std::filesystem::path log_file = dir_ / "stderr.log";
    const int saved = dup(STDERR_FILENO);
    const int file = open(log_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    ASSERT_GE(file, 0);
    dup2(file, STDERR_FILENO);
    {
        const auto server = start();
        const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(1500);
        int connections = 0;
        while (std::chrono::steady_clock::now() < until) {
            Runtime storm;
            ++connections;
        }
        EXPECT_GT(connections, 100);
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    dup2(saved, STDERR_FILENO);
    close(saved);
    close(file);
    std::ifstream in(log_file);
    int connected_lines = 0, counted = 0;
    for (std::string line; std::getline(in, line);) {
        if (line.find("a client connected on SlimeVRRpc") == std::string::npos) continue;
        ++connected_lines;
        counted += line.find("more like it since the last line") != std::string::npos;
    }
    EXPECT_LE(connected_lines, 3);  // one a second over 1.5 s
    EXPECT_GE(counted, 1);
}

// The sockets are never reachable under their names with a mode other than
// 0600, whatever the umask: they are bound under another name and renamed.
TEST_F(Solarxr, TheSocketsAppearOnlyOwnerOnly)
{
    const int watch = inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
    ASSERT_GE(watch, 0);
    ASSERT_GE(inotify_add_watch(watch, dir_.c_str(), IN_CREATE | IN_MOVED_TO), 0);
    const mode_t old_umask = umask(0);
    const auto server = start();
    umask(old_umask);
    alignas(inotify_event) char buffer[4096];
    std::vector<std::string> created, moved_in;
    for (ssize_t n; (n = read(watch, buffer, sizeof buffer)) > 0;)
        for (char* at = buffer; at < buffer + n;) {
            const auto* event = reinterpret_cast<const inotify_event*>(at);
            if (event->len) (event->mask & IN_CREATE ? created : moved_in).push_back(event->name);
            at += sizeof(inotify_event) + event->len;
        }
    close(watch);
    for (const char* name : {"SlimeVRRpc", "SlimeVRInput"}) {
        EXPECT_EQ(std::count(created.begin(), created.end(), name), 0) << name << " was created in place";
        EXPECT_EQ(std::count(moved_in.begin(), moved_in.end(), name), 1) << name;
        struct stat st {};
        ASSERT_EQ(lstat((dir_ / name).c_str(), &st), 0);
        EXPECT_EQ(st.st_mode & 0777, 0600u) << name;
    }
}
