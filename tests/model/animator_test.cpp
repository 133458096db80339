// SPDX-License-Identifier: Apache-2.0
#include "relia/model/animator.hpp"
#include "random_weights.hpp"
#include "relia/model/features.hpp"
#include "relia/model/weights.hpp"

#include <cstring>
#include <gtest/gtest.h>
#include <limits>
#include <numbers>
#include <random>

using namespace relia;
using namespace relia::model;
using relia::testing::random_weights;

namespace {

// Tracker poses of a moving body, optionally moved and turned about +y.
std::vector<TrackerInput> body_stream(int frames, const Eigen::Vector3f& shift, float yaw, bool lose = true)
{
    const Skeleton skeleton;
    const Eigen::Quaternionf turn(Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitY()));
    std::vector<TrackerInput> stream;
    for (int f = 0; f < frames; ++f) {
        LocalPose pose = LocalPose::rest(Eigen::Vector3f(0.2f * std::sin(0.03f * f), 0.95f, 0.02f * f));
        pose.rotations[0] = Eigen::Quaternionf(Eigen::AngleAxisf(0.4f * std::sin(0.02f * f), Eigen::Vector3f::UnitY()));
        pose.rotations[16] =
            Eigen::Quaternionf(Eigen::AngleAxisf(-1.2f + 0.4f * std::sin(0.1f * f), Eigen::Vector3f::UnitZ()));
        pose.rotations[15] =
            Eigen::Quaternionf(Eigen::AngleAxisf(0.2f * std::sin(0.05f * f), Eigen::Vector3f::UnitX()));
        const GlobalPose g = skeleton.forward(pose);
        TrackerInput in;
        for (int r = 0; r < 3; ++r) {
            in.poses[r] = {turn * g.positions[kTrackerJoint[r]] + shift, turn * g.rotations[kTrackerJoint[r]]};
            const bool lost = lose && ((f % 7 == 3 && r == 1) || (f >= 40 && f < 55));
            if (!lost) in.valid_mask |= role_bit(r);
        }
        stream.push_back(in);
    }
    return stream;
}

}  // namespace

TEST(Features, HandMadeTrackerPoses)
{
    // Head at (1, 1.6, 2) facing +x (yaw +90 degrees), left hand 0.5 m in front
    // of it and 0.6 m lower, right hand lost.
    const Eigen::Quaternionf facing_x(Eigen::AngleAxisf(std::numbers::pi_v<float> / 2, Eigen::Vector3f::UnitY()));
    TrackerInput in;
    in.poses[0] = {Eigen::Vector3f(1.0f, 1.6f, 2.0f), facing_x};
    in.poses[1] = {Eigen::Vector3f(1.5f, 1.0f, 2.0f), facing_x};
    in.valid_mask = 0b011;
    FeatureBuilder builder(3);
    float f[feature_count(3)];
    CanonicalFrame frame;
    builder.push(in, f, frame);
    EXPECT_NEAR(frame.yaw, std::numbers::pi_v<float> / 2, 1e-6f);
    EXPECT_TRUE(frame.origin.isApprox(Eigen::Vector3f(1.0f, 0.0f, 2.0f)));
    // Head: canonical orientation identity, at (0, 1.6, 0), no velocity yet.
    const float identity6[6] = {1, 0, 0, 0, 1, 0};
    for (int k = 0; k < 6; ++k) EXPECT_NEAR(f[k], identity6[k], 1e-6f);
    for (int k = 0; k < 6; ++k) EXPECT_NEAR(f[6 + k], identity6[k], 1e-6f);
    EXPECT_NEAR(f[12], 0.0f, 1e-6f);
    EXPECT_NEAR(f[13], 1.6f, 1e-6f);
    EXPECT_NEAR(f[14], 0.0f, 1e-6f);
    // Left hand: in front of the head is canonical +z.
    EXPECT_NEAR(f[18 + 12], 0.0f, 1e-6f);
    EXPECT_NEAR(f[18 + 13], 1.0f, 1e-6f);
    EXPECT_NEAR(f[18 + 14], 0.5f, 1e-6f);
    // Right hand lost: all zero, validity 0.
    for (int k = 0; k < 18; ++k) EXPECT_EQ(f[36 + k], 0.0f);
    EXPECT_EQ(f[54], 1.0f);
    EXPECT_EQ(f[55], 1.0f);
    EXPECT_EQ(f[56], 0.0f);

    // Next frame: the head moves 0.1 m forward (world +x); the right hand is
    // back, but its velocity must not span the gap.
    in.poses[0].position.x() += 0.1f;
    in.poses[2] = {Eigen::Vector3f(0.5f, 1.0f, 2.0f), facing_x};
    in.valid_mask = 0b111;
    builder.push(in, f, frame);
    EXPECT_NEAR(f[15], 0.0f, 1e-6f);
    EXPECT_NEAR(f[17], 0.1f, 1e-6f);  // forward is canonical +z
    for (int k = 0; k < 3; ++k) EXPECT_EQ(f[36 + 15 + k], 0.0f);
}

