// SPDX-License-Identifier: Apache-2.0
#include "relia/train/trainer.hpp"
#include "relia/model/animator.hpp"
#include "relia/replay/recording.hpp"
#include "sample_clips.hpp"

#include <filesystem>
#include <gtest/gtest.h>

#include <fstream>
#include <unistd.h>

using namespace relia;
using relia::testing::sample_clips;
using relia::testing::tiny_options;
namespace fs = std::filesystem;

TEST(Trainer, LossFallsOnATinyConfigAndTheRunResumes)
{
    const fs::path dir = fs::path(::testing::TempDir()) / ("relia-train-test-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const auto clips = sample_clips();
    ASSERT_GE(clips.size(), 8u);
    auto first = train::train(clips, tiny_options(dir, 60));
    ASSERT_TRUE(first) << first.error().message;
    EXPECT_EQ(first->iterations_done, 60);
    // The first 10 iterations' mean loss against the last 10's.
    EXPECT_LT(first->last.total, 0.7 * first->first.total)
        << "first " << first->first.total << ", last " << first->last.total;
    EXPECT_GT(first->validation_mpjpe_cm, 0.0);
    EXPECT_LT(first->validation_mpjpe_cm, 100.0);

    // Resume: the run continues from its checkpoint to the new total.
    std::vector<std::string> lines;
    auto options = tiny_options(dir, 70);
    options.log = [&](const std::string& line) { lines.push_back(line); };
    auto second = train::train(clips, options);
    ASSERT_TRUE(second) << second.error().message;
    EXPECT_EQ(second->iterations_done, 70);
    ASSERT_FALSE(lines.empty());
    EXPECT_NE(lines.front().find("resuming"), std::string::npos) << lines.front();
    EXPECT_NE(lines.back().find("iter 70/70"), std::string::npos) << lines.back();

    // The exported checkpoint is a valid weights file of the run's config.
    auto weights = train::load_run(dir);
    ASSERT_TRUE(weights) << weights.error().message;
    EXPECT_EQ(weights->config.name, "tiny");
    model::Animator animator(*weights);
    EXPECT_GT(train::streaming_mpjpe_cm(animator, {&clips[0]}), 0.0);

    // Another config in the same folder is refused, not mixed.
    auto mixed = tiny_options(dir, 80);
    mixed.config = *model::find_config("default");
    EXPECT_FALSE(train::train(clips, mixed));

    // A damaged checkpoint is an error naming the file, not an exception.
    std::ofstream(dir / "optimizer.pt") << "not a checkpoint";
    auto damaged = train::train(clips, tiny_options(dir, 80));
    ASSERT_FALSE(damaged);
    EXPECT_NE(damaged.error().message.find((dir / "optimizer.pt").string() + ": cannot read the optimizer state"),
              std::string::npos)
        << damaged.error().message;
    std::ofstream(dir / "parameters.pt") << "not a checkpoint";
    EXPECT_FALSE(train::load_run(dir));
    EXPECT_NE(train::load_run(dir).error().message.find("cannot read the checkpoint"), std::string::npos);
}

TEST(Trainer, GradientsAreClippedToTheGivenNorm)
{
    // Clipped to a norm far below Adam's epsilon, the steps vanish and the
    // loss stays where it started (unclipped it falls by a third in 60
    // iterations: the test above).
    const fs::path dir = fs::path(::testing::TempDir()) / ("relia-clip-test-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    auto options = tiny_options(dir, 60);
    options.max_grad_norm = 1e-14;
    auto clipped = train::train(sample_clips(), options);
    ASSERT_TRUE(clipped) << clipped.error().message;
    EXPECT_GT(clipped->last.total, 0.9 * clipped->first.total)
        << "first " << clipped->first.total << ", last " << clipped->last.total;
    fs::remove_all(dir);
}

TEST(Trainer, TheNetworkIsFedItsInputsThroughTheDropoutBridgeAsAtRunTime)
{
    // A left hand moving and turning at constant velocity, lost for 1 frame
    // (10) and for 10 (20-29): the bridge predicts it exactly for its first 6
    // lost frames, so what the network is fed there is what it would be fed
    // measured; from the 7th the hand is lost to the network.
    constexpr int kTrackers = 3;
    const int features = model::feature_count(kTrackers);
    const int left = static_cast<int>(TrackerRole::LeftHand);
    const int left_validity = kTrackers * model::kTrackerFeatures + left;
    const auto input_at = [](int t) {
        model::TrackerInput in;
        in.poses[0].position = {0.0f, 1.7f, 0.0f};
        in.poses[1].position = {0.3f + 0.01f * t, 1.0f, 0.2f - 0.005f * t};
        in.poses[1].orientation = Eigen::Quaternionf(Eigen::AngleAxisf(0.02f * t, Eigen::Vector3f::UnitX()));
        in.poses[2].position = {-0.3f, 1.0f, 0.2f};
        in.valid_mask = kHeadAndHands;
        return in;
    };
    const auto lost_at = [](int t) { return t == 10 || (t >= 20 && t < 30); };
    train::TrainingFeed measured(kTrackers, true), bridged(kTrackers, true), unbridged(kTrackers, false);
    std::vector<float> a(features), b(features), c(features);
    model::CanonicalFrame frame;
    for (int t = 0; t < 40; ++t) {
        model::TrackerInput in = input_at(t), lost = in;
        if (lost_at(t)) lost.valid_mask &= static_cast<std::uint8_t>(~role_bit(TrackerRole::LeftHand));
        measured.push(in, a.data(), frame);
        bridged.push(lost, b.data(), frame);
        unbridged.push(lost, c.data(), frame);
        const bool predicted = lost_at(t) && !(t >= 26 && t < 30);
        if (!lost_at(t) || predicted) {
            // Velocities need two frames measured or bridged in a row.
            if (t == 30) continue;
            for (int k = 0; k < features; ++k) {
                ASSERT_NEAR(b[k], a[k], 1e-5f) << "frame " << t << ", feature " << k;
            }
        } else {
            EXPECT_EQ(b[left_validity], 0.0f) << "frame " << t;
        }
        if (lost_at(t)) {
            EXPECT_EQ(c[left_validity], 0.0f) << "frame " << t;
        }
    }
}

TEST(Trainer, AResumedRunKeepsWhatTheNetworkIsFed)
{
    // A run trained without returns is not resumed with them: the error names
    // the file and says what to do; the same flags resume it.
    const fs::path dir = fs::path(::testing::TempDir()) / ("relia-recipe-test-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const auto clips = sample_clips();
    ASSERT_TRUE(train::train(clips, tiny_options(dir, 10)));
    auto changed = tiny_options(dir, 20);
    changed.loss_returns = true;
    auto refused = train::train(clips, changed);
    ASSERT_FALSE(refused);
    EXPECT_NE(refused.error().message.find((dir / "recipe.txt").string() + ": this run was trained with"),
              std::string::npos)
        << refused.error().message;
    EXPECT_NE(refused.error().message.find("--loss-returns"), std::string::npos) << refused.error().message;
    auto bridge_off = tiny_options(dir, 20);
    bridge_off.dropout_bridge = false;
    EXPECT_FALSE(train::train(clips, bridge_off));
    auto smoother = tiny_options(dir, 20);
    smoother.acceleration_weight = 1.0;
    EXPECT_FALSE(train::train(clips, smoother));
    auto same = train::train(clips, tiny_options(dir, 20));
    ASSERT_TRUE(same) << same.error().message;
    EXPECT_EQ(same->iterations_done, 20);
    fs::remove_all(dir);
}

TEST(Trainer, TheFloorLossAddsAPositiveTermToTheTotalAndIsPartOfTheRecipe)
{
    // As for the acceleration loss: the first iteration's losses come before
    // any step, so the floor term is all that differs. Untrained, the body's
    // feet are under the floor or sliding, so the term is above zero.
    const fs::path dir = fs::path(::testing::TempDir()) / ("relia-floor-test-" + std::to_string(::getpid()));
    const auto clips = sample_clips();
    const auto run = [&](double weight) {
        fs::remove_all(dir);
        auto o = tiny_options(dir, 1);
        o.floor_weight = weight;
        o.log_every = 1;
        return train::train(clips, o);
    };
    constexpr double kWeight = 10.0;
    const auto plain = run(0.0);
    ASSERT_TRUE(plain) << plain.error().message;
    const auto weighted = run(kWeight);
    ASSERT_TRUE(weighted) << weighted.error().message;
    EXPECT_DOUBLE_EQ(weighted->first.fk_position, plain->first.fk_position);
    EXPECT_DOUBLE_EQ(weighted->first.acceleration, plain->first.acceleration);
    const double floor_term = (weighted->first.total - plain->first.total) / kWeight;
    EXPECT_GT(floor_term, 1e-4);
    EXPECT_LT(floor_term, 1.0);  // metres: under the floor by less than a metre, sliding less than one a frame
    // A run trained with it resumes only with it.
    auto without = tiny_options(dir, 2);
    const auto refused = train::train(clips, without);
    ASSERT_FALSE(refused);
    EXPECT_NE(refused.error().message.find("floor loss"), std::string::npos) << refused.error().message;
    fs::remove_all(dir);
}

TEST(Trainer, TheAccelerationLossAddsToTheTotalAndSmoothsTheBody)
{
    // The first iteration's losses come before any step: the same batch and
    // weights, so the weighted term is all that differs.
    const fs::path dir = fs::path(::testing::TempDir()) / ("relia-acceleration-test-" + std::to_string(::getpid()));
    const auto clips = sample_clips();
    const auto run = [&](double weight, int iterations) {
        fs::remove_all(dir);
        auto o = tiny_options(dir, iterations);
        o.acceleration_weight = weight;
        o.log_every = 1;
        auto result = train::train(clips, o);
        fs::remove_all(dir);
        return result;
    };
    constexpr double kWeight = 20.0;
    const auto plain = run(0.0, 1), weighted = run(kWeight, 1);
    ASSERT_TRUE(plain && weighted);
    EXPECT_GT(plain->first.acceleration, 0.0);
    EXPECT_DOUBLE_EQ(weighted->first.acceleration, plain->first.acceleration);
    EXPECT_DOUBLE_EQ(weighted->first.fk_position, plain->first.fk_position);
    EXPECT_NEAR(weighted->first.total, plain->first.total + kWeight * plain->first.acceleration, 1e-6);

    // Trained with it, the body's acceleration is nearer the truth's than trained without.
    constexpr int kIterations = 40;
    const auto plain_run = run(0.0, kIterations), weighted_run = run(kWeight, kIterations);
    ASSERT_TRUE(plain_run && weighted_run);
    EXPECT_LT(weighted_run->last.acceleration, plain_run->last.acceleration);
}

TEST(WindowedBaseline, TrainsAndItsBatchedRunMatchesStepping)
{
    const fs::path dir = fs::temp_directory_path() / ("relia-window-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    train::TrainOptions o = tiny_options(dir, 30);
    o.windowed = train::WindowedConfig{"window", 3, 8, 16, 1, 2, 32};
    const auto clips = sample_clips();
    auto result = train::train(clips, o);
    ASSERT_TRUE(result) << result.error().message;
    EXPECT_LT(result->last.total, result->first.total);
    ASSERT_TRUE(train::is_windowed_run(dir));
    auto network = train::load_windowed_run(dir);
    ASSERT_TRUE(network) << network.error().message;
    ASSERT_TRUE(network->save(dir / "baseline.pt").ok());
    auto loaded = train::WindowedNetwork::load(dir / "baseline.pt");
    ASSERT_TRUE(loaded) << loaded.error().message;
    EXPECT_EQ(loaded->config(), *o.windowed);

    // The same poses stepping frame by frame and batched, losses included.
    Skeleton skeleton;
    std::vector<model::TrackerInput> inputs;
    for (std::size_t f = 0; f < 120; ++f) {
        const GlobalPose g = skeleton.forward(clips[0].frames[f]);
        model::TrackerInput in;
        for (int r = 0; r < 3; ++r) in.poses[r] = g.joint(kTrackerJoint[r]);
        in.valid_mask = f % 40 < 25 ? 0b111 : (f % 3 ? 0b001 : 0);
        inputs.push_back(in);
    }
    train::WindowedAnimator stepper(*loaded), batcher(*loaded);
    std::vector<model::BodyPose> batched;
    batcher.run(inputs, batched);
    ASSERT_EQ(batched.size(), inputs.size());
    for (std::size_t f = 0; f < inputs.size(); ++f) {
        const model::BodyPose& stepped = stepper.step(inputs[f]);
        for (int j = 0; j < kJointCount; ++j)
            ASSERT_LT((stepped.positions[j] - batched[f].positions[j]).norm(), 1e-4f)
                << "frame " << f << " joint " << j;
    }
    fs::remove_all(dir);
}

TEST(Trainer, TheContactHeadLearnsTheTruthsContactWhileTheFrozenBodyStaysAsItWas)
{
    const fs::path dir = fs::path(::testing::TempDir()) / ("relia-contact-test-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const auto clips = sample_clips();
    auto o = tiny_options(dir, 60);
    o.contact_weight = 1.0;
    o.freeze_body = true;
    o.learning_rate = 1e-2;  // the head alone, from scratch: a few steps must show it learning
    o.halve_every = 1000;
    auto result = train::train(clips, o);
    ASSERT_TRUE(result) << result.error().message;
    EXPECT_GT(result->first.contact, 0.0);
    EXPECT_LT(result->last.contact, result->first.contact) << "the head's cross-entropy falls";
    auto trained = train::load_run(dir);
    ASSERT_TRUE(trained) << trained.error().message;
    ASSERT_TRUE(trained->has_contact_head()) << "exported with the head";
    // The body's tensors are the initialisation's, drawn first from the same seed; the head's moved.
    torch::manual_seed(o.seed);
    const model::Weights initial = train::TorchNetwork(o.config, /*contact_head=*/true).to_weights();
    ASSERT_EQ(initial.tensors.size(), trained->tensors.size());
    const std::size_t body = model::weight_layout(o.config).size();
    for (std::size_t i = 0; i < initial.tensors.size(); ++i) {
        if (i < body) {
            EXPECT_EQ(initial.tensors[i].values, trained->tensors[i].values) << initial.tensors[i].name;
        } else {
            EXPECT_NE(initial.tensors[i].values, trained->tensors[i].values) << initial.tensors[i].name;
        }
    }
    // A run with the head resumes only with it; --freeze-body needs the head's loss.
    auto without = tiny_options(dir, 50);
    const auto refused = train::train(clips, without);
    ASSERT_FALSE(refused);
    EXPECT_NE(refused.error().message.find("another config"), std::string::npos) << refused.error().message;
    fs::remove_all(dir);
    auto frozen_alone = tiny_options(dir, 1);
    frozen_alone.freeze_body = true;
    const auto nothing = train::train(clips, frozen_alone);
    ASSERT_FALSE(nothing);
    EXPECT_NE(nothing.error().message.find("--contact-loss"), std::string::npos) << nothing.error().message;
    fs::remove_all(dir);
}
