// SPDX-License-Identifier: Apache-2.0
#include "relia/train/augmentation.hpp"
#include "relia/train/trainer.hpp"
#include "sample_clips.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <unistd.h>

using namespace relia;
using relia::testing::sample_clips;
namespace fs = std::filesystem;

namespace {

const Eigen::Matrix3f kMirror = Eigen::Vector3f(-1, 1, 1).asDiagonal();

float angle_between(const Eigen::Quaternionf& a, const Eigen::Quaternionf& b) { return a.angularDistance(b); }

// A pose far from symmetric: every joint turned its own way.
LocalPose twisted_pose()
{
    LocalPose pose;
    for (int j = 0; j < kJointCount; ++j)
        pose.rotations[j] = Eigen::Quaternionf(
            Eigen::AngleAxisf(0.3f + 0.11f * j, Eigen::Vector3f(0.2f * j - 1.0f, 1.0f, 0.5f - 0.1f * j).normalized()));
    pose.root_position = {0.4f, 0.9f, -1.3f};
    return pose;
}

}  // namespace

TEST(Augmentation, MirroringTwiceIsTheIdentity)
{
    const LocalPose pose = twisted_pose();
    const LocalPose twice = train::mirror_pose(train::mirror_pose(pose));
    for (int j = 0; j < kJointCount; ++j) EXPECT_LT(angle_between(twice.rotations[j], pose.rotations[j]), 1e-6f) << j;
    EXPECT_LT((twice.root_position - pose.root_position).norm(), 1e-7f);
    // And it is not the identity once.
    EXPECT_GT(angle_between(train::mirror_pose(pose).rotations[1], pose.rotations[1]), 0.1f);
}

TEST(Augmentation, MirroredForwardKinematicsIsTheMirrorOfForwardKinematics)
{
    const Skeleton skeleton;
    const LocalPose pose = twisted_pose();
    const GlobalPose original = skeleton.forward(pose);
    const GlobalPose mirrored = skeleton.forward(train::mirror_pose(pose));
    // SMPL's mean shape is symmetric to a few millimetres: the mirrored body's
    // joints can be off by at most the asymmetry of the bones above them.
    std::array<float, kJointCount> bound{};
    for (int j = 0; j < kJointCount; ++j) {
        const float asymmetry =
            (skeleton.bone_offset(j) - kMirror * skeleton.bone_offset(train::kMirrorJoint[j])).norm();
        bound[j] = (kParents[j] < 0 ? 0.0f : bound[kParents[j]]) + asymmetry;
    }
    for (int j = 0; j < kJointCount; ++j) {
        const int other = train::kMirrorJoint[j];
        const Eigen::Matrix3f expected = kMirror * original.rotations[other].toRotationMatrix() * kMirror;
        EXPECT_LT((mirrored.rotations[j].toRotationMatrix() - expected).norm(), 1e-5f) << kJointNames[j];
        EXPECT_LE((mirrored.positions[j] - kMirror * original.positions[other]).norm(), bound[j] + 1e-5f)
            << kJointNames[j];
    }
    EXPECT_LT(bound[joints::kLeftWrist], 0.05f);  // the bound itself is small
}

TEST(Augmentation, SpeedChangesKeepTheRecordingValid)
{
    const auto clips = sample_clips();
    const std::vector<LocalPose>& frames = clips[0].frames;
    for (double speed : {0.7, 1.0, 1.37, 1.4}) {
        const int count = 64;
        const int needed = train::source_frames_for(count, speed);
        ASSERT_LE(needed, static_cast<int>(frames.size()));
        // Enough source frames for the last output frame, and not one more.
        EXPECT_GE(needed - 1, (count - 1) * speed - 1e-9);
        EXPECT_LT(needed - 2, (count - 1) * speed);
        std::vector<LocalPose> out(count);
        train::change_speed(std::span(frames).first(needed), speed, out);
        for (const LocalPose& pose : out) {
            EXPECT_TRUE(pose.root_position.allFinite());
            for (const Eigen::Quaternionf& q : pose.rotations) EXPECT_NEAR(q.norm(), 1.0f, 1e-5f);
        }
        // The first frame is the source's first, the last the source at (count - 1) * speed.
        EXPECT_LT(angle_between(out[0].rotations[16], frames[0].rotations[16]), 1e-6f);
        const double end = (count - 1) * speed;
        const auto before = static_cast<std::size_t>(end);
        const float t = static_cast<float>(end - before);
        EXPECT_LT((out.back().root_position - ((1 - t) * frames[before].root_position +
                                               t * frames[std::min(before + 1, frames.size() - 1)].root_position))
                      .norm(),
                  1e-5f);
        if (speed == 1.0) {
            for (int k = 0; k < count; ++k) EXPECT_EQ(out[k].root_position, frames[k].root_position);
        }
    }
    // Twice the speed: every other frame.
    std::vector<LocalPose> fast(10);
    train::change_speed(std::span(frames).first(train::source_frames_for(10, 2.0)), 2.0, fast);
    for (int k = 0; k < 10; ++k) EXPECT_LT((fast[k].root_position - frames[2 * k].root_position).norm(), 1e-6f);
}