TEST(Features, HeldFrameWhileTheHeadIsLost)
{
    FeatureBuilder builder(3);
    float f[feature_count(3)];
    CanonicalFrame frame;
    TrackerInput in;
    in.poses[0] = {Eigen::Vector3f(2.0f, 1.7f, -1.0f), Eigen::Quaternionf::Identity()};
    in.valid_mask = 0b001;
    builder.push(in, f, frame);
    in.poses[0].position = Eigen::Vector3f(50.0f, 0.0f, 0.0f);  // garbage while lost
    in.valid_mask = 0;
    builder.push(in, f, frame);
    EXPECT_TRUE(frame.origin.isApprox(Eigen::Vector3f(2.0f, 0.0f, -1.0f)));
}

TEST(Animator, OutputFollowsTheUserAroundTheRoom)
{
    // Invariance: the same motion shifted and turned about +y gives the same
    // body, shifted and turned: the network's own output, and what the
    // corrections after it make of it.
    for (const bool corrections : {false, true}) {
        Animator a(random_weights(*find_config("tiny")));
        a.set_corrections(corrections);
        Animator b = a;
        const Eigen::Vector3f shift(3.0f, 0.0f, -2.0f);
        const float yaw = 2.1f;
        const Eigen::Quaternionf turn(Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitY()));
        const auto plain = body_stream(120, Eigen::Vector3f::Zero(), 0.0f);
        const auto moved = body_stream(120, shift, yaw);
        double worst_position = 0, worst_rotation = 0;
        for (std::size_t t = 0; t < plain.size(); ++t) {
            const BodyPose& p = a.step(plain[t]);
            const BodyPose& q = b.step(moved[t]);
            for (int j = 0; j < kJointCount; ++j) {
                worst_position =
                    std::max(worst_position, double((turn * p.positions[j] + shift - q.positions[j]).norm()));
                const Eigen::Matrix3f expected = (turn * p.global_rotations[j]).toRotationMatrix();
                worst_rotation =
                    std::max(worst_rotation,
                             double((expected - q.global_rotations[j].toRotationMatrix()).cwiseAbs().maxCoeff()));
            }
        }
        EXPECT_LT(worst_position, 1e-4) << corrections;
        // The random network sometimes points an arm straight away from its
        // controller, where the anchoring's aim (the shortest turn between
        // two nearly opposite directions) magnifies rounding: 1e-3 then.
        EXPECT_LT(worst_rotation, corrections ? 1e-3 : 1e-4) << corrections;
    }
}

