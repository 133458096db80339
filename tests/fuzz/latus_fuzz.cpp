// SPDX-License-Identifier: Apache-2.0
// Fuzz target: the Latus bulk byte stream, cut into reads of varying size
// (the first byte picks the size).
#include "device_check.hpp"

#include "relia/drivers/usb/latus.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace relia;
    if (size == 0) return 0;
    const std::size_t piece = 1 + data[0] % 97;
    drivers::latus::LatusProtocol protocol(drivers::latus::kMaxStation);
    fuzz::feed_in_pieces(protocol, data + 1, size - 1, piece);
    if (const auto record = drivers::latus::parse_record({data, size}))
        fuzz::check(record->station >= 1 && record->station <= drivers::latus::kMaxStation);
    return 0;
}
