// SPDX-License-Identifier: Apache-2.0
// Training the ReliaAvatar network (paper sections 3.4, 3.5, 4.1) on motion
// clips: autoregressive sequences of L frames, simulated data loss, the five
// L1 losses, Adam with a halving learning rate; checkpoints for resuming.
#pragma once

#include "relia/core/result.hpp"
#include "relia/core/skeleton.hpp"
#include "relia/model/dropout_bridge.hpp"
#include "relia/model/features.hpp"
#include "relia/model/network_config.hpp"
#include "relia/model/weights.hpp"
#include "relia/train/augmentation.hpp"
#include "relia/train/distributed.hpp"
#include "relia/train/torch_network.hpp"
#include "relia/train/windowed_network.hpp"

#include <array>
#include <filesystem>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace relia::train {

struct Clip {
    std::string name;
    std::vector<LocalPose> frames;  // at the model rate, 60 Hz
};

struct TrainOptions {
    model::NetworkConfig config;
    std::optional<WindowedConfig> windowed;  // set: train the windowed baseline instead
    std::filesystem::path run_dir;
    int iterations = 3000;
    int batch = 32;
    int length = 32;  // L: frames predicted per sequence (the baseline sees window - 1 more before them)
    double learning_rate = 5e-4;
    int halve_every = 0;               // 0: iterations / 6, the paper's 15k of 90k scaled to the run
    double instantaneous_p = 0.1;      // the paper's
    double instantaneous_p_max = 0.0;  // above instantaneous_p: each sequence draws p uniformly from [p, p_max]
    // The prolonged treatment loses trackers for spans of 10 to min(60, L / 2)
    // frames (all of them, both hands or one) and gives them back between,
    // instead of losing all of them for the second half (the paper's).
    bool loss_returns = false;
    double max_grad_norm = 0.0;  // above 0: the averaged gradients clipped to this total norm
    // The network is fed its inputs through the dropout bridge, as Animator::step
    // feeds them (off: lost trackers as lost, as the shipped model's stages 1-5
    // were trained). The windowed baseline runs without one, and trains so.
    bool dropout_bridge = true;
    // Above 0: the weight of a loss on the joints' acceleration (the second
    // difference of their world positions) against the truth's, which a
    // jerky output, at a return above all, pays for.
    double acceleration_weight = 0.0;
    // Above 0: the weight of a loss on the feet and the floor (y = 0): how
    // far the ankle and foot joints are under it, plus how far a foot moves
    // while the truth's is in contact (eval::GroundTotals' contact rule), m.
    double floor_weight = 0.0;
    // Above 0: the network gets the contact head (model::contact_layout; a
    // new one where --init's weights have none) and this weight on its loss:
    // the binary cross-entropy of each foot's logit against the truth's
    // contact (eval::GroundTotals' rule).
    double contact_weight = 0.0;
    // Only the contact head trains; the body network's tensors stay as the
    // initial weights have them, so the body moves exactly as before.
    bool freeze_body = false;
    int validate_every = 250;  // validation MPJPE on held-out clips, through the Eigen animator
    int checkpoint_every = 50;
    int log_every = 10;
    int validation_share = 20;  // every 20th clip is held out
    int validation_clips = 24;  // of which this many are streamed each validation
    std::uint64_t seed = 1;
    Augmentation augmentation;  // none unless asked for
    // Set: a new run starts from these weights (of the same config) instead of
    // a random initialisation, e.g. to fine-tune the shipped model.
    std::optional<std::filesystem::path> initial_weights;
    // Set with world_size > 1: this process is one rank of a data-parallel
    // run (relia/train/distributed.hpp); `batch` is the global batch, split
    // evenly over the ranks. Rank 0 alone logs, validates and checkpoints.
    std::optional<DistributedOptions> distributed;
    std::function<void(const std::string&)> log;
    // Set: called each iteration with the parameters once their gradients are
    // the ones the optimizer applies next (averaged over the ranks, clipped),
    // before the step: to inspect or record what a run trains on.
    std::function<void(int iteration, const std::vector<torch::Tensor>& parameters)> on_gradients;
};

struct LossTerms {
    double orientation = 0, rotation = 0, fk_position = 0, decoded_position = 0, velocity = 0, acceleration = 0,
           contact = 0, total = 0;  // contact: 0 without the contact head

    // The terms in the order above, for the sums and exchanges that treat them alike.
    static constexpr std::size_t kCount = 8;
    std::array<double, kCount> values() const
    {
        return {orientation, rotation, fk_position, decoded_position, velocity, acceleration, contact, total};
    }
    static LossTerms from(const std::array<double, kCount>& v)
    {
        return {v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]};
    }
};

struct TrainResult {
    int iterations_done = 0;
    LossTerms first;  // mean over the first log interval of this call
    LossTerms last;   // mean over the last log interval
    double validation_mpjpe_cm = 0;
    double seconds = 0;
};

// The network's input in training, frame by frame, built as Animator::step
// builds it at run time: the tracker poses through the dropout bridge (if on),
// then the features. One per sequence.
class TrainingFeed {
public:
    TrainingFeed(int trackers, bool dropout_bridge) : builder_(trackers), bridge_on_(dropout_bridge) {}
    // Writes model::feature_count(trackers) values and the canonical frame they are in.
    void push(model::TrackerInput input, float* features, model::CanonicalFrame& frame)
    {
        if (bridge_on_) bridge_.apply(input);
        builder_.push(input, features, frame);
    }

private:
    model::FeatureBuilder builder_;
    model::DropoutBridge bridge_;
    bool bridge_on_;
};

// Trains (or resumes from run_dir/checkpoint) until options.iterations.
Result<TrainResult> train(const std::vector<Clip>& clips, const TrainOptions& options);

// The weights of the latest checkpoint in a run folder of ReliaAvatar.
Result<model::Weights> load_run(const std::filesystem::path& run_dir);
// The network of the latest checkpoint in a run folder of the windowed baseline.
Result<WindowedNetwork> load_windowed_run(const std::filesystem::path& run_dir);
// Whether a run folder holds the windowed baseline.
bool is_windowed_run(const std::filesystem::path& run_dir);

// Streams `clips` through a model frame by frame (standard scenario) and
// returns MPJPE in cm over all frames.
double streaming_mpjpe_cm(model::FrameModel& model, const std::vector<const Clip*>& clips);

}  // namespace relia::train
