// SPDX-License-Identifier: Apache-2.0
// NumPy .npy arrays and .npz archives (a zip of .npy members, stored or
// deflated), read with libzip. Little-endian float16/32/64 (and integer)
// arrays in C order; values are widened to double.
#pragma once

#include "relia/core/result.hpp"

#include <cstddef>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace relia::data {

struct NpyArray {
    std::vector<std::size_t> shape;  // empty for a 0-d array (a scalar)
    std::vector<double> values;      // C order
};

// `name` (e.g. "file.npz:poses.npy") appears in error messages.
Result<NpyArray> parse_npy(std::span<const std::byte> bytes, std::string_view name);

// Every .npy member of the archive, keyed by its name without ".npy".
// Members of a dtype relia does not read (strings, objects, booleans) are set
// aside with the reason, so a caller that needs one can say why it is unusable.
struct NpzArchive {
    std::map<std::string, NpyArray> arrays;
    std::map<std::string, std::string> set_aside;
};
Result<NpzArchive> read_npz(const std::filesystem::path& path);
// The same from bytes in memory; `name` appears in error messages.
Result<NpzArchive> parse_npz(std::span<const std::byte> bytes, std::string_view name);

}  // namespace relia::data
