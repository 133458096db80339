// SPDX-License-Identifier: Apache-2.0
// The OSC outputs against a real OSC implementation: a liblo server on
// loopback decodes what VmcOutput and VrchatOutput send, and the values are checked against
// the frame after the documented conversion to Unity's frame, worked out
// here independently with matrices.
#include "osc_receiver.hpp"
#include "relia/daemon/config.hpp"
#include "relia/outputs/unity_frame.hpp"
#include "relia/outputs/vmc_output.hpp"
#include "relia/outputs/vrchat_output.hpp"

#include <lo/lo.h>

#include <gtest/gtest.h>

#include <chrono>
#include <limits>
#include <map>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

using namespace relia;
using namespace relia::daemon;
using namespace relia::outputs;
using relia::testing::OscReceiver;

namespace {

constexpr auto kDegree = static_cast<float>(kRadiansPerDegree);  // one degree, in radians
const Eigen::Matrix3f kFlipZ = Eigen::Vector3f(1, 1, -1).asDiagonal();
const Eigen::Matrix3f kMirrorX = Eigen::Vector3f(-1, 1, 1).asDiagonal();

// A body turned `yaw_deg` about +y at `root`, its left arm raised about its
// local z; positions from the same skeleton the daemon uses.
model::BodyFrame body_frame(float yaw_deg, const Eigen::Vector3f& root)
{
    LocalPose pose = LocalPose::rest(root);
    pose.rotations[joints::kPelvis] =
        Eigen::Quaternionf(Eigen::AngleAxisf(yaw_deg * kDegree, Eigen::Vector3f::UnitY()));
    pose.rotations[joints::kLeftShoulder] =
        Eigen::Quaternionf(Eigen::AngleAxisf(40 * kDegree, Eigen::Vector3f(0.3f, 0.2f, 1.0f).normalized()));
    pose.rotations[joints::kLeftKnee] = Eigen::Quaternionf(Eigen::AngleAxisf(60 * kDegree, Eigen::Vector3f::UnitX()));
    model::BodyFrame f;
    f.body = model::BodyPose::from_local(pose);
    f.confidence = 1.0f;
    f.time_ns = 1'000'000'000;
    return f;
}

Eigen::Quaternionf from_floats(const std::vector<float>& v, std::size_t at)
{
    return Eigen::Quaternionf(v[at + 3], v[at], v[at + 1], v[at + 2]);
}

float angle_deg(const Eigen::Quaternionf& a, const Eigen::Quaternionf& b) { return a.angularDistance(b) / kDegree; }

std::unique_ptr<VmcOutput> open_vmc(int port)
{
    VmcConfig config;
    config.target.port = port;
    auto output = VmcOutput::open(config, Skeleton::kMeanShapeHeight);
    EXPECT_TRUE(output.ok()) << output.error().message;
    return std::move(output).value();
}

std::unique_ptr<VrchatOutput> open_vrchat(int port, VrchatConfig config = {})
{
    config.target.port = port;
    auto output = VrchatOutput::open(config);
    EXPECT_TRUE(output.ok()) << output.error().message;
    return std::move(output).value();
}

}  // namespace

TEST(UnityFrame, ConversionsMatchTheMatrixForms)
{
    const Eigen::Quaternionf g(Eigen::AngleAxisf(0.7f, Eigen::Vector3f(0.2f, 1.0f, -0.4f).normalized()));
    const Eigen::Matrix3f r = g.toRotationMatrix();
    EXPECT_LT(angle_deg(unity::bone_rotation(g), Eigen::Quaternionf(Eigen::Matrix3f(kFlipZ * r * kMirrorX))), 1e-3f);
    EXPECT_LT(angle_deg(unity::local_rotation(g), Eigen::Quaternionf(Eigen::Matrix3f(kMirrorX * r * kMirrorX))), 1e-3f);
    // A body facing Relia's -z (yawed 180 degrees) faces Unity's +z: identity.
    const Eigen::Quaternionf facing_minus_z(Eigen::AngleAxisf(std::numbers::pi_v<float>, Eigen::Vector3f::UnitY()));
    EXPECT_LT(angle_deg(unity::bone_rotation(facing_minus_z), Eigen::Quaternionf::Identity()), 1e-3f);
    EXPECT_EQ(unity::world_position({1, 2, 3}), Eigen::Vector3f(1, 2, -3));
    // Unity's Quaternion.Euler(x, y, z) is Y * X * Z: the angles come back.
    const Eigen::Quaternionf euler = Eigen::AngleAxisf(20 * kDegree, Eigen::Vector3f::UnitY()) *
                                     Eigen::AngleAxisf(10 * kDegree, Eigen::Vector3f::UnitX()) *
                                     Eigen::AngleAxisf(30 * kDegree, Eigen::Vector3f::UnitZ());
    EXPECT_TRUE(unity::euler_degrees(euler).isApprox(Eigen::Vector3f(10, 20, 30), 1e-4f))
        << unity::euler_degrees(euler);
}

