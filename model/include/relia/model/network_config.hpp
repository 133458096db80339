// SPDX-License-Identifier: Apache-2.0
// The ReliaAvatar network's sizes, and the one list of its weight tensors
// (names and shapes) that the libtorch trainer and the Eigen animator share.
//
// Structure (paper section 3.3), with the choices the paper leaves open:
// - Regression encoder: a sparse FC (block-diagonal: per tracker, one block for
//   each of orientation, rotational velocity, position, linear velocity, each
//   to d/4) gives one d-token per tracker; the tracker's validity bit joins it
//   and one GRU (weights shared by the trackers, state per tracker) runs over
//   time. Upsampling: a fully connected layer from the T tracker tokens
//   (flattened) to 22 joint tokens; there is no natural order along which to
//   interpolate trackers into joints, so the layer learns the mapping.
// - Prediction encoder: a sparse FC over y(t-1) (blocks: local rotations, their
//   velocities, positions, their velocities, each to d/4), a GRU, then a fully
//   connected expansion from the d-token to 22 joint tokens.
// - Joint-relation Transformer over the 22 tokens of width 2d (concatenated
//   along features) plus learned joint embeddings: pre-norm encoder layers
//   (pre-norm trains stably without warm-up on short CPU runs), ReLU FFN of
//   width 2 x 2d, no dropout (the loss simulation already regularises, and the
//   short runs here underfit rather than overfit), a final LayerNorm.
// - SFC decoder: a two-layer MLP per joint (2d -> d -> 9), all joints at once:
//   6D local rotation and position.
#pragma once

#include "relia/core/skeleton.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace relia::model {

struct NetworkConfig {
    std::string name;
    std::uint32_t trackers = 3;     // head and hands; 4 adds the pelvis
    std::uint32_t width = 128;      // d: GRU size and token width of each path
    std::uint32_t layers = 2;       // Transformer encoder layers (of width 2d)
    std::uint32_t heads = 4;        // attention heads
    std::uint32_t ffn_width = 512;  // Transformer feed-forward width

    std::uint32_t token_width() const { return 2 * width; }
    bool operator==(const NetworkConfig&) const = default;
};

// Per tracker: orientation 6D, rotational velocity 6D, position, linear velocity.
inline constexpr int kTrackerFeatures = 18;
// y(t-1), the prediction path's input: four groups over the 22 joints, back
// to back: local rotations (6D; the root's relative to the canonical frame),
// their velocities R(t-2)^-1 R(t-1) (6D), positions, their velocities.
struct FeedbackLayout {
    static constexpr int kRotations = 0;
    static constexpr int kRotationVelocities = kRotations + kJointCount * 6;
    static constexpr int kPositions = kRotationVelocities + kJointCount * 6;
    static constexpr int kPositionVelocities = kPositions + kJointCount * 3;
    static constexpr int kSize = kPositionVelocities + kJointCount * 3;
};
inline constexpr int kFeedbackFeatures = FeedbackLayout::kSize;
inline constexpr int kDecodedPerJoint = 9;  // 6D rotation + position

// `paper`: GRU 256, Transformer 4 layers of 512 (section 4.1), 8 heads, FFN 1024.
// `default`: GRU 64, 2 layers of 128, 4 heads, FFN 256: small enough to train
// on a 2-core CPU at about 1 iteration (32 x 32 frames) per second (README).
// `default-pelvis`: `default` with a fourth tracker, the pelvis.
// `tiny`: for tests.
const NetworkConfig* find_config(std::string_view name);
std::vector<std::string_view> config_names();

struct TensorSpec {
    std::string name;
    std::vector<std::uint32_t> shape;
    std::size_t size() const;
};

// Every weight tensor of the network for `config`, in file order, then the
// contact head's (contact_layout) if asked for. Linear weights are [out, in]
// as in PyTorch.
std::vector<TensorSpec> weight_layout(const NetworkConfig& config, bool contact_head = false);

// The contact head, an optional part of a weights file: per foot, a two-layer
// MLP from the ankle's and the foot's final tokens, concatenated (2 x 2d ->
// kContactHiddenWidth -> 1), to the logit of that foot standing (the contact
// rule of relia eval's ground metrics, on the truth). It reads the
// Transformer's output and feeds nothing back, so a body network with or
// without it moves the same.
inline constexpr std::uint32_t kContactHiddenWidth = 32;
inline constexpr std::array<std::array<int, 2>, 2> kContactTokens = {
    {{joints::kLeftAnkle, joints::kLeftFoot}, {joints::kRightAnkle, joints::kRightFoot}}};
// contact.hidden.{weight [2, h, 4d], bias [2, h]}, contact.out.{weight [2, 1, h], bias [2, 1]}.
std::vector<TensorSpec> contact_layout(const NetworkConfig& config);

// Appends the tensors of pre-norm Transformer encoder layers and their final
// norm: PREFIX.layerL.{norm1, attention.in, attention.out, norm2, ffn.in,
// ffn.out}, PREFIX.norm (the baseline's encoder shares this layout).
void append_encoder_layout(std::vector<TensorSpec>& specs, const std::string& prefix, std::uint32_t layers,
                           std::uint32_t width, std::uint32_t ffn_width);

// Block structure of the two sparse FC encoders: block i maps input columns
// [in_offset, in_offset + in_size) to output rows [out_offset, out_offset + out_size).
struct SparseBlock {
    std::uint32_t in_offset, in_size, out_offset, out_size;
};
std::vector<SparseBlock> regression_blocks(const NetworkConfig& config);  // input T x 18, output T x d
std::vector<SparseBlock> prediction_blocks(const NetworkConfig& config);  // input 396, output d

}  // namespace relia::model
