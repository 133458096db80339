// SPDX-License-Identifier: Apache-2.0
#include "relia/replay/loss.hpp"

#include "relia/core/tracker_frame.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <random>
#include <vector>

using namespace relia;
using namespace relia::replay;

namespace {
constexpr std::uint8_t kHead = 1, kLeft = 2, kRight = 4, kPelvis = 8;

std::vector<std::uint8_t> masks(const LossSpec& spec, std::uint64_t seed, int frames)
{
    LossInjector injector(spec, seed);
    std::vector<std::uint8_t> out(frames);
    for (auto& m : out) m = injector.next_lost_mask();
    return out;
}
}  // namespace

TEST(LossSpec, ParsesEveryScenarioAndRejectsNonsense)
{
    EXPECT_EQ(parse_loss_spec("none")->kind, LossSpec::Kind::None);
    const auto inst = parse_loss_spec("instantaneous:0.25");
    ASSERT_TRUE(inst);
    EXPECT_EQ(inst->kind, LossSpec::Kind::Instantaneous);
    EXPECT_DOUBLE_EQ(inst->probability, 0.25);
    EXPECT_DOUBLE_EQ(parse_loss_spec("inst:0.5")->probability, 0.5);
    const auto pro = parse_loss_spec("prolonged:40");
    ASSERT_TRUE(pro);
    EXPECT_EQ(pro->lost_frames, 40);
    EXPECT_EQ(pro->period, 80);
    EXPECT_EQ(parse_loss_spec("prolonged:10/50")->period, 50);
    EXPECT_EQ(parse_loss_spec("hand-gaps")->kind, LossSpec::Kind::HandGaps);
    for (const char* bad : {"inst:1.5", "inst:-0.1", "inst:x", "prolonged:90", "prolonged:", "sometimes", "none:3", ""})
        EXPECT_FALSE(parse_loss_spec(bad)) << bad;
    EXPECT_NE(parse_loss_spec("inst:2").error().message.find("[0, 1]"), std::string::npos);
}

TEST(LossInjector, InstantaneousRateMatchesP)
{
    for (const double p : {0.1, 0.5, 0.9}) {
        const auto m = masks({LossSpec::Kind::Instantaneous, p, 0, 80}, 11, 100000);
        for (const std::uint8_t bit : {kHead, kLeft, kRight, kPelvis}) {
            int lost = 0;
            for (auto x : m) lost += (x & bit) != 0;
            EXPECT_NEAR(lost / 100000.0, p, 0.01) << "p=" << p << " bit " << int(bit);
        }
        // Trackers drop independently: both hands lost together about p^2 of the time.
        int both = 0;
        for (auto x : m) both += (x & (kLeft | kRight)) == (kLeft | kRight);
        EXPECT_NEAR(both / 100000.0, p * p, 0.01);
    }
}

TEST(LossInjector, ProlongedLosesExactlyTheLastMFramesOfEvery80)
{
    for (const int m : {20, 40, 60}) {
        const auto lost = masks({LossSpec::Kind::Prolonged, 0.0, m, 80}, 1, 800);
        for (int f = 0; f < 800; ++f) {
            const bool expected = f % 80 >= 80 - m;  // M = 20: frames 60-79 of every 80
            EXPECT_EQ(lost[f], expected ? 0x0F : 0x00) << "M=" << m << " frame " << f;
        }
    }
}

TEST(LossInjector, HandGapsFollowThePolicy)
{
    const auto lost = masks({LossSpec::Kind::HandGaps, 0.0, 0, 80}, 99, 200000);
    int gaps = 0;
    for (const std::uint8_t bit : {kLeft, kRight}) {
        int start = -1, last_end = -1000;
        for (int f = 0; f <= static_cast<int>(lost.size()); ++f) {
            const bool is_lost = f < static_cast<int>(lost.size()) && (lost[f] & bit);
            if (is_lost && start < 0) {
                start = f;
                EXPECT_GE(f, HandGapPolicy::warmup);
                EXPECT_GE(f - last_end - 1, HandGapPolicy::min_spacing) << "gap at " << f;
            } else if (!is_lost && start >= 0) {
                const int length = f - start;
                if (f < static_cast<int>(lost.size())) {
                    EXPECT_GE(length, HandGapPolicy::min_length);
                    EXPECT_LE(length, HandGapPolicy::max_length);
                }
                last_end = f - 1;
                start = -1;
                ++gaps;
            }
        }
    }
    for (auto x : lost) EXPECT_EQ(x & (kHead | kPelvis), 0);
    // Expected cycle: 60 clear + 1/0.025 waiting + 75.5 lost = 175.5 frames.
    EXPECT_NEAR(gaps / 2.0, 200000 / 175.5, 200000 / 175.5 * 0.05);
}

