#include "relia/core/file_io.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>
#include <unistd.h>

namespace relia {

Result<std::vector<std::byte>> read_file(const std::filesystem::path& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) return Error{path.string() + ": cannot open: " + std::strerror(errno)};
    in.seekg(0, std::ios::end);
    const auto size = static_cast<std::size_t>(in.tellg());
    in.seekg(0);
    std::vector<std::byte> bytes(size);
    if (!in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size)))
        return Error{path.string() + ": read failed"};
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
        std::filesystem::remove(tmp, ec);
        return Error{path.string() + ": cannot move the written file into place: " + ec.message()};
    }
    return Ok{};
}

std::filesystem::path installed_or_source(const std::filesystem::path& installed, const std::filesystem::path& source)
{
    return std::filesystem::exists(installed) ? installed : source;
}

}  // namespace relia
