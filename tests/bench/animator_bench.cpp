// SPDX-License-Identifier: Apache-2.0
// One Animator::step() per config and kernel path, and the project's libtorch
// network at batch 1 on the same weights, in one run (Google Benchmark):
//   ./build/tests/relia_bench
// and single dense-layer products on each kernel path against Eigen's
// (--benchmark_filter=Product).
// After the benchmarks, a table: frames/s, the share of the 60 Hz frame
// budget, achieved GFLOP/s and weight bytes per frame, and the ratio against
// libtorch from the same run.
#include "random_weights.hpp"
#include "relia/model/animator.hpp"
#include "relia/model/features.hpp"
#include "relia/model/kernels.hpp"
#include "relia/model/tensor_names.hpp"
#ifdef RELIA_HAVE_TORCH
#include "relia/train/torch_network.hpp"
#endif

#include <benchmark/benchmark.h>

#include <array>
#include <cstdio>
#include <map>
#include <string>

using namespace relia;
using namespace relia::model;

namespace {

constexpr const char* kConfigs[] = {"default", "paper"};
constexpr int kTorchSequence = 60;  // frames per libtorch forward pass
constexpr double kFrameBudgetUs = 1e6 / 60.0;

// Every kernel path with float weights, and those that have them with half-precision weights.
std::vector<KernelChoice> kernel_choices()
{
    std::vector<KernelChoice> choices;
    for (KernelPath path : kKernelPaths) {
        choices.push_back({path, WeightPrecision::Float32});
        if (KernelChoice{path, WeightPrecision::Float16}.effective_weights() == WeightPrecision::Float16)
            choices.push_back({path, WeightPrecision::Float16});
    }
    return choices;
}

std::string choice_name(const KernelChoice& choice)
{
    return std::string(kernel_path_name(choice.path)) +
           (choice.effective_weights() == WeightPrecision::Float16 ? "-fp16" : "");
}

TrackerInput sample_input()
{
    TrackerInput in;
    in.valid_mask = 0b111;
    for (int r = 0; r < 3; ++r) in.poses[r].position = Eigen::Vector3f(0.2f * r, 1.3f, 0.0f);
    return in;
}

// Multiply-adds of one frame: per-token layers run on every joint token, the
// trackers' GRU on every tracker, the rest once; plus attention's two
// 22 x 22 products per layer.
double flops_per_frame(const NetworkConfig& config)
{
    namespace names = tensor_names;
    double macs = 0;
    for (const TensorSpec& spec : weight_layout(config)) {
        if (spec.shape.size() < 2 || spec.name == names::kJointEmbedding) continue;  // biases, norms
        double rows = 1;
        if (spec.name.starts_with(std::string(names::kTransformer) + ".layer")) rows = kJointCount;
        if (spec.name.starts_with(names::kRegressionGru)) rows = config.trackers;
        macs += rows * static_cast<double>(spec.size());
    }
    macs += config.layers * 2.0 * kJointCount * kJointCount * config.token_width();
    return 2 * macs;
}

double weight_bytes(const NetworkConfig& config, WeightPrecision precision)
{
    double floats = 0;
    for (const TensorSpec& spec : weight_layout(config)) floats += static_cast<double>(spec.size());
    return (precision == WeightPrecision::Float16 ? 2 : 4) * floats;
}

void AnimatorStep(benchmark::State& state, const char* name, KernelChoice choice)
{
    if (!kernel_path_supported(choice.path)) {
        state.SkipWithError("this CPU lacks the instruction set");
        return;
    }
    Animator animator(relia::testing::random_weights(*find_config(name), 1, 0.05f), choice);
    TrackerInput in = sample_input();
    for (auto _ : state) {
        in.poses[1].position.x() += 1e-4f;
        benchmark::DoNotOptimize(animator.step(in).positions[20].x());
    }
    state.counters["frames/s"] =
        benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// One dense layer's product alone, rows x depth -> outputs, weights in cache:
// the kernel on one path, or Eigen's product built with this build's flags.
constexpr int kProductShapes[][3] = {{22, 128, 384}, {22, 512, 1536}, {1, 768, 5632}};

void KernelProduct(benchmark::State& state, std::array<int, 3> shape, KernelPath path)
{
    if (!kernel_path_supported(path)) {
        state.SkipWithError("this CPU lacks the instruction set");
        return;
    }
    const auto [rows, depth, outputs] = shape;
    const std::vector<float> weights(static_cast<std::size_t>(outputs) * depth, 0.01f), bias(outputs, 0.1f),
        in(static_cast<std::size_t>(rows) * depth, 0.5f);
    std::vector<float> out(static_cast<std::size_t>(rows) * outputs);
    const PackedLinear packed(weights.data(), bias.data(), outputs, depth, {path, WeightPrecision::Float32});
    for (auto _ : state) {
        packed.apply(in.data(), rows, depth, out.data(), outputs);
        benchmark::DoNotOptimize(out.data());
    }
    state.counters["GFLOP/s"] =
        benchmark::Counter(2.0 * rows * depth * outputs * state.iterations() * 1e-9, benchmark::Counter::kIsRate);
}

void EigenProduct(benchmark::State& state, std::array<int, 3> shape)
{
    using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    const auto [rows, depth, outputs] = shape;
    const Matrix weights = Matrix::Constant(outputs, depth, 0.01f), in = Matrix::Constant(rows, depth, 0.5f);
    const Eigen::RowVectorXf bias = Eigen::RowVectorXf::Constant(outputs, 0.1f);
    Matrix out(rows, outputs);
    for (auto _ : state) {
        out.noalias() = in * weights.transpose();
        out.rowwise() += bias;
        benchmark::DoNotOptimize(out.data());
    }
    state.counters["GFLOP/s"] =
        benchmark::Counter(2.0 * rows * depth * outputs * state.iterations() * 1e-9, benchmark::Counter::kIsRate);
}

#ifdef RELIA_HAVE_TORCH
// The same network in libtorch, batch 1, one thread: one forward pass over
// kTorchSequence frames, as a training or offline user would run it.
void TorchForward(benchmark::State& state, const char* name)
{
    torch::set_num_threads(1);
    torch::NoGradGuard no_grad;
    const NetworkConfig& config = *find_config(name);
    const train::TorchNetwork net(relia::testing::random_weights(config, 1, 0.05f));
    const int features = feature_count(static_cast<int>(config.trackers));
    std::vector<float> f(kTorchSequence * features), rotation(kTorchSequence * 9), origin(kTorchSequence * 3);
    FeatureBuilder builder(static_cast<int>(config.trackers));
    TrackerInput in = sample_input();
    for (int t = 0; t < kTorchSequence; ++t) {
        in.poses[1].position.x() += 1e-4f;
        CanonicalFrame frame;
        builder.push(in, f.data() + t * features, frame);
        Eigen::Map<Eigen::Matrix<float, 3, 3, Eigen::RowMajor>>(rotation.data() + t * 9) = frame.rotation();
        Eigen::Map<Eigen::Vector3f>(origin.data() + t * 3) = frame.origin;
    }
    const train::SequenceInput input{torch::from_blob(f.data(), {1, kTorchSequence, features}).clone(),
                                     torch::from_blob(rotation.data(), {1, kTorchSequence, 3, 3}).clone(),
                                     torch::from_blob(origin.data(), {1, kTorchSequence, 3}).clone()};
    for (auto _ : state) benchmark::DoNotOptimize(net.forward(input).decoded.data_ptr<float>());
    state.counters["frames/s"] =
        benchmark::Counter(static_cast<double>(state.iterations()) * kTorchSequence, benchmark::Counter::kIsRate);
}
#endif

// Console output as usual, and each run's frames/s kept for the table.
class TableReporter : public benchmark::ConsoleReporter {
public:
    void ReportRuns(const std::vector<Run>& runs) override
    {
        ConsoleReporter::ReportRuns(runs);
        for (const Run& run : runs)
            if (!run.error_occurred && run.run_type == Run::RT_Iteration && run.counters.count("frames/s"))
                frames_per_second[run.benchmark_name()] = run.counters.at("frames/s").value;
    }
    std::map<std::string, double> frames_per_second;
};

void print_table(const std::map<std::string, double>& fps)
{
    std::printf("\n%-8s %-12s %10s %10s %12s %9s %11s %12s\n", "config", "path", "us/frame", "frames/s", "60 Hz share",
                "GFLOP/s", "MB weights", "vs libtorch");
    const auto row = [](const char* config_name, const std::string& path, double frames_per_second, double bytes,
                        const char* ratio) {
        const double us = 1e6 / frames_per_second;
        std::printf("%-8s %-12s %10.1f %10.0f %11.2f%% %9.1f %11.1f %12s\n", config_name, path.c_str(), us,
                    frames_per_second, 100.0 * us / kFrameBudgetUs,
                    flops_per_frame(*find_config(config_name)) * frames_per_second * 1e-9, bytes * 1e-6, ratio);
    };
    for (const char* name : kConfigs) {
        const NetworkConfig& config = *find_config(name);
        const auto torch = fps.find(std::string("TorchForward/") + name);
        for (const KernelChoice& choice : kernel_choices()) {
            const auto it = fps.find(std::string("AnimatorStep/") + name + "/" + choice_name(choice));
            if (it == fps.end()) continue;
            char ratio[32] = "-";
            if (torch != fps.end()) std::snprintf(ratio, sizeof ratio, "%.2fx", it->second / torch->second);
            row(name, choice_name(choice), it->second, weight_bytes(config, choice.effective_weights()), ratio);
        }
        if (torch != fps.end())
            row(name, "libtorch", torch->second, weight_bytes(config, WeightPrecision::Float32), "1.00x");
    }
    std::printf("(MFLOP per frame: default %.1f, paper %.1f; this CPU's widest kernel path: %s)\n",
                flops_per_frame(*find_config("default")) * 1e-6, flops_per_frame(*find_config("paper")) * 1e-6,
                std::string(kernel_path_name(best_kernel_path())).c_str());
}

}  // namespace

int main(int argc, char** argv)
{
    for (const char* name : kConfigs) {
        for (const KernelChoice& choice : kernel_choices())
            benchmark::RegisterBenchmark((std::string("AnimatorStep/") + name + "/" + choice_name(choice)).c_str(),
                                         AnimatorStep, name, choice)
                ->Unit(benchmark::kMicrosecond);
#ifdef RELIA_HAVE_TORCH
        benchmark::RegisterBenchmark((std::string("TorchForward/") + name).c_str(), TorchForward, name)
            ->Unit(benchmark::kMillisecond);
#endif
    }
    for (const auto& shape : kProductShapes) {
        const std::array<int, 3> dims{shape[0], shape[1], shape[2]};
        const std::string size =
            std::to_string(shape[0]) + "x" + std::to_string(shape[1]) + "x" + std::to_string(shape[2]);
        for (KernelPath path : kKernelPaths)
            benchmark::RegisterBenchmark(("KernelProduct/" + size + "/" + std::string(kernel_path_name(path))).c_str(),
                                         KernelProduct, dims, path)
                ->Unit(benchmark::kMicrosecond);
        benchmark::RegisterBenchmark(("EigenProduct/" + size).c_str(), EigenProduct, dims)
            ->Unit(benchmark::kMicrosecond);
    }
    std::printf("kernel path: %s (this CPU runs:", std::string(kernel_path_name(best_kernel_path())).c_str());
    for (KernelPath path : supported_kernel_paths()) std::printf(" %s", std::string(kernel_path_name(path)).c_str());
    std::printf(")\n");
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    TableReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
    print_table(reporter.frames_per_second);
    benchmark::Shutdown();
    return 0;
}
