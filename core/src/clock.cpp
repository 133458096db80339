// SPDX-License-Identifier: Apache-2.0
#include "relia/core/clock.hpp"

#include <ctime>

namespace relia {

std::int64_t monotonic_now_ns()
{
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace relia
