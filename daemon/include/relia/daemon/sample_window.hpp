// SPDX-License-Identifier: Apache-2.0
// How long a tracker's sample stays good for the loop: about one period of
// its own device's rate, measured from the sample's own timestamp. A device
// whose clock beats against the loop's then never misses a tick, and a device
// that falls silent goes lost one window later, whatever the others do.
#pragma once

#include <algorithm>
#include <cstdint>

namespace relia::daemon {

class SampleWindow {
public:
    // A gap longer than this between two samples is a loss, not the device's
    // period; it is also the window while the period is not known yet.
    static constexpr std::int64_t kLongestPeriodNs = 100'000'000;
    // A sample may reach the loop this much after its period (scheduling and
    // transport delays), so a window is never shorter than a period plus it.
    static constexpr std::int64_t kDeliverySlackNs = 8'000'000;

    // `configured_ns` above 0: every sample's window (the user's choice);
    // 0: learned from the device's own rate.
    explicit SampleWindow(std::int64_t configured_ns = 0) : configured_ns_(configured_ns) {}

    // The window of a sample measured at `timestamp_ns`, learning the period
    // from the time since the last one.
    std::int64_t next(std::int64_t timestamp_ns)
    {
        const std::int64_t gap = timestamp_ns - last_ns_;
        if (last_ns_ != 0 && gap > 0 && gap <= kLongestPeriodNs)
            period_ns_ = period_ns_ == 0 ? gap : period_ns_ + (gap - period_ns_) / kSmoothing;
        last_ns_ = timestamp_ns;
        return window_ns();
    }

    std::int64_t window_ns() const
    {
        if (configured_ns_ > 0) return configured_ns_;
        if (period_ns_ == 0) return kLongestPeriodNs;
        return std::max(period_ns_ + period_ns_ / 2, period_ns_ + kDeliverySlackNs);
    }
    std::int64_t period_ns() const { return period_ns_; }  // 0 before two samples

private:
    static constexpr std::int64_t kSmoothing = 8;  // a running mean over about 8 gaps

    std::int64_t configured_ns_;
    std::int64_t last_ns_ = 0;
    std::int64_t period_ns_ = 0;
};

}  // namespace relia::daemon
