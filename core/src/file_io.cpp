#include "relia/core/file_io.hpp"

#include "relia/core/unique_fd.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>

namespace relia {

Result<std::vector<std::byte>> read_file(const std::filesystem::path& path)
{
    // O_NONBLOCK: opening a FIFO with no writer must not hang the caller.
    const UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK));
    if (!fd) return Error{path.string() + ": cannot open: " + std::strerror(errno)};
    struct stat info {};
    if (fstat(fd.get(), &info) != 0) return Error{path.string() + ": cannot stat: " + std::strerror(errno)};
    if (S_ISDIR(info.st_mode)) return Error{path.string() + ": is a directory, not a file"};
    if (!S_ISREG(info.st_mode)) return Error{path.string() + ": is not a regular file (a FIFO, socket or device)"};
    if (static_cast<std::uint64_t>(info.st_size) > kMaxFileBytes)
        return Error{path.string() + ": " + std::to_string(info.st_size) + " bytes, more than the " +
                     std::to_string(kMaxFileBytes >> 20) + " MiB any Relia file has"};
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

Status write_file_atomically(const std::filesystem::path& path, std::span<const std::byte> bytes)
{
    const std::filesystem::path tmp = path.string() + ".tmp." + std::to_string(getpid());
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) return Error{tmp.string() + ": cannot create: " + std::strerror(errno)};
        out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
        out.flush();
        if (!out) {
            std::error_code ignored;
            std::filesystem::remove(tmp, ignored);
            return Error{tmp.string() + ": write failed (disk full?)"};
        }
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) {
        std::error_code ignored;  // keep the rename's reason, not the clean-up's
        std::filesystem::remove(tmp, ignored);
        const bool folder = std::filesystem::is_directory(path, ignored);
        return Error{path.string() + ": cannot move the written file into place: " + ec.message() +
                     (folder ? " (it is a folder: name a file)" : "")};
    }
    return Ok{};
}

std::filesystem::path installed_or_source(const std::filesystem::path& installed, const std::filesystem::path& source)
{
    std::error_code error;  // an unreadable parent folder means "not installed", not an exception
    return std::filesystem::exists(installed, error) ? installed : source;
}

}  // namespace relia
