// SPDX-License-Identifier: Apache-2.0
// Fuzz target: .npz archives (zip of .npy members, stored or deflated) as
// AMASS ships them, read from memory through libzip and then imported. No
// crash, no allocation from a member's claimed size, an error names the file.
#include "fuzz_check.hpp"

#include "relia/data/npz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace relia;
    const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
    const Result<data::NpzArchive> archive = data::parse_npz(bytes, "fuzz.npz");
    if (fuzz::refused(archive, "fuzz.npz")) return 0;
    for (const auto& [name, array] : archive->arrays) {
        std::size_t count = 1;
        for (std::size_t dim : array.shape) count *= dim;
        fuzz::check(count == array.values.size());
    }
    return 0;
}