TEST(LossInjector, SameSeedSameMasksAndResetReplays)
{
    const LossSpec spec{LossSpec::Kind::Instantaneous, 0.3, 0, 80};
    EXPECT_EQ(masks(spec, 5, 1000), masks(spec, 5, 1000));
    EXPECT_NE(masks(spec, 5, 1000), masks(spec, 6, 1000));
    LossInjector injector(spec, 5);
    std::vector<std::uint8_t> first(500), second(500);
    for (auto& m : first) m = injector.next_lost_mask();
    injector.reset();
    for (auto& m : second) m = injector.next_lost_mask();
    EXPECT_EQ(first, second);
    // The stream is fixed by the standard's mt19937_64: pin its first masks so
    // that a change of generator (which would change every reported figure) is noticed.
    const std::vector<std::uint8_t> pinned{0x0F, 0x0D, 0x04, 0x0E, 0x0D, 0x0D, 0x0F, 0x08};
    EXPECT_EQ(masks({LossSpec::Kind::Instantaneous, 0.5, 0, 80}, 1, 8), pinned);
}

TEST(TrainingLoss, DrawsEachTreatmentAThirdOfTheTime)
{
    std::mt19937_64 rng(1);
    int standard = 0, prolonged = 0, instantaneous = 0, lost = 0, slots = 0;
    for (int i = 0; i < 3000; ++i) {
        const auto mask = training_loss(32, 0.1, rng);
        const bool second_half = mask[16] == 0x0F && mask[31] == 0x0F && mask[15] == 0 && mask[0] == 0;
        bool any = false;
        for (auto m : mask) any |= m != 0;
        if (!any)
            ++standard;
        else if (second_half && std::count(mask.begin() + 16, mask.end(), 0x0F) == 16)
            ++prolonged;
        else {
            ++instantaneous;
            for (auto m : mask) {
                lost += std::popcount(static_cast<unsigned>(m));
                slots += 4;
            }
        }
    }
    EXPECT_NEAR(standard / 3000.0, 1.0 / 3.0 + std::pow(0.9, 128) / 3.0, 0.03);
    EXPECT_NEAR(prolonged / 3000.0, 1.0 / 3.0, 0.03);
    EXPECT_NEAR(lost / double(slots), 0.1, 0.01);
}

TEST(TrainingLoss, TheProlongedTreatmentWithReturnsGivesTheTrackersBack)
{
    // Spans of 10 to 60 lost frames (all trackers, both hands or one), each
    // followed by at least 10 measured frames unless the sequence ends first;
    // the second half is not simply lost.
    std::mt19937_64 rng(2);
    const std::uint8_t hands = kBothHands;
    int spans = 0, all = 0, returns = 0, longest = 0;
    for (int i = 0; i < 3000; ++i) {
        // With p = 0 the instantaneous treatment loses nothing: a loss is the prolonged one's.
        const auto mask = training_loss(160, 0.0, rng, true);
        EXPECT_EQ(mask[0], 0);
        for (std::size_t t = 0; t < mask.size();) {
            if (mask[t] == 0) {
                ++t;
                continue;
            }
            const std::uint8_t roles = mask[t];
            ASSERT_TRUE(roles == kAllRoles || roles == hands || roles == role_bit(TrackerRole::LeftHand) ||
                        roles == role_bit(TrackerRole::RightHand))
                << int(roles);
            std::size_t end = t;
            while (end < mask.size() && mask[end] == roles) ++end;
            const int length = static_cast<int>(end - t);
            ++spans;
            all += roles == kAllRoles;
            longest = std::max(longest, length);
            if (end == mask.size()) break;
            EXPECT_GE(length, 10);
            EXPECT_LE(length, 60);
            for (std::size_t k = end; k < std::min(mask.size(), end + 10); ++k) ASSERT_EQ(mask[k], 0) << "frame " << k;
            ++returns;
            t = end;
        }
    }
    EXPECT_GT(returns, 2000);
    EXPECT_EQ(longest, 60);
    EXPECT_NEAR(all / double(spans), 0.5, 0.05);
}
