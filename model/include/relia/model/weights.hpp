// SPDX-License-Identifier: Apache-2.0
// The weights file (.rlw): a network config and its named float32 tensors.
//
// Layout, version 2 (1 where the file has no contact head), little-endian:
//   0    8   magic "RELIAWTS"
//   8    4   u32 format version (1)
//   12   4   u32 config name length N, then N bytes
//   ..   20  u32 trackers, width, layers, heads, ffn_width
//   ..   4   u32 tensor count, then per tensor: u32 name length, name bytes,
//            u8 dtype (1 = float32), u8 rank, rank x u32 dims,
//            u64 data offset (from the start of the file), u64 byte count
//   ..       tensor data, float32, row-major
//   end  4   u32 CRC-32 (zlib) of every byte before it
// The loader checks the checksum first, then every table entry against the
// file size, then the set of tensors and every shape against
// weight_layout(config), and contact_layout(config), which a file holds
// whole or not at all (version 2; a version-1 reader refuses it by version).
#pragma once

#include "relia/core/result.hpp"
#include "relia/model/network_config.hpp"

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace relia::model {

inline constexpr std::uint32_t kWeightsVersion = 2;       // adds the optional contact head
inline constexpr std::uint32_t kFirstWeightsVersion = 1;  // the body network alone

struct Tensor {
    std::string name;
    std::vector<std::uint32_t> shape;
    std::vector<float> values;
};

struct Weights {
    NetworkConfig config;
    std::vector<Tensor> tensors;  // in weight_layout(config) order, then contact_layout(config)'s if present

    const Tensor* find(std::string_view name) const;
    bool has_contact_head() const;
};

std::vector<std::byte> serialize_weights(const Weights& weights);
Result<Weights> parse_weights(std::span<const std::byte> bytes, std::string_view name);
Result<Weights> read_weights(const std::filesystem::path& path);
Status write_weights(const Weights& weights, const std::filesystem::path& path);

// The shipped default model (model/weights/default.rlw), installed beside the
// binaries or found in the source tree of a build.
std::filesystem::path default_weights_path();
// Its 4-tracker twin (head, hands and pelvis; model/weights/default-pelvis.rlw).
std::filesystem::path default_pelvis_weights_path();

}  // namespace relia::model
