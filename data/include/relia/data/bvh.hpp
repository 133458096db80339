// SPDX-License-Identifier: Apache-2.0
// A general BVH (Biovision hierarchy) parser: any hierarchy, any channel set
// and order per joint, End Sites. A node's rotation is the product of its
// rotation channels in the listed order. Readers disagree on position
// channels: most take them as the node's translation in place of its OFFSET,
// some add them to it; `positions_add_to_offset` says which this file means
// (the retargeter decides, from the joint map or from where the feet land).
#pragma once

#include "relia/core/result.hpp"

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace relia::data {

enum class BvhChannel : std::uint8_t { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };

struct BvhJoint {
    std::string name;  // End Sites are named "<parent>/End Site"
    int parent = -1;
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();
    std::vector<BvhChannel> channels;
    int first_channel = 0;  // index of its first channel within a frame's values
    bool end_site = false;
};

struct BvhMotion {
    std::vector<BvhJoint> joints;  // parents before children
    int channel_count = 0;
    int frame_count = 0;
    double frame_time = 0.0;     // seconds
    std::vector<double> values;  // frame_count x channel_count, rotations in degrees
    bool positions_add_to_offset = false;
    // What was read despite a defect (a file that ends before its declared
    // frames: the whole frames there are), for the conversion report.
    std::vector<std::string> warnings;

    int find(std::string_view name) const;  // -1 when absent
    // 1 / frame_time, snapped to a whole number of Hz when within 0.01 % of
    // one: files write 1/30 s as 0.0333333, which is not quite 30 Hz.
    double frame_rate() const;
    const double* frame(int f) const { return values.data() + static_cast<std::size_t>(f) * channel_count; }

    // Global rotations and positions (in file units) of every joint at frame f.
    void forward(int f, std::vector<Eigen::Quaterniond>& rotations, std::vector<Eigen::Vector3d>& positions) const;
};

// `name` appears in error messages, with the line number.
Result<BvhMotion> parse_bvh(std::string_view text, std::string_view name);
Result<BvhMotion> read_bvh(const std::filesystem::path& path);

}  // namespace relia::data