TEST(VmcOutput, SendsTheBodyInUnitysFrame)
{
    OscReceiver receiver;
    const auto output = open_vmc(receiver.port());
    const model::BodyFrame frame = body_frame(150.0f, {1.0f, 0.9f, 2.0f});
    output->offer(frame);
    ASSERT_TRUE(receiver.wait_for("/VMC/Ext/Bone/Pos RightHand")) << output->describe();
    ASSERT_TRUE(receiver.wait_for("/VMC/Ext/OK"));
    EXPECT_EQ(receiver.floats("/VMC/Ext/OK")[0], 1.0f);  // a model is loaded
    EXPECT_EQ(receiver.types("/VMC/Ext/Bone/Pos Hips"), "sfffffff");
    ASSERT_TRUE(receiver.wait_for("/VMC/Ext/Root/Pos root"));
    EXPECT_EQ(receiver.floats("/VMC/Ext/Root/Pos root"), (std::vector<float>{0, 0, 0, 0, 0, 0, 1}));

    // The hips carry the world pose: position z flipped, rotation Z G X.
    const auto& hips = receiver.floats("/VMC/Ext/Bone/Pos Hips");
    EXPECT_TRUE(Eigen::Vector3f(hips[0], hips[1], hips[2]).isApprox(Eigen::Vector3f(1.0f, 0.9f, -2.0f)));
    const Eigen::Matrix3f g0 = Eigen::AngleAxisf(150 * kDegree, Eigen::Vector3f::UnitY()).toRotationMatrix();
    EXPECT_LT(angle_deg(from_floats(hips, 3), Eigen::Quaternionf(Eigen::Matrix3f(kFlipZ * g0 * kMirrorX))), 0.01f);

    // Other bones: SMPL's local rotation mirrored in x, SMPL's rest offset mirrored in x.
    const auto& arm = receiver.floats("/VMC/Ext/Bone/Pos LeftUpperArm");
    const Eigen::Matrix3f l = frame.body.local_rotations[16].toRotationMatrix();
    EXPECT_LT(angle_deg(from_floats(arm, 3), Eigen::Quaternionf(Eigen::Matrix3f(kMirrorX * l * kMirrorX))), 0.01f);
    const Eigen::Vector3f offset = Skeleton().bone_offset(joints::kLeftShoulder);
    EXPECT_TRUE(Eigen::Vector3f(arm[0], arm[1], arm[2]).isApprox(kMirrorX * offset)) << arm[0];
    EXPECT_LT(arm[0], 0.0f);  // SMPL's +x is the body's left, Unity's -x
}

TEST(VrchatOutput, SendsTheChosenTrackersAndTheHead)
{
    OscReceiver receiver;
    VrchatConfig config;
    config.trackers = 0b1001;  // hip and left knee
    config.head_yaw = true;
    const auto output = open_vrchat(receiver.port(), config);
    const model::BodyFrame frame = body_frame(150.0f, {1.0f, 0.9f, 2.0f});
    output->offer(frame);
    ASSERT_TRUE(receiver.wait_for("/tracking/trackers/head/rotation")) << output->describe();
    ASSERT_TRUE(receiver.wait_for("/tracking/trackers/4/rotation"));
    EXPECT_EQ(receiver.count("/tracking/trackers/2/position"), 0u);  // feet not chosen
    EXPECT_EQ(receiver.types("/tracking/trackers/1/position"), "fff");

    const auto world = [&](int joint) {
        const Eigen::Vector3f& p = frame.body.positions[joint];
        return Eigen::Vector3f(p[0], p[1], -p[2]);
    };
    const auto& hip = receiver.floats("/tracking/trackers/1/position");
    EXPECT_TRUE(Eigen::Vector3f(hip[0], hip[1], hip[2]).isApprox(world(joints::kPelvis)));
    const auto& knee = receiver.floats("/tracking/trackers/4/position");
    EXPECT_TRUE(Eigen::Vector3f(knee[0], knee[1], knee[2]).isApprox(world(joints::kLeftKnee)));
    const auto& head = receiver.floats("/tracking/trackers/head/position");
    EXPECT_TRUE(Eigen::Vector3f(head[0], head[1], head[2]).isApprox(world(joints::kHead)));

    // Rotations as Unity Euler angles: Quaternion.Euler(x, y, z) = Y X Z must
    // rebuild Z G X, here for the hip (G0) and the knee slot (the thigh, G1).
    const auto unity_euler = [](const std::vector<float>& e) {
        return Eigen::Quaternionf(Eigen::AngleAxisf(e[1] * kDegree, Eigen::Vector3f::UnitY()) *
                                  Eigen::AngleAxisf(e[0] * kDegree, Eigen::Vector3f::UnitX()) *
                                  Eigen::AngleAxisf(e[2] * kDegree, Eigen::Vector3f::UnitZ()));
    };
    const Eigen::Matrix3f g0 = Eigen::AngleAxisf(150 * kDegree, Eigen::Vector3f::UnitY()).toRotationMatrix();
    EXPECT_LT(angle_deg(unity_euler(receiver.floats("/tracking/trackers/1/rotation")),
                        Eigen::Quaternionf(Eigen::Matrix3f(kFlipZ * g0 * kMirrorX))),
              0.05f);
    // The thigh has no rotation of its own here: it turns with the pelvis.
    EXPECT_LT(angle_deg(unity_euler(receiver.floats("/tracking/trackers/4/rotation")),
                        Eigen::Quaternionf(Eigen::Matrix3f(kFlipZ * g0 * kMirrorX))),
              0.05f);
    // The head's yaw only: turned 150 degrees from facing Relia's +z, the
    // body faces 30 degrees off Unity's +z, toward Unity's +x.
    const auto& yaw = receiver.floats("/tracking/trackers/head/rotation");
    EXPECT_EQ(yaw[0], 0.0f);
    EXPECT_EQ(yaw[2], 0.0f);
    EXPECT_NEAR(yaw[1], 30.0f, 0.05f);
}

