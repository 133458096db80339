// Whole-file reads and atomic writes shared by the recording and importer code.
#pragma once

#include "relia/core/result.hpp"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

namespace relia {

// The largest file any reader takes: the paper-size weights are 72 MB, a
// long recording a few hundred; a bigger file is refused before allocating.
inline constexpr std::uint64_t kMaxFileBytes = std::uint64_t{2} << 30;

// The whole of a regular file; a directory, FIFO, socket or device, or a
// file over kMaxFileBytes, is an error naming the path (nothing blocks).
Result<std::vector<std::byte>> read_file(const std::filesystem::path& path);
// Writes `bytes` to `path` through a temporary file and rename.
// `installed` when it exists, else `source` (a file shipped with the
// project: found installed, or else in the source tree it was built from).
std::filesystem::path installed_or_source(const std::filesystem::path& installed, const std::filesystem::path& source);

Status write_file_atomically(const std::filesystem::path& path, std::span<const std::byte> bytes);

}  // namespace relia
