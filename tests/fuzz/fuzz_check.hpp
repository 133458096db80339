// A fuzz target's promises: a broken one aborts, so the fuzzer reports it.
#pragma once

#include <cmath>
#include <cstdlib>

namespace relia::fuzz {

inline void check(bool condition)
{
    if (!condition) std::abort();
}

}  // namespace relia::fuzz
