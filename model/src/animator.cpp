#include "relia/model/animator.hpp"

#include "relia/core/rotations.hpp"

#include <bit>
#include <cmath>

namespace relia::model {
namespace {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

const Tensor& tensor(const Weights& w, const std::string& name)
{
    // parse_weights() guarantees every tensor of the layout is present.
    return *w.find(name);
}

RowMatrix matrix(const Tensor& t, std::size_t rows, std::size_t cols, std::size_t offset = 0)
{
    return Eigen::Map<const RowMatrix>(t.values.data() + offset, static_cast<Eigen::Index>(rows),
                                       static_cast<Eigen::Index>(cols));
}

Eigen::VectorXf vector(const Tensor& t)
{
    return Eigen::Map<const Eigen::VectorXf>(t.values.data(), static_cast<Eigen::Index>(t.values.size()));
}

float sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

const Vec6<float> kIdentity6 = (Vec6<float>() << 1, 0, 0, 0, 1, 0).finished();

}  // namespace

Result<Animator> Animator::load(const std::filesystem::path& weights_file)
{
    auto weights = read_weights(weights_file);
    if (!weights) return weights.error();
    return Animator(*weights);
}

Animator::Animator(const Weights& w) : config_(w.config), features_(static_cast<int>(w.config.trackers))
{
    const auto d = config_.width, width = config_.token_width(), t = config_.trackers;
    const auto linear = [&](const std::string& p) {
        const Tensor& weight = tensor(w, p + ".weight");
        return Linear{matrix(weight, weight.shape[0], weight.shape[1]), vector(tensor(w, p + ".bias"))};
    };
    const auto gru = [&](const std::string& p) {
        const Tensor& ih = tensor(w, p + ".weight_ih");
        const Tensor& hh = tensor(w, p + ".weight_hh");
        return Gru{matrix(ih, ih.shape[0], ih.shape[1]), matrix(hh, hh.shape[0], hh.shape[1]),
                   vector(tensor(w, p + ".bias_ih")), vector(tensor(w, p + ".bias_hh"))};
    };
    const auto sparse = [&](const std::string& p, std::vector<SparseBlock> blocks) {
        Sparse s{std::move(blocks), {}, vector(tensor(w, p + ".bias"))};
        for (std::size_t i = 0; i < s.blocks.size(); ++i)
            s.weights.push_back(matrix(tensor(w, p + ".block" + std::to_string(i)), s.blocks[i].out_size, s.blocks[i].in_size));
        return s;
    };
    const auto norm = [&](const std::string& p) {
        return Norm{vector(tensor(w, p + ".weight")), vector(tensor(w, p + ".bias"))};
    };
    regression_sfc_ = sparse("regression.sfc", regression_blocks(config_));
    regression_gru_ = gru("regression.gru");
    upsample_ = linear("regression.upsample");
    prediction_sfc_ = sparse("prediction.sfc", prediction_blocks(config_));
    prediction_gru_ = gru("prediction.gru");
    expand_ = linear("prediction.expand");
    joint_embedding_ = matrix(tensor(w, "transformer.joint_embedding"), kJointCount, width);
    for (std::uint32_t l = 0; l < config_.layers; ++l) {
        const std::string p = "transformer.layer" + std::to_string(l);
        layers_.push_back({norm(p + ".norm1"), norm(p + ".norm2"), linear(p + ".attention.in"),
                           linear(p + ".attention.out"), linear(p + ".ffn.in"), linear(p + ".ffn.out")});
    }
    final_norm_ = norm("transformer.norm");
    const Tensor& hidden = tensor(w, "decoder.hidden.weight");
    const Tensor& out = tensor(w, "decoder.out.weight");
    for (int j = 0; j < kJointCount; ++j) {
        decoder_hidden_.push_back(matrix(hidden, d, width, j * d * width));
        decoder_out_.push_back(matrix(out, kDecodedPerJoint, d, j * kDecodedPerJoint * d));
    }
    decoder_hidden_bias_ = matrix(tensor(w, "decoder.hidden.bias"), kJointCount, d);
    decoder_out_bias_ = matrix(tensor(w, "decoder.out.bias"), kJointCount, kDecodedPerJoint);

    input_features_.setZero(feature_count(static_cast<int>(t)));
    tracker_tokens_.setZero(t * d);
    gru_input_.setZero(d + 1);
    gates_ih_.setZero(3 * d);
    gates_hh_.setZero(3 * d);
    feedback_.setZero(kFeedbackFeatures);
    prediction_token_.setZero(d);
    regression_joint_tokens_.setZero(kJointCount * d);
    prediction_joint_tokens_.setZero(kJointCount * d);
    hidden_scratch_.setZero(d);
    tokens_.setZero(kJointCount, width);
    normed_.setZero(kJointCount, width);
    qkv_.setZero(kJointCount, 3 * width);
    attention_.setZero(kJointCount, width);
    ffn_hidden_.setZero(kJointCount, config_.ffn_width);
    scores_.setZero(kJointCount, kJointCount);
    reset();
}

void Animator::reset()
{
    features_.reset();
    tracker_hidden_.setZero(config_.trackers, config_.width);
    prediction_hidden_.setZero(config_.width);
    history_ = 0;
    pose_ = BodyPose::rest();
}

void Animator::sparse_apply(const Sparse& sparse, const float* input, float* output) const
{
    Eigen::Map<Eigen::VectorXf> out(output, sparse.bias.size());
    out = sparse.bias;
    for (std::size_t i = 0; i < sparse.blocks.size(); ++i) {
        const SparseBlock& b = sparse.blocks[i];
        out.segment(b.out_offset, b.out_size).noalias() +=
            sparse.weights[i] * Eigen::Map<const Eigen::VectorXf>(input + b.in_offset, b.in_size);
    }
}

// PyTorch's GRU cell: r, z, n gates; h' = (1 - z) n + z h.
void Animator::gru_step(const Gru& gru, const float* input, int input_size, float* hidden)
{
    const int h = static_cast<int>(gru.weight_hh.cols());
    Eigen::Map<Eigen::VectorXf> state(hidden, h);
    gates_ih_.noalias() = gru.weight_ih * Eigen::Map<const Eigen::VectorXf>(input, input_size);
    gates_ih_ += gru.bias_ih;
    gates_hh_.noalias() = gru.weight_hh * state;
    gates_hh_ += gru.bias_hh;
    for (int k = 0; k < h; ++k) {
        const float r = sigmoid(gates_ih_[k] + gates_hh_[k]);
        const float z = sigmoid(gates_ih_[h + k] + gates_hh_[h + k]);
        const float n = std::tanh(gates_ih_[2 * h + k] + r * gates_hh_[2 * h + k]);
        state[k] = (1.0f - z) * n + z * state[k];
    }
}

void Animator::encode_regression(const float* features)
{
    const int d = static_cast<int>(config_.width);
    const int t = static_cast<int>(config_.trackers);
    sparse_apply(regression_sfc_, features, tracker_tokens_.data());
    for (int k = 0; k < t; ++k) {
        gru_input_.head(d) = tracker_tokens_.segment(k * d, d);
        gru_input_[d] = features[t * kTrackerFeatures + k];  // validity
        gru_step(regression_gru_, gru_input_.data(), d + 1, tracker_hidden_.row(k).data());
    }
    regression_joint_tokens_.noalias() =
        upsample_.weight * Eigen::Map<const Eigen::VectorXf>(tracker_hidden_.data(), t * d);
    regression_joint_tokens_ += upsample_.bias;
}

void Animator::build_feedback(const CanonicalFrame& frame)
{
    feedback_.setZero();
    if (history_ == 0) return;  // y(-1) = 0 at the start, as in the paper's eq. (4)
    const Eigen::Matrix3f to_canonical = frame.rotation().transpose();
    for (int j = 0; j < kJointCount; ++j) {
        const Eigen::Matrix3f rotation = j == 0 ? Eigen::Matrix3f(to_canonical * previous_rotations_[0])
                                                : previous_rotations_[j];
        feedback_.segment<6>(6 * j) = sixd_from_matrix(rotation);
        feedback_.segment<6>(132 + 6 * j) =
            history_ > 1 ? sixd_from_matrix(Eigen::Matrix3f(earlier_rotations_[j].transpose() * previous_rotations_[j]))
                         : kIdentity6;
        feedback_.segment<3>(264 + 3 * j) = to_canonical * (previous_positions_[j] - frame.origin);
        feedback_.segment<3>(330 + 3 * j) = history_ > 1
                                                ? Eigen::Vector3f(to_canonical * (previous_positions_[j] - earlier_positions_[j]))
                                                : Eigen::Vector3f::Zero();
    }
}

void Animator::encode_prediction()
{
    const int d = static_cast<int>(config_.width);
    sparse_apply(prediction_sfc_, feedback_.data(), prediction_token_.data());
    gru_step(prediction_gru_, prediction_token_.data(), d, prediction_hidden_.data());
    prediction_joint_tokens_.noalias() = expand_.weight * prediction_hidden_;
    prediction_joint_tokens_ += expand_.bias;
}

void Animator::layer_norm(const Norm& norm, const Matrix& in, Matrix& out) const
{
    for (int j = 0; j < kJointCount; ++j) {
        const float mean = in.row(j).mean();
        const float variance = (in.row(j).array() - mean).square().mean();
        const float scale = 1.0f / std::sqrt(variance + 1e-5f);
        out.row(j) = ((in.row(j).array() - mean) * scale * norm.weight.transpose().array() +
                      norm.bias.transpose().array()).matrix();
    }
}

void Animator::run_transformer()
{
    const int d = static_cast<int>(config_.width);
    const int width = static_cast<int>(config_.token_width());
    const int heads = static_cast<int>(config_.heads);
    const int head_width = width / heads;
    const float scale = 1.0f / std::sqrt(static_cast<float>(head_width));
    for (int j = 0; j < kJointCount; ++j) {
        tokens_.row(j).head(d) = regression_joint_tokens_.segment(j * d, d).transpose();
        tokens_.row(j).tail(d) = prediction_joint_tokens_.segment(j * d, d).transpose();
    }
    tokens_ += joint_embedding_;
    for (const Layer& layer : layers_) {
        // Self-attention over the joint tokens (pre-norm, residual).
        layer_norm(layer.norm1, tokens_, normed_);
        for (int j = 0; j < kJointCount; ++j) {
            qkv_.row(j).noalias() = (layer.attention_in.weight * normed_.row(j).transpose()).transpose();
            qkv_.row(j) += layer.attention_in.bias.transpose();
        }
        for (int h = 0; h < heads; ++h) {
            const auto q = qkv_.middleCols(h * head_width, head_width);
            const auto k = qkv_.middleCols(width + h * head_width, head_width);
            const auto v = qkv_.middleCols(2 * width + h * head_width, head_width);
            for (int i = 0; i < kJointCount; ++i) {
                for (int j = 0; j < kJointCount; ++j) scores_(i, j) = q.row(i).dot(k.row(j)) * scale;
                const float top = scores_.row(i).maxCoeff();
                scores_.row(i) = (scores_.row(i).array() - top).exp().matrix();
                scores_.row(i) /= scores_.row(i).sum();
            }
            for (int i = 0; i < kJointCount; ++i) {
                attention_.row(i).segment(h * head_width, head_width).setZero();
                for (int j = 0; j < kJointCount; ++j)
                    attention_.row(i).segment(h * head_width, head_width) += scores_(i, j) * v.row(j);
            }
        }
        for (int j = 0; j < kJointCount; ++j) {
            normed_.row(j).noalias() = (layer.attention_out.weight * attention_.row(j).transpose()).transpose();
            tokens_.row(j) += normed_.row(j) + layer.attention_out.bias.transpose();
        }
        // Feed-forward (pre-norm, residual).
        layer_norm(layer.norm2, tokens_, normed_);
        for (int j = 0; j < kJointCount; ++j) {
            ffn_hidden_.row(j).noalias() = (layer.ffn_in.weight * normed_.row(j).transpose()).transpose();
            ffn_hidden_.row(j) = (ffn_hidden_.row(j) + layer.ffn_in.bias.transpose()).cwiseMax(0.0f);
            attention_.row(j).noalias() = (layer.ffn_out.weight * ffn_hidden_.row(j).transpose()).transpose();
            tokens_.row(j) += attention_.row(j) + layer.ffn_out.bias.transpose();
        }
    }
    layer_norm(final_norm_, tokens_, normed_);
}

void Animator::decode(const CanonicalFrame& frame, int valid_trackers)
{
    for (int j = 0; j < kJointCount; ++j) {
        auto& hidden = hidden_scratch_;
        hidden.noalias() = decoder_hidden_[j] * normed_.row(j).transpose();
        hidden = (hidden + decoder_hidden_bias_.row(j).transpose()).cwiseMax(0.0f);
        decoded_.row(j).noalias() = (decoder_out_[j] * hidden).transpose();
        decoded_.row(j) += decoder_out_bias_.row(j);
    }
    if (!decoded_.allFinite()) {
        // Cannot happen with finite weights and inputs; if it does, hold the
        // last pose and start the recurrence over rather than pass NaN on.
        const BodyPose held = pose_;
        reset();
        pose_ = held;
        return;
    }
    earlier_rotations_ = previous_rotations_;
    earlier_positions_ = previous_positions_;
    decode_body(decoded_, frame, skeleton_, previous_rotations_, previous_positions_, global_, pose_);
    history_ = std::min(history_ + 1, 2);
    pose_.valid_trackers = valid_trackers;
    pose_.predicted = valid_trackers == 0;
}

const BodyPose& Animator::step(const TrackerInput& input)
{
    CanonicalFrame frame;
    const int valid = std::popcount(static_cast<unsigned>(features_.push(input, input_features_.data(), frame)));
    encode_regression(input_features_.data());
    build_feedback(frame);
    encode_prediction();
    run_transformer();
    decode(frame, valid);
    return pose_;
}

}  // namespace relia::model
