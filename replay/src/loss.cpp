// SPDX-License-Identifier: Apache-2.0
#include "relia/replay/loss.hpp"

#include "relia/core/random.hpp"

#include "relia/core/tracker_frame.hpp"

#include <charconv>
#include <cstdio>

namespace relia::replay {
namespace {

constexpr int kHandRoles[2] = {static_cast<int>(TrackerRole::LeftHand), static_cast<int>(TrackerRole::RightHand)};

template <class T>
bool parse_number(std::string_view s, T& value)
{
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
    return ec == std::errc() && end == s.data() + s.size();
}

}  // namespace

Result<LossSpec> parse_loss_spec(std::string_view text)
{
    const auto colon = text.find(':');
    const std::string_view kind = text.substr(0, colon);
    const std::string_view arg = colon == std::string_view::npos ? std::string_view() : text.substr(colon + 1);
    const auto bad = [&](std::string_view why) {
        return Error{"--loss \"" + std::string(text) + "\": " + std::string(why) +
                     " (expected none, instantaneous:P, prolonged:M[/PERIOD] or hand-gaps)"};
    };
    LossSpec spec;
    if (kind == "none" && arg.empty()) return spec;
    if (kind == "hand-gaps" && arg.empty()) {
        spec.kind = LossSpec::Kind::HandGaps;
        return spec;
    }
    if (kind == "instantaneous" || kind == "inst") {
        spec.kind = LossSpec::Kind::Instantaneous;
        if (!parse_number(arg, spec.probability) || !(spec.probability >= 0.0 && spec.probability <= 1.0))
            return bad("the probability must be a number in [0, 1]");
        return spec;
    }
    if (kind == "prolonged") {
        spec.kind = LossSpec::Kind::Prolonged;
        const auto slash = arg.find('/');
        if (!parse_number(arg.substr(0, slash), spec.lost_frames) ||
            (slash != std::string_view::npos && !parse_number(arg.substr(slash + 1), spec.period)))
            return bad("M and PERIOD must be whole numbers of frames");
        if (spec.period <= 0 || spec.lost_frames < 0 || spec.lost_frames > spec.period)
            return bad("need 0 <= M <= PERIOD and PERIOD > 0");
        return spec;
    }
    return bad("unknown loss scenario");
}

std::string describe(const LossSpec& spec)
{
    char buf[96];
    switch (spec.kind) {
        case LossSpec::Kind::None: return "none";
        case LossSpec::Kind::Instantaneous:
            std::snprintf(buf, sizeof buf, "instantaneous p=%g", spec.probability);
            return buf;
        case LossSpec::Kind::Prolonged:
            std::snprintf(buf, sizeof buf, "prolonged M=%d of every %d frames", spec.lost_frames, spec.period);
            return buf;
        case LossSpec::Kind::HandGaps: return "hand gaps";
    }
    return "unknown";
}

LossInjector::LossInjector(const LossSpec& spec, std::uint64_t seed) : spec_(spec), seed_(seed), rng_(seed) {}

void LossInjector::reset()
{
    rng_.seed(seed_);
    frame_ = 0;
    hands_[0] = hands_[1] = HandGapState{};
}

double LossInjector::uniform() { return uniform01(rng_); }

bool LossInjector::hand_lost(int hand)
{
    HandGapState& s = hands_[hand];
    if (s.remaining > 0) {
        if (--s.remaining == 0) s.cooldown = HandGapPolicy::min_spacing;
        return true;
    }
    const double u = uniform();  // drawn every frame so the stream does not depend on state
    if (frame_ >= HandGapPolicy::warmup && s.cooldown == 0 && u < HandGapPolicy::start_probability) {
        const int span = HandGapPolicy::max_length - HandGapPolicy::min_length + 1;
        const int length = HandGapPolicy::min_length + static_cast<int>(uniform() * span);
        s.remaining = length - 1;
        return true;
    }
    if (s.cooldown > 0) --s.cooldown;
    return false;
}

std::uint8_t LossInjector::next_lost_mask()
{
    std::uint8_t lost = 0;
    switch (spec_.kind) {
        case LossSpec::Kind::None: break;
        case LossSpec::Kind::Instantaneous:
            for (int r = 0; r < kTrackerRoleCount; ++r)
                if (uniform() < spec_.probability) lost |= role_bit(r);
            break;
        case LossSpec::Kind::Prolonged:
            if (static_cast<int>(frame_ % spec_.period) >= spec_.period - spec_.lost_frames) lost = kAllRoles;
            break;
        case LossSpec::Kind::HandGaps:
            for (int h = 0; h < 2; ++h)
                if (hand_lost(h)) lost |= role_bit(kHandRoles[h]);
            break;
    }
    ++frame_;
    return lost;
}

std::vector<std::uint8_t> training_loss(int length, double p, std::mt19937_64& rng, bool returns)
{
    std::vector<std::uint8_t> lost(length, 0);
    const double treatment = uniform01(rng);
    if (treatment < 1.0 / 3.0) return lost;  // standard
    if (treatment < 2.0 / 3.0) {             // instantaneous
        for (auto& m : lost)
            for (int r = 0; r < kTrackerRoleCount; ++r)
                if (uniform01(rng) < p) m |= role_bit(r);
        return lost;
    }
    if (!returns) {
        for (int t = length / 2; t < length; ++t) lost[t] = kAllRoles;  // prolonged: the second half
        return lost;
    }
    // Prolonged with returns: spans lost and given back, so that the network
    // learns the return too (and a hand occluded while the head tracks).
    using Spans = TrainingLossSpans;
    const int longest = std::max(Spans::shortest, std::min(Spans::longest, length / 2));
    const auto draw = [&](int low, int high) { return low + static_cast<int>(uniform01(rng) * (high - low + 1)); };
    for (int t = draw(Spans::first_start.first, Spans::first_start.second); t < length;) {
        const double who = uniform01(rng);
        const std::uint8_t roles =
            who < 0.5    ? kAllRoles
            : who < 0.75 ? kBothHands
                         : role_bit(uniform01(rng) < 0.5 ? TrackerRole::LeftHand : TrackerRole::RightHand);
        const int end = std::min(length, t + draw(Spans::shortest, longest));
        for (; t < end; ++t) lost[t] = roles;
        t += draw(Spans::valid_between.first, Spans::valid_between.second);
    }
    return lost;
}

}  // namespace relia::replay
