// SPDX-License-Identifier: Apache-2.0
// Little-endian bytes for the project's file formats: appending values to a
// buffer, and bounds-checked reads from a span where every failure names the
// source and the byte offset. Shared by the file formats of model/ and replay/.
#pragma once

#include "relia/core/result.hpp"

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace relia {

static_assert(std::endian::native == std::endian::little, "file formats assume a little-endian host");

inline void append_bytes(std::vector<std::byte>& out, const void* data, std::size_t size)
{
    const std::size_t at = out.size();
    out.resize(at + size);
    if (size) std::memcpy(out.data() + at, data, size);
}

template <class T>
void append(std::vector<std::byte>& out, const T& value)
{
    static_assert(std::is_trivially_copyable_v<T>);
    append_bytes(out, &value, sizeof value);
}

class ByteReader {
public:
    ByteReader(std::span<const std::byte> bytes, std::string_view name) : bytes_(bytes), name_(name) {}

    std::size_t offset() const { return offset_; }
    std::size_t remaining() const { return bytes_.size() - offset_; }
    void seek(std::size_t offset) { offset_ = offset; }

    Error error_at(std::size_t offset, std::string_view what) const
    {
        return Error{std::string(name_) + ": at byte offset " + std::to_string(offset) + ": " + std::string(what)};
    }

    // Reads a trivially copyable value; false (and error set) when too short.
    template <class T>
    bool read(T& value, std::string_view field, Error& error)
    {
        static_assert(std::is_trivially_copyable_v<T>);
        if (remaining() < sizeof(T)) {
            error = truncated(field, sizeof(T));
            return false;
        }
        std::memcpy(&value, bytes_.data() + offset_, sizeof(T));
        offset_ += sizeof(T);
        return true;
    }

    bool read_string(std::string& value, std::size_t length, std::string_view field, Error& error)
    {
        if (remaining() < length) {
            error = truncated(field, length);
            return false;
        }
        value.assign(reinterpret_cast<const char*>(bytes_.data() + offset_), length);
        offset_ += length;
        return true;
    }

private:
    Error truncated(std::string_view field, std::size_t need) const
    {
        return error_at(offset_, "truncated: " + std::string(field) + " needs " + std::to_string(need) + " bytes, " +
                                     std::to_string(remaining()) + " left");
    }

    std::span<const std::byte> bytes_;
    std::string_view name_;
    std::size_t offset_ = 0;
};

}  // namespace relia