TEST(Augmentation, NamesParseAndUnknownOnesAreRefused)
{
    auto all = train::Augmentation::parse("all");
    ASSERT_TRUE(all);
    EXPECT_EQ(all->to_string(), "mirror,speed,height,placement,calibration");
    auto some = train::Augmentation::parse("speed,mirror");
    ASSERT_TRUE(some);
    EXPECT_EQ(some->to_string(), "mirror,speed");
    EXPECT_EQ(train::Augmentation::parse("none")->to_string(), "none");
    auto bad = train::Augmentation::parse("mirror,flip");
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().message.find("\"flip\""), std::string::npos) << bad.error().message;
}

TEST(Augmentation, DrawsStayInTheirRangesAndPlacementMovesOnlyTheRoot)
{
    std::mt19937_64 rng(7);
    const auto all = *train::Augmentation::parse("all");
    const Skeleton skeleton;
    for (int i = 0; i < 200; ++i) {
        const train::SequenceAugmentation a = train::SequenceAugmentation::draw(all, rng);
        EXPECT_GE(a.speed, 0.7);
        EXPECT_LE(a.speed, 1.4);
        EXPECT_GE(a.scale * Skeleton::kMeanShapeHeight, 1.5f - 1e-5f);
        EXPECT_LE(a.scale * Skeleton::kMeanShapeHeight, 2.0f + 1e-5f);
        for (const RigidPose& c : a.calibration) {
            EXPECT_LE(c.position.norm(), 0.04f + 1e-6f);
            EXPECT_LE(Eigen::AngleAxisf(c.orientation).angle(), 15.0f * 3.14159265f / 180.0f + 1e-5f);
        }
        // Placement turns and moves the body as a whole: its shape is unchanged.
        const LocalPose pose = twisted_pose();
        LocalPose scaled = pose;
        scaled.root_position *= a.scale;
        const GlobalPose before = Skeleton(a.scale).forward(scaled);
        const GlobalPose after = Skeleton(a.scale).forward(a.apply(pose));
        const Eigen::Quaternionf turn(Eigen::AngleAxisf(a.yaw, Eigen::Vector3f::UnitY()));
        for (int j = 0; j < kJointCount; ++j) {
            const int source = a.mirrored ? train::kMirrorJoint[j] : j;
            const Eigen::Vector3f p =
                a.mirrored ? Eigen::Vector3f(kMirror * before.positions[source]) : before.positions[source];
            // The mean shape is symmetric to 5 cm at the wrists (see above).
            EXPECT_LT((after.positions[j] - (turn * p + a.offset)).norm(), a.mirrored ? 0.05f * a.scale : 1e-4f);
        }
    }
    // Off: nothing drawn changes the sequence.
    const train::SequenceAugmentation none = train::SequenceAugmentation::draw({}, rng);
    EXPECT_FALSE(none.mirrored);
    EXPECT_EQ(none.speed, 1.0);
    EXPECT_EQ(none.scale, 1.0f);
    EXPECT_EQ(none.tracker(1, {Eigen::Vector3f(1, 2, 3), Eigen::Quaternionf::Identity()}).position,
              Eigen::Vector3f(1, 2, 3));
}

TEST(Augmentation, TheTrainerTrainsWithEveryAugmentation)
{
    const fs::path dir = fs::path(::testing::TempDir()) / ("relia-augment-test-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    train::TrainOptions o = relia::testing::tiny_options(dir, 40);
    o.augmentation = *train::Augmentation::parse("all");
    auto result = train::train(sample_clips(), o);
    ASSERT_TRUE(result) << result.error().message;
    EXPECT_TRUE(std::isfinite(result->last.total));
    EXPECT_LT(result->last.total, 0.8 * result->first.total)
        << "first " << result->first.total << ", last " << result->last.total;

    // Fine-tuning from exported weights starts where they left off.
    const fs::path weights_file = dir / "start.rlw";
    auto weights = train::load_run(dir);
    ASSERT_TRUE(weights);
    ASSERT_TRUE(model::write_weights(*weights, weights_file));
    train::TrainOptions tune = o;
    tune.run_dir = dir / "tune";
    tune.iterations = 10;
    tune.initial_weights = weights_file;
    auto tuned = train::train(sample_clips(), tune);
    ASSERT_TRUE(tuned) << tuned.error().message;
    EXPECT_LT(tuned->first.total, 0.9 * result->first.total);
    fs::remove_all(dir);
}