TEST(Animator, TheBodyDoesNotDependOnWhereTheRoomsOriginIsFromTheFirstFrame)
{
    // The same recording placed at random headings and offsets, the head lost
    // for its first 20 frames (a headset not yet tracking) while the hands
    // are seen: the same body relative to the head, from the first frame on.
    const Animator reference(random_weights(*find_config("tiny"), 8));
    const auto late_head = [](std::vector<TrackerInput> stream) {
        for (int f = 0; f < 20; ++f) stream[f].valid_mask &= static_cast<std::uint8_t>(~role_bit(0));
        return stream;
    };
    const auto plain = late_head(body_stream(90, Eigen::Vector3f::Zero(), 0.0f, false));
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> heading(-3.14159f, 3.14159f), offset(-6.0f, 6.0f);
    for (int placement = 0; placement < 5; ++placement) {
        const float yaw = heading(rng);
        const Eigen::Vector3f shift(offset(rng), 0.0f, offset(rng));
        const Eigen::Quaternionf turn(Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitY()));
        const auto moved = late_head(body_stream(90, shift, yaw, false));
        Animator a = reference, b = reference;
        double worst = 0;
        for (std::size_t t = 0; t < plain.size(); ++t) {
            const BodyPose& p = a.step(plain[t]);
            const BodyPose& q = b.step(moved[t]);
            // Relative to the (true) head; before the head is seen both are the rest pose at the origin.
            const bool placed = t >= 20;
            const Eigen::Vector3f head_p = placed ? plain[t].poses[0].position : Eigen::Vector3f::Zero();
            const Eigen::Vector3f head_q = placed ? moved[t].poses[0].position : Eigen::Vector3f::Zero();
            const Eigen::Quaternionf view = placed ? turn : Eigen::Quaternionf::Identity();
            for (int j = 0; j < kJointCount; ++j)
                worst = std::max(worst, double((view * (p.positions[j] - head_p) - (q.positions[j] - head_q)).norm()));
            EXPECT_EQ(p.predicted, !placed) << t;
        }
        EXPECT_LT(worst, 1e-4) << "yaw " << yaw << ", offset " << shift.transpose();
    }
}

TEST(Animator, ThousandFramesWithoutTrackersStayFinite)
{
    Animator animator(random_weights(*find_config("tiny"), 4));
    const auto stream = body_stream(50, Eigen::Vector3f::Zero(), 0.0f, false);
    for (const TrackerInput& in : stream) animator.step(in);
    TrackerInput nothing;
    for (int t = 0; t < 1000; ++t) {
        const BodyPose& pose = animator.step(nothing);
        ASSERT_TRUE(pose.predicted);
        ASSERT_EQ(pose.valid_trackers, 0);
        for (int j = 0; j < kJointCount; ++j) {
            ASSERT_TRUE(pose.positions[j].allFinite()) << "frame " << t;
            ASSERT_TRUE(pose.local_rotations[j].coeffs().allFinite()) << "frame " << t;
            ASSERT_NEAR(pose.local_rotations[j].norm(), 1.0f, 1e-4f);
        }
    }
}

TEST(Animator, NaNTrackerPosesCountAsLost)
{
    Animator animator(random_weights(*find_config("tiny"), 6));
    auto stream = body_stream(20, Eigen::Vector3f::Zero(), 0.0f, false);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    stream[10].poses[1].position.x() = nan;
    stream[11].poses[0].orientation.coeffs().setConstant(nan);
    stream[12].poses[2].orientation.coeffs().setZero();
    for (std::size_t t = 0; t < stream.size(); ++t) {
        const BodyPose& pose = animator.step(stream[t]);
        EXPECT_EQ(pose.valid_trackers, t >= 10 && t <= 12 ? 2 : 3) << t;
        for (int j = 0; j < kJointCount; ++j) ASSERT_TRUE(pose.positions[j].allFinite()) << t;
    }
}

TEST(Animator, ResetForgetsTheSession)
{
    Animator animator(random_weights(*find_config("tiny"), 5));
    const auto stream = body_stream(30, Eigen::Vector3f::Zero(), 0.0f);
    std::vector<Eigen::Vector3f> first, second;
    for (const auto& in : stream) first.push_back(animator.step(in).positions[20]);
    animator.reset();
    for (const auto& in : stream) second.push_back(animator.step(in).positions[20]);
    for (std::size_t t = 0; t < first.size(); ++t) EXPECT_TRUE(first[t].isApprox(second[t], 1e-6f)) << t;
}

TEST(Animator, LoadsTheShippedDefaultModel)
{
    auto animator = Animator::load(default_weights_path());
    ASSERT_TRUE(animator) << animator.error().message;
    EXPECT_EQ(animator->config().name, "default");
}

