// SPDX-License-Identifier: Apache-2.0
// Fuzz target: SolarXR message bundles as a runtime's solarxr driver sends
// them to reliad's server (the bytes after the length). Whatever arrives, no
// crash, no read outside the buffer (the FlatBuffers verifier runs first).
#include "fuzz_check.hpp"

#include "../../outputs/src/solarxr_protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace relia;
    const auto requests = outputs::solarxr::parse_bundle(std::span<const std::uint8_t>(data, size));
    if (!requests) fuzz::check(!requests.error().message.empty());
    return 0;
}
