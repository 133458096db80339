// SPDX-License-Identifier: Apache-2.0
// Fuzz target: CAN tracker frames, 16 bytes (a struct can_frame) at a time.
#include "device_check.hpp"

#include "relia/drivers/can/can_tracker.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace relia;
    drivers::can_tracker::CanTrackerProtocol protocol(drivers::can_tracker::kDefaultBaseId,
                                                      drivers::can_tracker::kMaxTrackers - 1);
    fuzz::feed_in_pieces(protocol, data, size, sizeof(can_frame));
    return 0;
}