TEST(Weights, RoundTripAndEveryRejection)
{
    const Weights w = random_weights(*find_config("tiny"));
    const auto bytes = serialize_weights(w);
    auto back = parse_weights(bytes, "tiny.rlw");
    ASSERT_TRUE(back) << back.error().message;
    ASSERT_EQ(back->tensors.size(), w.tensors.size());
    EXPECT_EQ(back->tensors[3].values, w.tensors[3].values);
    EXPECT_EQ(back->config, w.config);

    const auto expect_error = [](std::vector<std::byte> b, const std::string& needle) {
        auto r = parse_weights(b, "bad.rlw");
        ASSERT_FALSE(r);
        EXPECT_NE(r.error().message.find(needle), std::string::npos) << r.error().message;
    };
    auto truncated = bytes;
    truncated.resize(bytes.size() / 2);
    expect_error(truncated, "checksum");
    auto corrupted = bytes;
    corrupted[bytes.size() - 100] ^= std::byte{0x40};
    expect_error(corrupted, "checksum mismatch");
    auto newer = bytes;
    newer[8] = std::byte{kWeightsVersion + 1};
    expect_error(newer, "newer");
    auto magic = bytes;
    magic[0] = std::byte{'X'};
    expect_error(magic, "at byte offset 0");

    // A mismatched shape is named (the checksum is recomputed so it gets that far).
    Weights wrong = w;
    wrong.tensors[2].shape = {wrong.tensors[2].shape[1], wrong.tensors[2].shape[0]};
    expect_error(serialize_weights(wrong), "tensor \"" + w.tensors[2].name + "\" has shape");
    Weights missing = w;
    missing.tensors.pop_back();
    expect_error(serialize_weights(missing), "tensor \"decoder.out.bias\" is missing");
    Weights other = w;
    other.config.width = 32;
    expect_error(serialize_weights(other), "has shape");
}

TEST(Weights, TheContactHeadIsOptionalWholeAndVersionTwo)
{
    const Weights body = random_weights(*find_config("tiny"));
    const Weights with_head = random_weights(*find_config("tiny"), 1, 0.1f, /*contact_head=*/true);
    EXPECT_FALSE(body.has_contact_head());
    ASSERT_TRUE(with_head.has_contact_head());
    // A file without the head stays version 1, which builds from before it read.
    const auto plain = serialize_weights(body);
    EXPECT_EQ(plain[8], std::byte{kFirstWeightsVersion});
    const auto bytes = serialize_weights(with_head);
    EXPECT_EQ(bytes[8], std::byte{kWeightsVersion});
    auto back = parse_weights(bytes, "contact.rlw");
    ASSERT_TRUE(back) << back.error().message;
    ASSERT_TRUE(back->has_contact_head());
    EXPECT_EQ(back->tensors.size(), with_head.tensors.size());
    EXPECT_EQ(back->tensors.back().values, with_head.tensors.back().values);
    // Part of a head is refused, naming what is missing.
    Weights partial = with_head;
    partial.tensors.erase(partial.tensors.end() - 2);
    auto refused = parse_weights(serialize_weights(partial), "partial.rlw");
    ASSERT_FALSE(refused);
    EXPECT_NE(refused.error().message.find("contact head is incomplete: tensor \"contact.out.weight\" is missing"),
              std::string::npos)
        << refused.error().message;
    // The body moves the same with the head or without it (the head feeds nothing back), and only
    // the head's weights carry each foot's probability.
    Animator a(body), b(with_head);
    a.set_grounding(false);
    b.set_grounding(false);
    TrackerInput in;
    in.valid_mask = 0x07;
    for (int r = 0; r < 3; ++r)
        in.poses[r] = {Eigen::Vector3f(0.2f * static_cast<float>(r) - 0.2f, 1.2f + 0.3f * (r == 0), 0.1f),
                       Eigen::Quaternionf::Identity()};
    for (int frame = 0; frame < 5; ++frame) {
        const BodyPose& pa = a.step(in);
        const BodyPose& pb = b.step(in);
        EXPECT_FALSE(pa.contact_learned);
        ASSERT_TRUE(pb.contact_learned);
        for (int j = 0; j < kJointCount; ++j) EXPECT_LT((pa.positions[j] - pb.positions[j]).norm(), 1e-6f) << j;
        for (float p : pb.contact_probability) {
            EXPECT_GT(p, 0.0f);
            EXPECT_LT(p, 1.0f);
        }
    }
    b.set_learned_contact(false);
    EXPECT_FALSE(b.step(in).contact_learned);
}
