// SPDX-License-Identifier: Apache-2.0
// Seeded, reproducible tracker-loss simulation, the one place it is written:
//   - the evaluation's scenarios (the ReliaAvatar paper, section 4.3) plus
//     hand-only gaps, as a streaming state machine (LossInjector), so that
//     the daemon, the replay driver and the evaluation all draw the same
//     masks from the same seed;
//   - the training treatment of one sequence (paper section 3.4,
//     training_loss), drawn whole, as the trainer builds a batch.
// The two "prolonged" rules differ on purpose: the benchmark loses the last
// M frames of every 80 of a long recording; a training sequence is short,
// and loses its second half (or, with returns, spans lost and given back).
#pragma once

#include "relia/core/result.hpp"
#include "relia/core/skeleton.hpp"

#include <cstdint>
#include <random>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace relia::replay {

struct LossSpec {
    enum class Kind : std::uint8_t {
        None,
        Instantaneous,  // each tracker lost independently with `probability` each frame
        Prolonged,      // all trackers lost for the last `lost_frames` frames of every `period`
        HandGaps,       // each hand lost for 31-120 frames at a time (see HandGapPolicy)
    };
    Kind kind = Kind::None;
    double probability = 0.0;
    int lost_frames = 0;
    int period = 80;
};

// Hand-gap policy: a gap starts with `start_probability` per frame, lasts a
// uniformly drawn `min_length`..`max_length` frames, follows the previous gap
// by at least `min_spacing` clear frames, and none starts before `warmup`.
struct HandGapPolicy {
    static constexpr double start_probability = 0.025;
    static constexpr int min_length = 31;
    static constexpr int max_length = 120;
    static constexpr int min_spacing = 60;
    static constexpr int warmup = 60;
};

// "none", "instantaneous:P" (alias "inst:P"), "prolonged:M" (or "prolonged:M/PERIOD"), "hand-gaps".
Result<LossSpec> parse_loss_spec(std::string_view text);
std::string describe(const LossSpec& spec);

class LossInjector {
public:
    LossInjector(const LossSpec& spec, std::uint64_t seed);

    // Bit r of the result set: the tracker of role r is lost this frame.
    // Call once per frame, in order; allocates nothing.
    std::uint8_t next_lost_mask();
    void reset();

    const LossSpec& spec() const { return spec_; }

private:
    double uniform();  // [0, 1), identical on every platform for a given seed
    bool hand_lost(int hand);

    LossSpec spec_;
    std::uint64_t seed_;
    std::mt19937_64 rng_;
    std::uint64_t frame_ = 0;
    struct HandGapState {
        int remaining = 0;  // frames of the current gap still to come
        int cooldown = 0;   // clear frames still required before the next gap
    };
    HandGapState hands_[2];
};

// The prolonged treatment with returns, in frames.
struct TrainingLossSpans {
    static constexpr int shortest = 10, longest = 60;  // a span; at most half the sequence
    static constexpr std::pair<int, int> first_start{8, 24}, valid_between{10, 40};
};

// Simulation treatment of one training sequence of `length` frames:
// standard, instantaneous (each tracker lost with `p` per frame) or
// prolonged (the second half lost; with `returns`, TrainingLossSpans), each
// with probability 1/3. Bit r of frame t's mask: role r is lost.
std::vector<std::uint8_t> training_loss(int length, double p, std::mt19937_64& rng, bool returns = false);

}  // namespace relia::replay
