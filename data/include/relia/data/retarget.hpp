// Retargeting BVH motion onto the SMPL-22 skeleton, driven by a joint map.
//
// Joint map: a text file, one SMPL joint a line, naming the source joint that
// drives it and, optionally, which source axes point along the SMPL joint's
// +x, +y and +z when the body stands with arms hanging (+x left, +y up, +z
// forward for the trunk and legs; arms hanging turns the arm frames by 90
// degrees about z), and a twist in degrees about the joint's bone:
//
//     # smpl-joint   source-joint   [x-axis y-axis z-axis [twist DEGREES]]
//     units cm                      # or m, or auto (the default)
//     pelvis         Hips           -Y X Z
//     left_wrist     Hand_L         X Y Z twist -45
//
// Axes default to X Y Z (the source's zero pose is a T-pose facing +z).
// SMPL joints left out (e.g. spine2 on a two-joint spine) keep the identity
// local rotation. Each joint's constant rest alignment is the axis frame,
// corrected by the smallest rotation that makes its SMPL bones point exactly
// along the source bones (a least-squares fit where a joint has several), so
// bone directions and the head and hand orientations carry over exactly; the
// root translation is scaled by the ratio of SMPL to source leg length.
#pragma once

#include "relia/data/bvh.hpp"
#include "relia/replay/recording.hpp"

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace relia::data {

struct JointMapEntry {
    std::string source;
    Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // columns: source axes along SMPL +x, +y, +z
    double twist_deg = 0.0;
};

struct JointMap {
    enum class Units : std::uint8_t { Auto, Centimetres, Metres };
    Units units = Units::Auto;
    std::array<std::optional<JointMapEntry>, kJointCount> joints;
};

// `name` appears in error messages with the line number.
Result<JointMap> parse_joint_map(std::string_view text, std::string_view name);
// The built-in map for the Bandai Namco Research Motion dataset skeleton.
std::string_view bandai_joint_map_text();

struct RetargetReport {
    struct Bone {
        int from = 0, to = 0;  // SMPL joints
        double mean_deg = 0.0, max_deg = 0.0;
    };
    struct Orientation {
        int joint = 0;
        double mean_deg = 0.0, max_deg = 0.0;
    };
    std::vector<Bone> bones;                // angle between each SMPL bone and its source bone
    std::vector<Orientation> orientations;  // head and hands: SMPL vs aligned source orientation
    double units_to_metres = 1.0;
    double leg_scale = 1.0;
    double foot_height_m = 0.0;  // median over frames of the lowest foot joint's height
    int frames = 0;

    double mean_bone_error_deg() const;
    double max_orientation_error_deg() const;
};

struct Retargeted {
    replay::Recording recording;
    RetargetReport report;
};

// The recording is resampled to `frame_rate`; the report is measured at the
// source rate.
Result<Retargeted> retarget(const BvhMotion& motion, const JointMap& map, double frame_rate = replay::kModelFrameRate);

// A table people read to spot a bad joint map: per bone and per tracker joint.
std::string format_report(const RetargetReport& report);

}  // namespace relia::data
