// Seeded, reproducible tracker-loss injection: the scenarios of the
// ReliaAvatar paper (section 4.3) plus hand-only gaps. The injector is a
// streaming state machine so the daemon, the replay driver and the evaluation
// all draw the same masks from the same seed.
#pragma once

#include "relia/core/result.hpp"
#include "relia/core/skeleton.hpp"

#include <cstdint>
#include <random>
#include <string>
#include <string_view>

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

}  // namespace relia::replay
