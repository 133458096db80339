// SPDX-License-Identifier: Apache-2.0
// The windowed baseline, AvatarPoser-style: a Transformer over the tracker
// features of the last `window` frames predicts the current frame's body. No
// recurrence and no feedback; a lost tracker's features are zero (its
// validity bit, which the features carry, is 0 too). Trained by the same
// trainer on the same data as ReliaAvatar; inference in libtorch.
#pragma once

#include "relia/core/result.hpp"
#include "relia/core/skeleton.hpp"
#include "relia/model/frame_model.hpp"
#include "relia/train/torch_network.hpp"

#include <torch/torch.h>

#include <filesystem>
#include <string>
#include <vector>

namespace relia::train {

struct WindowedConfig {
    std::string name = "window";
    std::uint32_t trackers = 3;
    std::uint32_t window = 40;  // frames seen, the current one last
    std::uint32_t width = 128;  // token width: ReliaAvatar default's Transformer width
    std::uint32_t layers = 2;   // as ReliaAvatar default's Transformer
    std::uint32_t heads = 4;
    std::uint32_t ffn_width = 256;

    bool operator==(const WindowedConfig&) const = default;
};

std::vector<model::TensorSpec> windowed_layout(const WindowedConfig& config);

class WindowedNetwork {
public:
    explicit WindowedNetwork(const WindowedConfig& config);  // randomly initialised

    // features [N, window, feature_count] -> decoded [N, 22, 9] (6D local
    // rotation, joint 0 relative to the newest frame's canonical frame, and
    // canonical positions).
    torch::Tensor forward_windows(const torch::Tensor& features) const;
    // The trainer's view: features [B, window - 1 + L, F] -> outputs for the
    // last L frames, each from the window that ends at it.
    SequenceOutput forward(const SequenceInput& input) const;

    const WindowedConfig& config() const { return config_; }
    std::vector<torch::Tensor>& parameters() { return parameters_; }
    const std::vector<torch::Tensor>& parameters() const { return parameters_; }

    // One file: the config and every tensor by name (torch archive).
    Status save(const std::filesystem::path& file) const;
    static Result<WindowedNetwork> load(const std::filesystem::path& file);

private:
    const torch::Tensor& p(const std::string& name) const;

    WindowedConfig config_;
    std::vector<std::string> names_;
    std::vector<torch::Tensor> parameters_;
};

// The baseline as a FrameModel: a ring of the last `window` feature frames
// (zeros before the recording's start) through WindowedNetwork.
class WindowedAnimator final : public model::FrameModel {
public:
    explicit WindowedAnimator(WindowedNetwork network);
    const model::BodyPose& step(const model::TrackerInput& input) override;
    void reset() override;
    // Every window of the stream through the network in batches: the poses
    // step() gives, many times faster.
    void run(std::span<const model::TrackerInput> inputs, std::vector<model::BodyPose>& poses) override;

private:
    void decode(const float* decoded, const model::CanonicalFrame& frame, std::uint8_t usable);

    WindowedNetwork network_;
    model::FeatureBuilder features_;
    Skeleton skeleton_;
    torch::Tensor window_;  // [1, window, F]
    std::vector<float> frame_features_;
    model::Decoded decoded_;
    std::array<Eigen::Matrix3f, kJointCount> rotations_;
    std::array<Eigen::Vector3f, kJointCount> decoded_positions_;
    GlobalPose global_;
    model::BodyPose pose_;
};

}  // namespace relia::train
