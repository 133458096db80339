// SPDX-License-Identifier: Apache-2.0
#include "relia/core/file_io.hpp"

#include "relia/core/unique_fd.hpp"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <system_error>

namespace relia {

Result<std::vector<std::byte>> read_file(const std::filesystem::path& path, std::uint64_t max_bytes)
{
    // O_NONBLOCK: opening a FIFO with no writer must not hang the caller.
    const UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK));
    if (!fd) return Error{path.string() + ": cannot open: " + std::strerror(errno)};
    struct stat info {};
    if (fstat(fd.get(), &info) != 0) return Error{path.string() + ": cannot stat: " + std::strerror(errno)};
    if (S_ISDIR(info.st_mode)) return Error{path.string() + ": is a directory, not a file"};
    if (!S_ISREG(info.st_mode)) return Error{path.string() + ": is not a regular file (a FIFO, socket or device)"};
    if (static_cast<std::uint64_t>(info.st_size) > max_bytes)
        return Error{path.string() + ": " + std::to_string(info.st_size) + " bytes, more than the " +
                     std::to_string(max_bytes >> 20) + " MiB a file of this kind may have"};
    std::vector<std::byte> bytes(static_cast<std::size_t>(info.st_size));
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::read(fd.get(), bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) return Error{path.string() + ": read failed: " + std::strerror(errno)};
        if (n == 0) return Error{path.string() + ": shrank while being read"};
        done += static_cast<std::size_t>(n);
    }
    return bytes;
}

namespace {

constexpr int kTemporaryNameTries = 16;

std::string errno_text() { return std::strerror(errno); }

// A name no one can predict beside `path`: 16 hex digits from the kernel's
// random source.
std::filesystem::path random_temporary_name(const std::filesystem::path& path)
{
    std::uint64_t bits = 0;
    if (getrandom(&bits, sizeof bits, 0) != static_cast<ssize_t>(sizeof bits))
        bits = static_cast<std::uint64_t>(getpid()) ^ static_cast<std::uint64_t>(time(nullptr)) << 20;
    char suffix[24];
    std::snprintf(suffix, sizeof suffix, ".tmp.%016llx", static_cast<unsigned long long>(bits));
    return path.string() + suffix;
}

Status write_all(int fd, std::span<const std::byte> bytes, const std::filesystem::path& name)
{
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) return Error{name.string() + ": write failed: " + errno_text()};
        done += static_cast<std::size_t>(n);
    }
    if (::fsync(fd) != 0) return Error{name.string() + ": cannot sync it to disk: " + errno_text()};
    return Ok{};
}

}  // namespace

Status write_file_atomically(const std::filesystem::path& path, std::span<const std::byte> bytes)
{
    std::filesystem::path tmp;
    UniqueFd fd;
    // O_EXCL with O_CREAT: an existing name, whether a file, a link or a FIFO, is never opened.
    for (int attempt = 0; attempt < kTemporaryNameTries && !fd; ++attempt) {
        tmp = random_temporary_name(path);
        fd = UniqueFd(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666));
        if (!fd && errno != EEXIST) return Error{tmp.string() + ": cannot create: " + errno_text()};
    }
    if (!fd) return Error{path.string() + ": cannot create a temporary file beside it: every name taken"};
    if (Status written = write_all(fd.get(), bytes, tmp); !written) {
        ::unlink(tmp.c_str());
        return written;
    }
    fd = UniqueFd();
    if (::rename(tmp.c_str(), path.c_str()) != 0) {
        const int reason = errno;  // keep the rename's reason, not the clean-up's
        ::unlink(tmp.c_str());
        std::error_code ignored;
        const bool folder = std::filesystem::is_directory(path, ignored);
        return Error{path.string() + ": cannot move the written file into place: " + std::strerror(reason) +
                     (folder ? " (it is a folder: name a file)" : "")};
    }
    // The rename itself is durable once the folder is synced.
    const std::filesystem::path parent = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
    if (const UniqueFd folder(::open(parent.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC)); folder)
        ::fsync(folder.get());
    return Ok{};
}

Status check_own_folder(const std::filesystem::path& dir, mode_t mode, bool create, std::string_view remedy)
{
    if (create && ::mkdir(dir.c_str(), mode) != 0 && errno != EEXIST)
        return Error{"cannot create " + dir.string() + ": " + errno_text()};
    struct stat st {};
    if (::lstat(dir.c_str(), &st) != 0) {
        if (!create && errno == ENOENT) return Ok{};
        return Error{"cannot read " + dir.string() + ": " + errno_text()};
    }
    if (!S_ISDIR(st.st_mode) || st.st_uid != geteuid() || (st.st_mode & (S_IWGRP | S_IWOTH))) {
        char octal[8];
        std::snprintf(octal, sizeof octal, "%04o", static_cast<unsigned>(st.st_mode & 07777));
        return Error{dir.string() + " must be a folder of uid " + std::to_string(geteuid()) +
                     " that no one else may write in (it is " + (S_ISDIR(st.st_mode) ? "a folder" : "not a folder") +
                     " of uid " + std::to_string(st.st_uid) + ", mode " + octal + "): " + std::string(remedy)};
    }
    return Ok{};
}

std::filesystem::path installed_or_source(const std::filesystem::path& installed, const std::filesystem::path& source)
{
    std::error_code error;  // an unreadable parent folder means "not installed", not an exception
    return std::filesystem::exists(installed, error) ? installed : source;
}

}  // namespace relia
