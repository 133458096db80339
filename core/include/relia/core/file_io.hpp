// SPDX-License-Identifier: Apache-2.0
// Whole-file reads and atomic writes shared by the recording and importer code.
#pragma once

#include "relia/core/result.hpp"

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string_view>
#include <vector>

namespace relia {

// The largest file any reader takes: the paper-size weights are 72 MB, a
// long recording a few hundred; a bigger file is refused before allocating.
inline constexpr std::uint64_t kMaxFileBytes = std::uint64_t{2} << 30;

// A configuration or calibration file: a few KB; more is a mistake, refused
// before the main thread spends its watchdog's time reading it.
inline constexpr std::uint64_t kMaxTextFileBytes = std::uint64_t{1} << 20;

// The whole of a regular file; a directory, FIFO, socket or device, or a
// file over `max_bytes`, is an error naming the path (nothing blocks).
Result<std::vector<std::byte>> read_file(const std::filesystem::path& path, std::uint64_t max_bytes = kMaxFileBytes);

// Writes `bytes` to `path` through a temporary file of a random name created
// exclusively (never through a link or FIFO someone planted), synced, then
// renamed into place; the file's mode is 0666 less the umask.
Status write_file_atomically(const std::filesystem::path& path, std::span<const std::byte> bytes);

// `dir` is a real folder (not a link) of this user's that no one else may
// write in, made with `mode` when missing and `create`; without `create`, a
// missing one is fine. The error ends with `remedy`, what to do about it.
Status check_own_folder(const std::filesystem::path& dir, mode_t mode, bool create, std::string_view remedy);

// `installed` when it exists, else `source` (a file shipped with the
// project: found installed, or else in the source tree it was built from).
std::filesystem::path installed_or_source(const std::filesystem::path& installed, const std::filesystem::path& source);

}  // namespace relia
