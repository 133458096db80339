// SPDX-License-Identifier: Apache-2.0
// Fuzz target: .npy arrays (the members of AMASS .npz files). An accepted
// array holds exactly the product of its shape, whatever the header claims.
#include "fuzz_check.hpp"

#include "relia/data/npz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace relia;
    const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
    const Result<data::NpyArray> array = data::parse_npy(bytes, "fuzz.npy");
    if (fuzz::refused(array, "fuzz.npy")) return 0;
    std::size_t count = 1;
    for (std::size_t dim : array->shape) count *= dim;
    fuzz::check(count == array->values.size());
    fuzz::check(array->values.size() <= size);
    return 0;
}
