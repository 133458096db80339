// SPDX-License-Identifier: Apache-2.0
// A lock-free, wait-free latest-value slot between one writer thread (a
// driver) and one reader thread (the loop): a triple buffer. The writer never
// waits for the reader and the reader always gets the newest complete value.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace relia {

template <class T>
class LatestValue {
public:
    // Writer side.
    void publish(const T& value)
    {
        buffers_[back_] = value;
        back_ = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel) & kIndexMask;
    }

    // Reader side: true (and `out` set) when a value arrived since the last
    // call; false leaves `out` untouched.
    bool take(T& out)
    {
        if (!(middle_.load(std::memory_order_relaxed) & kFresh)) return false;
        front_ = middle_.exchange(front_, std::memory_order_acq_rel) & kIndexMask;
        out = buffers_[front_];
        return true;
    }

private:
    static constexpr std::uint32_t kFresh = 4;
    static constexpr std::uint32_t kIndexMask = 3;
    static_assert(std::atomic<std::uint32_t>::is_always_lock_free);

    std::array<T, 3> buffers_{};
    std::uint32_t back_ = 0;  // the writer's
    alignas(64) std::atomic<std::uint32_t> middle_{1};
    alignas(64) std::uint32_t front_ = 2;  // the reader's
};

}  // namespace relia
