// The embedded animator: the ReliaAvatar network in Eigen, one tracker frame
// at a time. Weights are loaded once into pre-laid-out matrices; step() does
// no allocation and throws nothing.
#pragma once

#include "relia/model/features.hpp"
#include "relia/model/frame_model.hpp"
#include "relia/model/network_config.hpp"
#include "relia/core/result.hpp"
#include "relia/core/skeleton.hpp"
#include "relia/model/weights.hpp"

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <vector>

namespace relia::model {

class Animator final : public FrameModel {
public:
    static Result<Animator> load(const std::filesystem::path& weights_file);
    explicit Animator(const Weights& weights);

    // One tracker frame in, one body pose out; the recurrent state carries over.
    const BodyPose& step(const TrackerInput& input) override;
    // Forget the motion so far (a new session).
    void reset() override;

    const NetworkConfig& config() const { return config_; }
    const BodyPose& pose() const { return pose_; }

    // The raw network output of the last step, in its canonical frame: 22 x
    // (6D rotation, position). For the parity test against the trainer.
    const Decoded& decoded() const { return decoded_; }

private:
    using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    using Vector = Eigen::VectorXf;

    struct Linear {
        Matrix weight;
        Vector bias;
    };
    struct Gru {
        Matrix weight_ih, weight_hh;
        Vector bias_ih, bias_hh;
    };
    struct Sparse {
        std::vector<SparseBlock> blocks;
        std::vector<Matrix> weights;
        Vector bias;
    };
    struct Norm {
        Vector weight, bias;
    };
    struct Layer {
        Norm norm1, norm2;
        Linear attention_in, attention_out, ffn_in, ffn_out;
    };

    void encode_regression(const float* features);
    void encode_prediction();
    void build_feedback(const CanonicalFrame& frame);
    void run_transformer();
    void decode(const CanonicalFrame& frame, int valid_trackers);
    void gru_step(const Gru& gru, const float* input, int input_size, float* hidden);
    void sparse_apply(const Sparse& sparse, const float* input, float* output) const;
    void layer_norm(const Norm& norm, const Matrix& in, Matrix& out) const;

    NetworkConfig config_;
    Skeleton skeleton_;
    FeatureBuilder features_;

    Sparse regression_sfc_, prediction_sfc_;
    Gru regression_gru_, prediction_gru_;
    Linear upsample_, expand_;
    Matrix joint_embedding_;
    std::vector<Layer> layers_;
    Norm final_norm_;
    std::vector<Matrix> decoder_hidden_, decoder_out_;  // per joint
    Matrix decoder_hidden_bias_, decoder_out_bias_;     // row per joint

    // Recurrent state.
    Matrix tracker_hidden_;  // trackers x d
    Vector prediction_hidden_;
    int history_ = 0;  // frames of own output available for feedback (0, 1 or 2)
    std::array<Eigen::Matrix3f, kJointCount> previous_rotations_, earlier_rotations_;  // root in world
    std::array<Eigen::Vector3f, kJointCount> previous_positions_, earlier_positions_;  // decoded, world

    // Scratch, sized once.
    Vector input_features_, tracker_tokens_, gru_input_, gates_ih_, gates_hh_, feedback_, prediction_token_;
    Vector regression_joint_tokens_, prediction_joint_tokens_, hidden_scratch_;
    Matrix tokens_, normed_, qkv_, attention_, ffn_hidden_, scores_;
    Decoded decoded_;
    BodyPose pose_;
    GlobalPose global_;
};

}  // namespace relia::model
