// SPDX-License-Identifier: Apache-2.0
#include "relia/train/windowed_network.hpp"

#include "relia/model/features.hpp"
#include "relia/model/network_config.hpp"
#include "relia/model/tensor_names.hpp"

#include <bit>

namespace relia::train {

namespace names = model::tensor_names;

std::vector<model::TensorSpec> windowed_layout(const WindowedConfig& c)
{
    std::vector<model::TensorSpec> specs;
    const auto add = [&](const std::string& name, std::vector<std::uint32_t> shape) { specs.push_back({name, shape}); };
    const auto linear = [&](std::string_view module, std::uint32_t in, std::uint32_t out) {
        add(names::join(module, names::kWeight), {out, in});
        add(names::join(module, names::kBias), {out});
    };
    const std::uint32_t w = c.width;
    linear("embed", static_cast<std::uint32_t>(model::feature_count(static_cast<int>(c.trackers))), w);
    add("encoder.position_embedding", {c.window, w});
    model::append_encoder_layout(specs, "encoder", c.layers, w, c.ffn_width);
    linear(names::kDecoderHidden, w, w);
    add(names::join(names::kDecoderOut, names::kWeight), {kJointCount, model::kDecodedPerJoint, w});
    add(names::join(names::kDecoderOut, names::kBias), {kJointCount, model::kDecodedPerJoint});
    return specs;
}

WindowedNetwork::WindowedNetwork(const WindowedConfig& config) : config_(config)
{
    torch::NoGradGuard no_grad;
    for (const model::TensorSpec& spec : windowed_layout(config)) {
        names_.push_back(spec.name);
        parameters_.push_back(initial_value(spec, config.width).set_requires_grad(true));
    }
}

const torch::Tensor& WindowedNetwork::p(const std::string& name) const
{
    for (std::size_t i = 0; i < names_.size(); ++i)
        if (names_[i] == name) return parameters_[i];
    throw std::logic_error("no tensor " + name);  // a programming error: the layout defines every name
}

torch::Tensor WindowedNetwork::forward_windows(const torch::Tensor& features) const
{
    const auto linear = [&](const torch::Tensor& x, const std::string& name) {
        return torch::matmul(x, p(names::join(name, names::kWeight)).t()) + p(names::join(name, names::kBias));
    };
    const torch::Tensor tokens = linear(features, "embed") + p("encoder.position_embedding");
    const torch::Tensor z = transformer_encoder(
        tokens, [&](const std::string& n) -> const torch::Tensor& { return p(n); }, "encoder", config_.layers,
        config_.heads);
    const torch::Tensor newest = z.select(1, z.size(1) - 1);  // [N, w]
    const torch::Tensor hidden = torch::relu(linear(newest, std::string(names::kDecoderHidden)));
    return torch::einsum("ni,joi->njo", {hidden, p(names::join(names::kDecoderOut, names::kWeight))}) +
           p(names::join(names::kDecoderOut, names::kBias));
}

SequenceOutput WindowedNetwork::forward(const SequenceInput& input) const
{
    const std::int64_t batch = input.features.size(0), frames = input.features.size(1), window = config_.window;
    const std::int64_t length = frames - window + 1;
    // [B, L, F, window] -> [B * L, window, F]
    const torch::Tensor windows = input.features.unfold(1, window, 1)
                                      .permute({0, 1, 3, 2})
                                      .reshape({batch * length, window, input.features.size(2)});
    const torch::Tensor out = forward_windows(windows).view({batch, length, kJointCount, model::kDecodedPerJoint});
    return {matrix_from_sixd(out.narrow(3, 0, 6)), out.narrow(3, 6, 3), out, torch::Tensor()};  // no contact head
}

Status WindowedNetwork::save(const std::filesystem::path& file) const
{
    torch::serialize::OutputArchive archive;
    const WindowedConfig& c = config_;
    archive.write("config",
                  torch::tensor({static_cast<std::int64_t>(c.trackers), static_cast<std::int64_t>(c.window),
                                 static_cast<std::int64_t>(c.width), static_cast<std::int64_t>(c.layers),
                                 static_cast<std::int64_t>(c.heads), static_cast<std::int64_t>(c.ffn_width)}));
    for (std::size_t i = 0; i < names_.size(); ++i) archive.write(names_[i], parameters_[i].detach());
    const std::string temporary = file.string() + ".tmp";
    try {
        archive.save_to(temporary);
    } catch (const c10::Error& error) {
        return Error{file.string() + ": cannot write: " + error.what_without_backtrace()};
    }
    std::error_code ec;
    std::filesystem::rename(temporary, file, ec);
    if (ec) return Error{file.string() + ": cannot write: " + ec.message()};
    return Ok{};
}

Result<WindowedNetwork> WindowedNetwork::load(const std::filesystem::path& file)
{
    try {
        torch::serialize::InputArchive archive;
        archive.load_from(file.string());
        torch::Tensor values;
        archive.read("config", values);
        if (values.numel() != 6)
            return Error{file.string() + ": the config holds " + std::to_string(values.numel()) + " values, not 6"};
        const auto v = [&](int i) { return static_cast<std::uint32_t>(values[i].item<std::int64_t>()); };
        WindowedConfig config{"window", v(0), v(1), v(2), v(3), v(4), v(5)};
        WindowedNetwork network(config);
        torch::NoGradGuard no_grad;
        for (std::size_t i = 0; i < network.names_.size(); ++i) {
            torch::Tensor stored;
            archive.read(network.names_[i], stored);
            if (!stored.sizes().equals(network.parameters_[i].sizes()))
                return Error{file.string() + ": tensor \"" + network.names_[i] + "\" has the wrong shape"};
            network.parameters_[i].copy_(stored);
        }
        return network;
    } catch (const c10::Error& error) {
        return Error{file.string() + ": not a windowed baseline: " + error.what_without_backtrace()};
    }
}

WindowedAnimator::WindowedAnimator(WindowedNetwork network)
    : network_(std::move(network)),
      features_(static_cast<int>(network_.config().trackers)),
      window_(torch::zeros({1, static_cast<std::int64_t>(network_.config().window),
                            model::feature_count(static_cast<int>(network_.config().trackers))})),
      frame_features_(static_cast<std::size_t>(model::feature_count(static_cast<int>(network_.config().trackers))))
{
    reset();
}

void WindowedAnimator::reset()
{
    features_.reset();
    window_.zero_();
    pose_ = model::BodyPose::rest();
}

const model::BodyPose& WindowedAnimator::step(const model::TrackerInput& input)
{
    torch::NoGradGuard no_grad;
    model::CanonicalFrame frame;
    const std::uint8_t usable = features_.push(input, frame_features_.data(), frame);
    // Shift the window by one frame and put this one last.
    const std::int64_t window = window_.size(1), count = window_.size(2);
    float* data = window_.data_ptr<float>();
    std::memmove(data, data + count, static_cast<std::size_t>((window - 1) * count) * sizeof(float));
    std::memcpy(data + (window - 1) * count, frame_features_.data(), static_cast<std::size_t>(count) * sizeof(float));
    const torch::Tensor out = network_.forward_windows(window_).contiguous();
    decode(out.data_ptr<float>(), frame, usable);
    return pose_;
}

void WindowedAnimator::decode(const float* decoded, const model::CanonicalFrame& frame, std::uint8_t usable)
{
    decoded_ = Eigen::Map<const model::Decoded>(decoded);
    model::decode_body(decoded_, frame, skeleton_, rotations_, decoded_positions_, global_, pose_);
    pose_.valid_trackers = std::popcount(static_cast<unsigned>(usable));
    pose_.predicted = usable == 0;
}

void WindowedAnimator::run(std::span<const model::TrackerInput> inputs, std::vector<model::BodyPose>& poses)
{
    torch::NoGradGuard no_grad;
    reset();
    poses.clear();
    const std::int64_t window = window_.size(1), count = window_.size(2);
    const auto frames = static_cast<std::int64_t>(inputs.size());
    // Features of every frame, after window - 1 frames of zeros (the stream's start).
    torch::Tensor features = torch::zeros({window - 1 + frames, count});
    std::vector<model::CanonicalFrame> canonical(inputs.size());
    std::vector<std::uint8_t> usable(inputs.size());
    for (std::size_t i = 0; i < inputs.size(); ++i)
        usable[i] = features_.push(inputs[i], features[window - 1 + static_cast<std::int64_t>(i)].data_ptr<float>(),
                                   canonical[i]);
    const torch::Tensor windows = features.unfold(0, window, 1).permute({0, 2, 1});  // [frames, window, F]
    constexpr std::int64_t kBatch = 256;
    for (std::int64_t start = 0; start < frames; start += kBatch) {
        const std::int64_t n = std::min(kBatch, frames - start);
        const torch::Tensor out = network_.forward_windows(windows.narrow(0, start, n).contiguous()).contiguous();
        for (std::int64_t i = 0; i < n; ++i) {
            const auto frame = static_cast<std::size_t>(start + i);
            decode(out[i].data_ptr<float>(), canonical[frame], usable[frame]);
            poses.push_back(pose_);
        }
    }
}

}  // namespace relia::train
