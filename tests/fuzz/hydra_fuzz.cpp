// SPDX-License-Identifier: Apache-2.0
// Fuzz target: Razer Hydra input reports.
#include "device_check.hpp"

#include "relia/drivers/hid/hydra.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace relia;
    const Result<drivers::hydra::Report> report = drivers::hydra::parse_report({data, size});
    fuzz::check(report.ok() == (size == drivers::hydra::kReportSize));
    drivers::hydra::HydraProtocol protocol;
    fuzz::feed_in_pieces(protocol, data, size, drivers::hydra::kReportSize);
    return 0;
}
