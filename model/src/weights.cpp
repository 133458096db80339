// SPDX-License-Identifier: Apache-2.0
#include "relia/model/weights.hpp"

#include "relia/core/bytes.hpp"
#include "relia/core/file_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <zlib.h>

namespace relia::model {
namespace {

constexpr char kMagic[8] = {'R', 'E', 'L', 'I', 'A', 'W', 'T', 'S'};
constexpr std::uint8_t kFloat32 = 1;

std::uint32_t crc32_of(std::span<const std::byte> bytes)
{
    return static_cast<std::uint32_t>(
        ::crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}

std::string shape_text(const std::vector<std::uint32_t>& shape)
{
    std::string s = "[";
    for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
    return s + "]";
}

}  // namespace

const Tensor* Weights::find(std::string_view name) const
{
    for (const Tensor& t : tensors)
        if (t.name == name) return &t;
    return nullptr;
}

std::vector<std::byte> serialize_weights(const Weights& w)
{
    std::vector<std::byte> out;
    append_bytes(out, kMagic, sizeof kMagic);
    // Version 1 where it suffices, so that a build from before the contact head reads the file.
    append(out, w.has_contact_head() ? kWeightsVersion : kFirstWeightsVersion);
    append(out, static_cast<std::uint32_t>(w.config.name.size()));
    append_bytes(out, w.config.name.data(), w.config.name.size());
    for (std::uint32_t v : {w.config.trackers, w.config.width, w.config.layers, w.config.heads, w.config.ffn_width})
        append(out, v);
    append(out, static_cast<std::uint32_t>(w.tensors.size()));
    std::size_t table_size = 0;
    for (const Tensor& t : w.tensors) table_size += 4 + t.name.size() + 2 + 4 * t.shape.size() + 16;
    std::uint64_t offset = out.size() + table_size;
    for (const Tensor& t : w.tensors) {
        append(out, static_cast<std::uint32_t>(t.name.size()));
        append_bytes(out, t.name.data(), t.name.size());
        append(out, kFloat32);
        append(out, static_cast<std::uint8_t>(t.shape.size()));
        for (std::uint32_t d : t.shape) append(out, d);
        const std::uint64_t bytes = t.values.size() * sizeof(float);
        append(out, offset);
        append(out, bytes);
        offset += bytes;
    }
    for (const Tensor& t : w.tensors) append_bytes(out, t.values.data(), t.values.size() * sizeof(float));
    append(out, crc32_of(out));
    return out;
}

Result<Weights> parse_weights(std::span<const std::byte> bytes, std::string_view name)
{
    ByteReader in(bytes, name);
    Error error;
    char magic[8];
    if (!in.read(magic, "magic", error)) return error;
    if (std::memcmp(magic, kMagic, 8) != 0) return in.error_at(0, "not a Relia weights file (wrong magic)");
    std::uint32_t version = 0;
    if (!in.read(version, "version", error)) return error;
    if (version > kWeightsVersion)
        return in.error_at(8, "weights format version " + std::to_string(version) +
                                  " is newer than this build reads (" + std::to_string(kWeightsVersion) +
                                  "); update Relia");
    if (version == 0) return in.error_at(8, "weights format version 0 is invalid");
    if (bytes.size() < in.offset() + 4) return in.error_at(bytes.size(), "truncated: no checksum");
    std::uint32_t stored_crc = 0;
    std::memcpy(&stored_crc, bytes.data() + bytes.size() - 4, 4);
    const std::uint32_t crc = crc32_of(bytes.first(bytes.size() - 4));
    if (crc != stored_crc)
        return in.error_at(bytes.size() - 4,
                           "checksum mismatch: the file is truncated or corrupted (re-export or "
                           "re-download it)");
    const std::span<const std::byte> body = bytes.first(bytes.size() - 4);
    ByteReader table(body, name);
    table.seek(in.offset());

    Weights w;
    std::uint32_t name_length = 0, count = 0;
    if (!table.read(name_length, "config name length", error) ||
        !table.read_string(w.config.name, name_length, "config name", error))
        return error;
    for (std::uint32_t* v :
         {&w.config.trackers, &w.config.width, &w.config.layers, &w.config.heads, &w.config.ffn_width})
        if (!table.read(*v, "config", error)) return error;
    const NetworkConfig& c = w.config;
    if ((c.trackers != 3 && c.trackers != 4) || c.width == 0 || c.width % 4 != 0 || c.layers == 0 || c.heads == 0 ||
        c.token_width() % c.heads != 0 || c.ffn_width == 0 || c.width > 4096 || c.ffn_width > 65536 || c.layers > 64)
        return table.error_at(16 + name_length, "config \"" + c.name + "\" is not a valid network config");
    if (!table.read(count, "tensor count", error)) return error;

    std::map<std::string, TensorSpec> expected;
    for (TensorSpec& spec : weight_layout(c, /*contact_head=*/true)) expected.emplace(spec.name, spec);
    std::map<std::string, Tensor> found;
    for (std::uint32_t i = 0; i < count; ++i) {
        const std::size_t entry_at = table.offset();
        Tensor t;
        std::uint32_t len = 0;
        std::uint8_t dtype = 0, rank = 0;
        std::uint64_t offset = 0, size = 0;
        if (!table.read(len, "tensor name length", error) || !table.read_string(t.name, len, "tensor name", error) ||
            !table.read(dtype, "dtype", error) || !table.read(rank, "rank", error))
            return error;
        t.shape.resize(rank);
        for (auto& d : t.shape)
            if (!table.read(d, "tensor dims", error)) return error;
        if (!table.read(offset, "tensor offset", error) || !table.read(size, "tensor size", error)) return error;
        const auto spec = expected.find(t.name);
        if (spec == expected.end())
            return table.error_at(entry_at, "tensor \"" + t.name + "\" is not part of config \"" + c.name + "\"");
        if (dtype != kFloat32) return table.error_at(entry_at, "tensor \"" + t.name + "\": dtype must be float32");
        if (t.shape != spec->second.shape)
            return table.error_at(entry_at, "tensor \"" + t.name + "\" has shape " + shape_text(t.shape) +
                                                ", config \"" + c.name + "\" needs " + shape_text(spec->second.shape));
        if (size != spec->second.size() * sizeof(float) || offset > body.size() || size > body.size() - offset)
            return table.error_at(entry_at, "tensor \"" + t.name + "\": data at offset " + std::to_string(offset) +
                                                " (" + std::to_string(size) + " bytes) does not fit the file");
        t.values.resize(spec->second.size());
        std::memcpy(t.values.data(), body.data() + offset, size);
        for (std::size_t k = 0; k < t.values.size(); ++k)
            if (!std::isfinite(t.values[k]))
                return table.error_at(offset + 4 * k, "tensor \"" + t.name + "\" holds NaN or Inf");
        const std::string name_copy = t.name;
        if (!found.emplace(t.name, std::move(t)).second)
            return table.error_at(entry_at, "tensor \"" + name_copy + "\" is listed twice");
    }
    for (const TensorSpec& spec : weight_layout(c)) {
        auto it = found.find(spec.name);
        if (it == found.end()) return Error{std::string(name) + ": tensor \"" + spec.name + "\" is missing"};
        w.tensors.push_back(std::move(it->second));
    }
    const std::vector<TensorSpec> contact = contact_layout(c);
    const auto contact_found = std::count_if(contact.begin(), contact.end(),
                                             [&](const TensorSpec& spec) { return found.count(spec.name) > 0; });
    for (const TensorSpec& spec : contact) {
        auto it = found.find(spec.name);
        if (it != found.end()) {
            w.tensors.push_back(std::move(it->second));
        } else if (contact_found > 0) {
            return Error{std::string(name) + ": the contact head is incomplete: tensor \"" + spec.name +
                         "\" is missing"};
        }
    }
    return w;
}

bool Weights::has_contact_head() const { return find(contact_layout(config).front().name) != nullptr; }

Result<Weights> read_weights(const std::filesystem::path& path)
{
    auto bytes = read_file(path);
    if (!bytes) return bytes.error();
    return parse_weights(*bytes, path.string());
}

Status write_weights(const Weights& weights, const std::filesystem::path& path)
{
    return write_file_atomically(path, serialize_weights(weights));
}

namespace {

std::filesystem::path shipped_model(const char* file_name)
{
    return installed_or_source(std::filesystem::path(RELIA_INSTALLED_MODELS) / file_name,
                               std::filesystem::path(RELIA_SOURCE_MODELS) / file_name);
}

}  // namespace

std::filesystem::path default_weights_path() { return shipped_model("default.rlw"); }

std::filesystem::path default_pelvis_weights_path() { return shipped_model("default-pelvis.rlw"); }

}  // namespace relia::model
