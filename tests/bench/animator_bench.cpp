// Time of one Animator::step() per config (Google Benchmark):
//   ./build/tests/relia_bench --benchmark_filter=Step
#include "relia/model/animator.hpp"

#include <benchmark/benchmark.h>
#include <random>

using namespace relia::model;

static void AnimatorStep(benchmark::State& state, const char* name)
{
    const NetworkConfig& config = *find_config(name);
    std::mt19937 rng(1);
    std::normal_distribution<float> n(0.0f, 0.05f);
    Weights w{config, {}};
    for (const TensorSpec& spec : weight_layout(config)) {
        Tensor t{spec.name, spec.shape, std::vector<float>(spec.size())};
        for (float& v : t.values) v = n(rng);
        w.tensors.push_back(std::move(t));
    }
    Animator animator(w);
    TrackerInput in;
    in.valid_mask = 0b111;
    for (int r = 0; r < 3; ++r) in.poses[r].position = Eigen::Vector3f(0.2f * r, 1.3f, 0.0f);
    for (auto _ : state) {
        in.poses[1].position.x() += 1e-4f;
        benchmark::DoNotOptimize(animator.step(in).positions[20].x());
    }
    state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(AnimatorStep, default, "default")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(AnimatorStep, paper, "paper")->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
