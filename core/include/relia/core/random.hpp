// SPDX-License-Identifier: Apache-2.0
// The one uniform draw of the project's seeded simulations (tracker loss,
// training augmentation): identical on every platform for a given seed.
#pragma once

#include <random>

namespace relia {

// [0, 1): the top 53 bits of mt19937_64, whose output the standard fixes
// exactly; std::uniform_real_distribution is implementation-defined.
inline double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace relia
