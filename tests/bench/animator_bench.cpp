// Time of one Animator::step() per config (Google Benchmark):
//   ./build/tests/relia_bench --benchmark_filter=Step
#include "random_weights.hpp"
#include "relia/model/animator.hpp"

#include <benchmark/benchmark.h>

using namespace relia;
using namespace relia::model;

static void AnimatorStep(benchmark::State& state, const char* name)
{
    const NetworkConfig& config = *find_config(name);
    Animator animator(relia::testing::random_weights(config, 1, 0.05f));
    TrackerInput in;
    in.valid_mask = 0b111;
    for (int r = 0; r < 3; ++r) in.poses[r].position = Eigen::Vector3f(0.2f * r, 1.3f, 0.0f);
    for (auto _ : state) {
        in.poses[1].position.x() += 1e-4f;
        benchmark::DoNotOptimize(animator.step(in).positions[20].x());
    }
    state.counters["frames/s"] =
        benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(AnimatorStep, default, "default")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(AnimatorStep, paper, "paper")->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
