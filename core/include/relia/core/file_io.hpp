// Whole-file reads and atomic writes shared by the recording and importer code.
#pragma once

#include "relia/core/result.hpp"

#include <cstddef>
#include <filesystem>
#include <span>
#include <vector>

namespace relia {

Result<std::vector<std::byte>> read_file(const std::filesystem::path& path);
// Writes `bytes` to `path` through a temporary file and rename.
// `installed` when it exists, else `source` (a file shipped with the
// project: found installed, or else in the source tree it was built from).
std::filesystem::path installed_or_source(const std::filesystem::path& installed, const std::filesystem::path& source);

Status write_file_atomically(const std::filesystem::path& path, std::span<const std::byte> bytes);

}  // namespace relia
