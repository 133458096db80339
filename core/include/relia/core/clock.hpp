// SPDX-License-Identifier: Apache-2.0
// The one clock of the project: CLOCK_MONOTONIC, in nanoseconds.
#pragma once

#include <cstdint>

namespace relia {

std::int64_t monotonic_now_ns();

}  // namespace relia
