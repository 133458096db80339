// SPDX-License-Identifier: Apache-2.0
// A fuzz target's promises: a broken one aborts, so the fuzzer reports it.
#pragma once

#include <cmath>
#include <cstdlib>
#include <string_view>

namespace relia::fuzz {

inline void check(bool condition)
{
    if (!condition) std::abort();
}

// True when `result` is an error; then its message must name the input
// (`name`, as the target passed it to the parser).
template <class Result>
bool refused(const Result& result, std::string_view name)
{
    if (result) return false;
    check(result.error().message.starts_with(name));
    return true;
}

}  // namespace relia::fuzz
