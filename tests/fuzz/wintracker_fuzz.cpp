// SPDX-License-Identifier: Apache-2.0
// Fuzz target: WintrackerIII input reports.
#include "device_check.hpp"

#include "relia/drivers/hid/wintracker.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace relia;
    if (const auto record = drivers::wintracker::parse_report({data, size}))
        fuzz::check(record->sensor >= 0 && record->sensor < drivers::wintracker::kSensorCount);
    drivers::wintracker::WintrackerProtocol protocol(2);
    fuzz::feed_in_pieces(protocol, data, size, drivers::wintracker::kReportSize);
    return 0;
}