TEST(OscSender, SendsEveryNthFrameAndNeverANonFiniteOne)
{
    OscReceiver receiver;
    VrchatConfig config;
    config.target.every = 3;
    const auto output = open_vrchat(receiver.port(), config);
    model::BodyFrame frame = body_frame(0.0f, {0.0f, 0.9f, 0.0f});
    for (int f = 0; f < 9; ++f) {
        output->offer(frame);
        ASSERT_TRUE(receiver.wait_for("/tracking/trackers/1/position", static_cast<std::size_t>(f / 3 + 1)));
    }
    EXPECT_EQ(receiver.count("/tracking/trackers/1/position"), 3u);
    frame.body.positions[0][1] = std::numeric_limits<float>::quiet_NaN();
    output->offer(frame);
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(3);
    while (output->counts().failed == 0 && std::chrono::steady_clock::now() < give_up)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    EXPECT_EQ(output->counts().failed, 1u);
    EXPECT_FALSE(receiver.wait_for("/tracking/trackers/1/position", 4, std::chrono::milliseconds(300)));
    EXPECT_EQ(output->counts().sent, 3u);
    EXPECT_NE(output->describe().find("vrchat to 127.0.0.1:"), std::string::npos) << output->describe();
}

TEST(OutputTable, TablesAreOffUnlessEnabledAndCheckedLikeTheRest)
{
    const std::string base =
        "[sources.replay]\ndriver = \"replay\"\nfile = \"x.rrec\"\n[roles.head]\nsource = \"replay\"\n";
    auto parsed = parse_config(base + "[outputs.vmc]\nport = 39540\n", "r.toml");
    ASSERT_TRUE(parsed) << parsed.error().message;
    EXPECT_TRUE(parsed->outputs.empty());  // not enabled
    parsed =
        parse_config(base +
                         "[outputs.vmc]\nenabled = true\n[outputs.vrchat]\nenabled = true\nhost = \"192.168.1.20\"\n"
                         "trackers = [\"hip\", \"chest\", \"right_elbow\"]\nhead_yaw = true\nevery = 2\n",
                     "r.toml");
    ASSERT_TRUE(parsed) << parsed.error().message;
    ASSERT_EQ(parsed->outputs.size(), 2u);
    const auto* vmc = std::get_if<VmcConfig>(&parsed->outputs[0]);
    const auto* vrchat = std::get_if<VrchatConfig>(&parsed->outputs[1]);
    ASSERT_TRUE(vmc && vrchat);
    EXPECT_EQ(vmc->target.port, 39539);
    EXPECT_EQ(vrchat->target.port, 9000);
    EXPECT_EQ(vrchat->target.host, "192.168.1.20");
    EXPECT_EQ(vrchat->trackers, 0b10100001u);
    EXPECT_EQ(vrchat->target.every, 2);
    EXPECT_TRUE(vrchat->head_yaw);

    const auto expect_error = [&](const std::string& text, const std::string& needle) {
        auto bad = parse_config(base + text, "r.toml");
        ASSERT_FALSE(bad) << text;
        EXPECT_NE(bad.error().message.find(needle), std::string::npos) << bad.error().message;
    };
    expect_error("[outputs.vmc]\nport = 70000\n", "r.toml:7: 'outputs.vmc.port' must be a number from 1 to 65535");
    expect_error("[outputs.vrchat]\ntrackers = [\"tail\"]\n", "'outputs.vrchat.trackers' names an unknown tracker");
    expect_error("[outputs.vmc]\ntrackers = [\"hip\"]\n", "unknown key 'outputs.vmc.trackers'");
    expect_error("[outputs.vmc]\nhost = \"a b\"\n", "'outputs.vmc.host' must be a host name or an IP address");
    expect_error("[outputs.solar]\nenabled = true\n", "unknown key 'outputs.solar' (known here: vmc, vrchat, solarxr)");
}
