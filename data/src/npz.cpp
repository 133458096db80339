// SPDX-License-Identifier: Apache-2.0
#include "relia/data/npz.hpp"

#include "relia/core/file_io.hpp"

#include "relia/core/bytes.hpp"

#include <Eigen/Core>
#include <charconv>
#include <cstring>
#include <memory>
#include <zip.h>

namespace relia::data {
namespace {

// The value of `key` in the header dict, e.g. 'descr': '<f8' -> "'<f8'".
std::string_view dict_value(std::string_view header, std::string_view key)
{
    std::string quoted(1, '\'');
    quoted.append(key);
    quoted.push_back('\'');
    auto at = header.find(quoted);
    if (at == std::string_view::npos) return {};
    at = header.find(':', at + quoted.size());
    if (at == std::string_view::npos) return {};
    ++at;
    while (at < header.size() && header[at] == ' ') ++at;
    std::size_t end = at;
    if (at < header.size() && header[at] == '(') {
        end = header.find(')', at);
        if (end == std::string_view::npos) return {};
        return header.substr(at, end - at + 1);
    }
    while (end < header.size() && header[end] != ',' && header[end] != '}') ++end;
    return header.substr(at, end - at);
}

// Part of the error for members of a dtype relia does not read (strings,
// objects, booleans, complex), which read_npz sets aside.
constexpr std::string_view kNotNumeric = "is not a numeric dtype";

struct Dtype {
    char kind = 0;  // 'f', 'i', 'u'
    std::size_t size = 0;
};

template <class T>
double load(const std::byte* p)
{
    T v;
    std::memcpy(&v, p, sizeof v);
    return static_cast<double>(v);
}

double load_value(const Dtype& t, const std::byte* p)
{
    switch (t.kind) {
        case 'f':
            if (t.size == 2) {  // IEEE half precision, through Eigen's conversion
                std::uint16_t bits;
                std::memcpy(&bits, p, sizeof bits);
                return static_cast<double>(static_cast<float>(Eigen::numext::bit_cast<Eigen::half>(bits)));
            }
            return t.size == 4 ? load<float>(p) : load<double>(p);
        case 'i':
            return t.size == 1   ? load<std::int8_t>(p)
                   : t.size == 2 ? load<std::int16_t>(p)
                   : t.size == 4 ? load<std::int32_t>(p)
                                 : load<std::int64_t>(p);
        default:
            return t.size == 1   ? load<std::uint8_t>(p)
                   : t.size == 2 ? load<std::uint16_t>(p)
                   : t.size == 4 ? load<std::uint32_t>(p)
                                 : load<std::uint64_t>(p);
    }
}

struct ZipCloser {
    void operator()(zip_t* z) const { zip_discard(z); }
};
struct ZipFileCloser {
    void operator()(zip_file_t* f) const { zip_fclose(f); }
};

}  // namespace

Result<NpyArray> parse_npy(std::span<const std::byte> bytes, std::string_view name)
{
    ByteReader in(bytes, name);
    Error error;
    char magic[6];
    std::uint8_t major = 0, minor = 0;
    if (!in.read(magic, "magic", error)) return error;
    if (std::memcmp(magic, "\x93NUMPY", 6) != 0) return in.error_at(0, "not a .npy array (wrong magic)");
    if (!in.read(major, "version", error) || !in.read(minor, "version", error)) return error;
    std::uint32_t header_len = 0;
    if (major == 1) {
        std::uint16_t len16 = 0;
        if (!in.read(len16, "header length", error)) return error;
        header_len = len16;
    } else if (major == 2 || major == 3) {
        if (!in.read(header_len, "header length", error)) return error;
    } else {
        return in.error_at(6, "npy format version " + std::to_string(major) + " is not supported (1-3 are)");
    }
    std::string header;
    if (!in.read_string(header, header_len, "header", error)) return error;
    const std::size_t header_at = in.offset() - header_len;

    const std::string_view descr = dict_value(header, "descr");
    if (descr.size() != 5 || descr.front() != '\'' || descr.back() != '\'')
        return in.error_at(header_at, "dtype " + std::string(descr) + " " + std::string(kNotNumeric));
    const char order = descr[1];
    Dtype type{descr[2], static_cast<std::size_t>(descr[3] - '0')};
    if (order == '>') return in.error_at(header_at, "big-endian dtype " + std::string(descr) + " is not supported");
    const bool known = (type.kind == 'f' && (type.size == 2 || type.size == 4 || type.size == 8)) ||
                       ((type.kind == 'i' || type.kind == 'u') &&
                        (type.size == 1 || type.size == 2 || type.size == 4 || type.size == 8));
    if (!known)
        return in.error_at(header_at, "dtype " + std::string(descr) + " " + std::string(kNotNumeric) +
                                          " relia reads (float16/32/64 and integers are)");
    if (dict_value(header, "fortran_order") != "False")
        return in.error_at(header_at, "Fortran-order arrays are not supported (save with C order)");

    NpyArray array;
    std::string_view shape = dict_value(header, "shape");
    if (shape.size() < 2) return in.error_at(header_at, "header has no shape");
    shape = shape.substr(1, shape.size() - 2);
    std::size_t count = 1;
    while (!shape.empty()) {
        while (!shape.empty() && (shape.front() == ' ' || shape.front() == ',')) shape.remove_prefix(1);
        if (shape.empty()) break;
        std::size_t dim = 0;
        const auto [end, ec] = std::from_chars(shape.data(), shape.data() + shape.size(), dim);
        if (ec != std::errc()) return in.error_at(header_at, "unreadable shape in header: " + header);
        array.shape.push_back(dim);
        // Bounded by the data actually present, so the product cannot overflow.
        if (dim != 0 && count > in.remaining() / dim)
            return in.error_at(header_at, "shape " + std::string(dict_value(header, "shape")) +
                                              " needs more bytes than the array's " + std::to_string(in.remaining()));
        count *= dim;
        shape.remove_prefix(static_cast<std::size_t>(end - shape.data()));
    }
    if (in.remaining() != count * type.size)
        return in.error_at(in.offset(), "data has " + std::to_string(in.remaining()) + " bytes, shape needs " +
                                            std::to_string(count * type.size) +
                                            (in.remaining() < count * type.size ? " (truncated)" : ""));
    array.values.resize(count);
    const std::byte* data = bytes.data() + in.offset();
    for (std::size_t i = 0; i < count; ++i) array.values[i] = load_value(type, data + i * type.size);
    return array;
}

Result<NpzArchive> parse_npz(std::span<const std::byte> bytes, std::string_view name)
{
    const std::string path(name);
    zip_error_t ze;
    zip_error_init(&ze);
    zip_source_t* source = zip_source_buffer_create(bytes.data(), bytes.size(), 0, &ze);
    std::unique_ptr<zip_t, ZipCloser> archive(source ? zip_open_from_source(source, ZIP_RDONLY, &ze) : nullptr);
    if (!archive) {
        if (source) zip_source_free(source);
        Error e{path + ": cannot open as .npz (zip): " + zip_error_strerror(&ze)};
        zip_error_fini(&ze);
        return e;
    }
    zip_error_fini(&ze);
    NpzArchive archive_arrays;
    const zip_int64_t n = zip_get_num_entries(archive.get(), 0);
    for (zip_int64_t i = 0; i < n; ++i) {
        zip_stat_t st;
        if (zip_stat_index(archive.get(), i, 0, &st) != 0) continue;
        std::string member = st.name;
        if (member.size() < 4 || member.compare(member.size() - 4, 4, ".npy") != 0) continue;
        std::unique_ptr<zip_file_t, ZipFileCloser> file(zip_fopen_index(archive.get(), i, 0));
        const std::string where = path + ":" + member;
        if (!file) return Error{where + ": cannot read member: " + zip_strerror(archive.get())};
        // Never allocate what a member merely claims: deflate expands at most
        // about 1032:1, so a larger claim is a corrupt or hostile archive.
        constexpr zip_uint64_t kMaxDeflateRatio = 1032;
        if ((st.valid & ZIP_STAT_COMP_SIZE) && st.comp_size > bytes.size())
            return Error{where + ": member claims " + std::to_string(st.comp_size) +
                         " compressed bytes in an archive of " + std::to_string(bytes.size()) + ": corrupt archive"};
        if ((st.valid & ZIP_STAT_COMP_SIZE) && st.size > kMaxDeflateRatio * st.comp_size + 1024)
            return Error{where + ": member claims " + std::to_string(st.size) + " bytes from " +
                         std::to_string(st.comp_size) + " compressed: corrupt archive"};
        if (st.size > kMaxFileBytes)
            return Error{where + ": member of " + std::to_string(st.size) + " bytes is too large"};
        std::vector<std::byte> member_bytes(st.size);
        if (zip_fread(file.get(), member_bytes.data(), st.size) != static_cast<zip_int64_t>(st.size))
            return Error{where + ": member is truncated or corrupt"};
        auto array = parse_npy(member_bytes, where);
        if (!array) {
            // AMASS also stores strings (gender) as npy; they are not needed here.
            if (array.error().message.find(kNotNumeric) == std::string::npos) return array.error();
            archive_arrays.set_aside.emplace(member.substr(0, member.size() - 4), array.error().message);
            continue;
        }
        archive_arrays.arrays.emplace(member.substr(0, member.size() - 4), std::move(array).value());
    }
    return archive_arrays;
}

Result<NpzArchive> read_npz(const std::filesystem::path& path)
{
    // Read through read_file (regular files only, bounded size), then unzipped from memory.
    Result<std::vector<std::byte>> bytes = read_file(path);
    if (!bytes) return bytes.error();
    return parse_npz(*bytes, path.string());
}

}  // namespace relia::data
