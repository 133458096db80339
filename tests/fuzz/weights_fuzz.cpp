// SPDX-License-Identifier: Apache-2.0
// Fuzz target: .rlw weights files. The harness fixes up the trailing CRC-32,
// so the fuzzer reaches the table and shape checks behind the checksum. An
// accepted file has every tensor of its config's layout, each the right size,
// and the contact head's whole or none of them.
#include "fuzz_check.hpp"

#include "relia/model/network_config.hpp"
#include "relia/model/weights.hpp"

#include <zlib.h>

#include <cstring>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace relia;
    std::vector<std::byte> bytes(reinterpret_cast<const std::byte*>(data),
                                 reinterpret_cast<const std::byte*>(data) + size);
    if (bytes.size() >= 4) {
        const auto crc = static_cast<std::uint32_t>(
            crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size() - 4)));
        std::memcpy(bytes.data() + bytes.size() - 4, &crc, 4);
    }
    const Result<model::Weights> weights = model::parse_weights(bytes, "fuzz.rlw");
    if (fuzz::refused(weights, "fuzz.rlw")) return 0;
    // The contact head is optional, and then whole.
    const std::vector<model::TensorSpec> layout = model::weight_layout(weights->config, weights->has_contact_head());
    fuzz::check(layout.size() == weights->tensors.size());
    for (std::size_t i = 0; i < layout.size(); ++i) {
        fuzz::check(weights->tensors[i].name == layout[i].name);
        fuzz::check(weights->tensors[i].values.size() == layout[i].size());
    }
    return 0;
}
