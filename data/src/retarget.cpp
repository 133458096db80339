#include "relia/data/retarget.hpp"

#include "relia/core/rotations.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

namespace relia::data {

using replay::kModelFrameRate;
using replay::Recording;
using replay::resample;
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr int kTrackerJoints[] = {joints::kHead, joints::kLeftWrist, joints::kRightWrist};
// The two legs, hip to knee to ankle: their length sets the root translation scale.
constexpr int kLegs[2][3] = {{joints::kLeftHip, joints::kLeftKnee, joints::kLeftAnkle},
                             {joints::kRightHip, joints::kRightKnee, joints::kRightAnkle}};

bool parse_axis(std::string_view token, Eigen::Vector3d& axis)
{
    double sign = 1.0;
    if (token.size() == 2 && (token[0] == '-' || token[0] == '+')) {
        sign = token[0] == '-' ? -1.0 : 1.0;
        token.remove_prefix(1);
    }
    if (token.size() != 1) return false;
    const int index = token[0] == 'X' ? 0 : token[0] == 'Y' ? 1 : token[0] == 'Z' ? 2 : -1;
    if (index < 0) return false;
    axis = sign * Eigen::Vector3d::Unit(index);
    return true;
}

std::vector<std::string_view> split_words(std::string_view line)
{
    std::vector<std::string_view> words;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
        std::size_t j = i;
        while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
        if (j > i) words.push_back(line.substr(i, j - i));
        i = j;
    }
    return words;
}

// The rotation that turns `primary_from` exactly onto `primary_to` and then,
// about that axis, turns `side_from` as close to `side_to` as it can.
Eigen::Matrix3d align_bones(const Eigen::Vector3d& primary_from, const Eigen::Vector3d& primary_to,
                            const std::vector<Eigen::Vector3d>& side_from, const std::vector<Eigen::Vector3d>& side_to)
{
    const Eigen::Quaterniond arc = Eigen::Quaterniond::FromTwoVectors(primary_from, primary_to);
    const Eigen::Vector3d axis = primary_to.normalized();
    double sin_sum = 0.0, cos_sum = 0.0;
    for (std::size_t i = 0; i < side_from.size(); ++i) {
        const Eigen::Vector3d a = arc * side_from[i], b = side_to[i];
        const Eigen::Vector3d pa = a - a.dot(axis) * axis, pb = b - b.dot(axis) * axis;
        sin_sum += axis.dot(pa.cross(pb));
        cos_sum += pa.dot(pb);
    }
    const double twist = side_from.empty() ? 0.0 : std::atan2(sin_sum, cos_sum);
    return (Eigen::AngleAxisd(twist, axis) * arc).toRotationMatrix();
}

// The child of `joint` that leads on toward the head, or its only child; -1
// when it has several and none leads to the head.
int primary_child(int joint, const std::array<int, kJointCount>& mapped_parent, const JointMap& map)
{
    int only = -1, count = 0;
    for (int c = 0; c < kJointCount; ++c) {
        if (mapped_parent[c] != joint || !map.joints[c]) continue;
        ++count;
        only = c;
        for (int k = 15; k >= 0; k = kParents[k])
            if (k == c) return c;
    }
    return count == 1 ? only : -1;
}

double median(std::vector<double> v)
{
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}

// Nearest mapped ancestor of each SMPL joint (-1 if none).
std::array<int, kJointCount> mapped_parents(const JointMap& map)
{
    std::array<int, kJointCount> out{};
    for (int j = 0; j < kJointCount; ++j) {
        int p = kParents[j];
        while (p >= 0 && !map.joints[p]) p = kParents[p];
        out[j] = p;
    }
    return out;
}

// Source-space vector from joint `from` to its descendant `to` in the zero pose,
// expressed in `from`'s frame; nullopt when `to` does not descend from `from`.
std::optional<Eigen::Vector3d> zero_pose_bone(const BvhMotion& motion, int from, int to)
{
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    for (int k = to; k != from; k = motion.joints[k].parent) {
        if (k < 0) return std::nullopt;
        v += motion.joints[k].offset;
    }
    return v;
}

}  // namespace

Result<JointMap> parse_joint_map(std::string_view text, std::string_view name)
{
    JointMap map;
    int line_number = 0;
    while (!text.empty()) {
        ++line_number;
        const auto nl = text.find('\n');
        std::string_view line = text.substr(0, nl);
        text = nl == std::string_view::npos ? std::string_view() : text.substr(nl + 1);
        if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
        const auto words = split_words(line);
        if (words.empty()) continue;
        const auto bad = [&](const std::string& why) {
            return Error{std::string(name) + ":" + std::to_string(line_number) + ": " + why};
        };
        if (words[0] == "units") {
            if (words.size() != 2) return bad("expected \"units cm|m|auto\"");
            if (words[1] == "cm")
                map.units = JointMap::Units::Centimetres;
            else if (words[1] == "m")
                map.units = JointMap::Units::Metres;
            else if (words[1] == "auto")
                map.units = JointMap::Units::Auto;
            else
                return bad("unknown units \"" + std::string(words[1]) + "\" (cm, m or auto)");
            continue;
        }
        const auto joint = joint_index(words[0]);
        if (!joint)
            return bad("\"" + std::string(words[0]) + "\" is not an SMPL-22 joint name (e.g. pelvis, left_wrist)");
        if (map.joints[*joint]) return bad("SMPL joint " + std::string(words[0]) + " is mapped twice");
        if (words.size() != 2 && words.size() != 5 && words.size() != 7)
            return bad("expected \"SMPL-JOINT SOURCE-JOINT [X-AXIS Y-AXIS Z-AXIS [twist DEGREES]]\"");
        JointMapEntry entry{std::string(words[1]), Eigen::Matrix3d::Identity(), 0.0};
        if (words.size() >= 5) {
            for (int k = 0; k < 3; ++k) {
                Eigen::Vector3d axis;
                if (!parse_axis(words[2 + k], axis))
                    return bad("axis \"" + std::string(words[2 + k]) + "\" is not one of X Y Z -X -Y -Z");
                entry.axes.col(k) = axis;
            }
            if (std::abs(entry.axes.determinant() - 1.0) > 1e-9)
                return bad("axes " + std::string(words[2]) + " " + std::string(words[3]) + " " + std::string(words[4]) +
                           " do not form a rotation (repeated axis or a mirror)");
        }
        if (words.size() == 7) {
            const auto [end, ec] = std::from_chars(words[6].data(), words[6].data() + words[6].size(), entry.twist_deg);
            if (words[5] != "twist" || ec != std::errc() || end != words[6].data() + words[6].size() ||
                !std::isfinite(entry.twist_deg))
                return bad("expected \"twist DEGREES\" after the axes");
        }
        map.joints[*joint] = std::move(entry);
    }
    if (!map.joints[0]) return Error{std::string(name) + ": the joint map must map pelvis (the root)"};
    return map;
}

std::string_view bandai_joint_map_text()
{
    // Axes from ../shared/data/README.md ("Bandai joint axes, measured"). The
    // hands take the forearm's axes: on frame 0 of
    // dataset-2_raise-up-both-hands_normal_010.bvh (standing, arms hanging) a
    // hand is within 9 degrees of its forearm, palm toward the thigh, and the
    // elbows of the punch, bow and raise-up files hinge about SMPL's -y/+y axes
    // as they must, so the arm chain's twist carries over as it is.
    return R"(# Bandai Namco Research Motion dataset -> SMPL-22 (built into relia)
units cm
pelvis          Hips        -Y  X  Z
spine1          Spine        Z  X  Y
spine3          Chest        Z  X  Y
neck            Neck         Z  X  Y
head            Head         Z  X  Y
left_collar     Shoulder_L   X  Y  Z
left_shoulder   UpperArm_L   X  Y  Z
left_elbow      LowerArm_L   X  Y  Z
left_wrist      Hand_L       X  Y  Z
right_collar    Shoulder_R   X -Y -Z
right_shoulder  UpperArm_R   X -Y -Z
right_elbow     LowerArm_R   X -Y -Z
right_wrist     Hand_R       X -Y -Z
left_hip        UpperLeg_L   Y -X  Z
left_knee       LowerLeg_L   Y -X  Z
left_ankle      Foot_L       Y  Z  X
left_foot       Toes_L       Y  Z  X
right_hip       UpperLeg_R   Y  X -Z
right_knee      LowerLeg_R   Y  X -Z
right_ankle     Foot_R       Y -Z -X
right_foot      Toes_R       Y -Z -X
)";
}

double RetargetReport::mean_bone_error_deg() const
{
    double sum = 0.0;
    for (const Bone& b : bones) sum += b.mean_deg;
    return bones.empty() ? 0.0 : sum / bones.size();
}

double RetargetReport::max_orientation_error_deg() const
{
    double worst = 0.0;
    for (const Orientation& o : orientations) worst = std::max(worst, o.max_deg);
    return worst;
}

namespace {

using SourceJoints = std::array<int, kJointCount>;  // the BVH joint of each SMPL joint; -1 unmapped
using Alignment = std::array<Eigen::Quaterniond, kJointCount>;

Result<SourceJoints> find_source_joints(const BvhMotion& motion, const JointMap& map)
{
    SourceJoints source{};
    for (int j = 0; j < kJointCount; ++j) {
        source[j] = -1;
        if (!map.joints[j]) continue;
        source[j] = motion.find(map.joints[j]->source);
        if (source[j] < 0 || motion.joints[source[j]].end_site)
            return Error{"joint map: source joint \"" + map.joints[j]->source + "\" (for " +
                         std::string(kJointNames[j]) + ") is not in the BVH hierarchy"};
    }
    return source;
}

// Units: explicit, or centimetres when the skeleton is taller than 3 units.
double units_to_metres(const BvhMotion& motion, const JointMap& map)
{
    if (map.units != JointMap::Units::Auto) return map.units == JointMap::Units::Centimetres ? 0.01 : 1.0;
    double max_offset = 0.0;
    for (const BvhJoint& joint : motion.joints) max_offset = std::max(max_offset, joint.offset.norm());
    return max_offset > 3.0 ? 0.01 : 1.0;
}

// The map's axes for joint `j`, turned by its twist about the SMPL bone.
Eigen::Matrix3d mapped_axes(const JointMapEntry& entry, int j, const Skeleton& smpl)
{
    if (entry.twist_deg == 0.0) return entry.axes;
    int child = -1;
    for (int c = 0; c < kJointCount && child < 0; ++c)
        if (kParents[c] == j) child = c;
    const Eigen::Vector3d bone =
        child >= 0 ? smpl.bone_offset(child).cast<double>() : smpl.bone_offset(j).cast<double>();
    return entry.axes * Eigen::AngleAxisd(entry.twist_deg / kRadToDeg, bone.normalized()).toRotationMatrix();
}

// Rest alignment A_j (SMPL joint frame in the source joint's frame) of one joint.
Result<Eigen::Quaterniond> joint_alignment(const BvhMotion& motion, const JointMap& map, const SourceJoints& source,
                                           const std::array<int, kJointCount>& mapped_parent, const Skeleton& smpl,
                                           int j)
{
    const JointMapEntry& entry = *map.joints[j];
    const Eigen::Matrix3d axes = mapped_axes(entry, j, smpl);
    // Bones in SMPL rest coordinates (through `axes`) and in source coordinates.
    const auto bones = [&](int c) -> Result<std::pair<Eigen::Vector3d, Eigen::Vector3d>> {
        const auto bone = zero_pose_bone(motion, source[j], source[c]);
        if (!bone)
            return Error{"joint map: " + map.joints[c]->source + " (" + std::string(kJointNames[c]) +
                         ") does not descend from " + entry.source + " (" + std::string(kJointNames[j]) +
                         ") in the BVH hierarchy"};
        return std::pair{Eigen::Vector3d(axes * (smpl.rest_joints()[c] - smpl.rest_joints()[j]).cast<double>()), *bone};
    };
    const int primary = primary_child(j, mapped_parent, map);
    std::vector<Eigen::Vector3d> side_from, side_to;
    std::pair<Eigen::Vector3d, Eigen::Vector3d> primary_bone;
    for (int c = 0; c < kJointCount; ++c) {
        if (mapped_parent[c] != j || !map.joints[c]) continue;
        auto bone = bones(c);
        if (!bone) return bone.error();
        if (c == primary) {
            primary_bone = *bone;
        } else {
            side_from.push_back(bone->first);
            side_to.push_back(bone->second);
        }
    }
    // Two side branches (hips, collars): their joining line sets the twist,
    // since where each sits relative to the joint is body shape, not motion.
    if (side_from.size() == 2) {
        side_from = {side_from[0] - side_from[1]};
        side_to = {side_to[0] - side_to[1]};
    }
    Eigen::Matrix3d correction = Eigen::Matrix3d::Identity();
    if (primary >= 0 && primary_bone.second.norm() > 1e-9)
        correction = align_bones(primary_bone.first, primary_bone.second, side_from, side_to);
    return Eigen::Quaterniond(correction * axes).normalized();
}

// Root translation scale: SMPL leg length over source leg length (1 when a leg is unmapped).
double leg_scale(const SourceJoints& source, const std::vector<Eigen::Vector3d>& rest_positions, double units,
                 const Skeleton& smpl)
{
    double smpl_length = 0.0, source_length = 0.0;
    for (const auto& leg : kLegs)
        for (int k = 0; k < 2; ++k) {
            smpl_length += (smpl.rest_joints()[leg[k + 1]] - smpl.rest_joints()[leg[k]]).norm();
            if (source[leg[k]] < 0 || source[leg[k + 1]] < 0) return 1.0;
            source_length += units * (rest_positions[source[leg[k + 1]]] - rest_positions[source[leg[k]]]).norm();
        }
    return source_length > 0.0 ? smpl_length / source_length : 1.0;
}

// The bones compared: each link into a mapped joint, except that the two
// side branches of a joint (hips, collars) are compared as the line joining them.
void add_compared_bones(const JointMap& map, const std::array<int, kJointCount>& mapped_parent, RetargetReport& report)
{
    for (int j = 0; j < kJointCount; ++j) {
        if (!map.joints[j]) continue;
        const int primary = primary_child(j, mapped_parent, map);
        std::vector<int> sides;
        for (int c = 0; c < kJointCount; ++c) {
            if (mapped_parent[c] != j || !map.joints[c]) continue;
            if (c == primary)
                report.bones.push_back({j, c, 0.0, 0.0});
            else
                sides.push_back(c);
        }
        if (sides.size() == 2)
            report.bones.push_back({sides[1], sides[0], 0.0, 0.0});
        else
            for (int c : sides) report.bones.push_back({j, c, 0.0, 0.0});
    }
    for (int j : kTrackerJoints)
        if (map.joints[j]) report.orientations.push_back({j, 0.0, 0.0});
}

// One BVH frame as an SMPL pose: mapped joints take the source's global
// rotation times their alignment, unmapped ones follow their parent.
void retarget_frame(const std::vector<Eigen::Quaterniond>& rot, const std::vector<Eigen::Vector3d>& pos,
                    const JointMap& map, const SourceJoints& source, const Alignment& alignment, double scale,
                    const Skeleton& smpl, std::array<Eigen::Quaterniond, kJointCount>& global, LocalPose& pose)
{
    for (int j = 0; j < kJointCount; ++j) {
        const int p = kParents[j];
        global[j] = map.joints[j] ? (rot[source[j]] * alignment[j]).normalized() : global[p];
        pose.rotations[j] = (p < 0 ? global[j] : global[p].conjugate() * global[j]).cast<float>().normalized();
    }
    // The root follows the hip joints (their midpoint) where both are
    // mapped: how far above them the pelvis joint sits is body shape.
    const int left = source[joints::kLeftHip], right = source[joints::kRightHip];
    Eigen::Vector3d anchor = pos[source[joints::kPelvis]];
    Eigen::Vector3d anchor_offset = Eigen::Vector3d::Zero();
    if (left >= 0 && right >= 0) {
        anchor = 0.5 * (pos[left] + pos[right]);
        anchor_offset =
            global[joints::kPelvis] *
            (0.5 * (smpl.rest_joints()[joints::kLeftHip] + smpl.rest_joints()[joints::kRightHip])).cast<double>();
    }
    pose.root_position = (scale * anchor - anchor_offset).cast<float>();
}

// Adds one frame's bone and orientation errors to the report's sums.
void score_frame(const GlobalPose& fk, const std::vector<Eigen::Vector3d>& pos, const SourceJoints& source,
                 const std::array<Eigen::Quaterniond, kJointCount>& global, RetargetReport& report)
{
    for (RetargetReport::Bone& bone : report.bones) {
        const Eigen::Vector3d smpl_bone = (fk.positions[bone.to] - fk.positions[bone.from]).cast<double>();
        const Eigen::Vector3d source_bone = pos[source[bone.to]] - pos[source[bone.from]];
        if (source_bone.norm() < 1e-9) continue;
        const double angle = angle_between(smpl_bone, source_bone) * kRadToDeg;
        bone.mean_deg += angle;
        bone.max_deg = std::max(bone.max_deg, angle);
    }
    for (RetargetReport::Orientation& o : report.orientations) {
        const double angle = rotation_angle_between(fk.rotations[o.joint].cast<double>(), global[o.joint]) * kRadToDeg;
        o.mean_deg += angle;
        o.max_deg = std::max(o.max_deg, angle);
    }
}

}  // namespace

Result<Retargeted> retarget(const BvhMotion& motion, const JointMap& map, double frame_rate)
{
    if (motion.frame_count == 0) return Error{"the BVH file has no frames"};
    const Result<SourceJoints> source = find_source_joints(motion, map);
    if (!source) return source.error();
    const auto mapped_parent = mapped_parents(map);
    std::vector<Eigen::Quaterniond> rot;
    std::vector<Eigen::Vector3d> pos;
    motion.forward(0, rot, pos);
    const double units = units_to_metres(motion, map);
    const Skeleton smpl;
    Alignment alignment;
    for (int j = 0; j < kJointCount; ++j) {
        if (!map.joints[j]) continue;
        Result<Eigen::Quaterniond> a = joint_alignment(motion, map, *source, mapped_parent, smpl, j);
        if (!a) return a.error();
        alignment[j] = *a;
    }

    Retargeted out;
    Recording& rec = out.recording;
    rec.frame_rate = motion.frame_rate();
    rec.frames.resize(motion.frame_count);
    RetargetReport& report = out.report;
    report.units_to_metres = units;
    report.leg_scale = leg_scale(*source, pos, units, smpl);
    report.frames = motion.frame_count;
    add_compared_bones(map, mapped_parent, report);

    std::vector<double> foot_heights;
    foot_heights.reserve(motion.frame_count);
    GlobalPose fk;
    std::array<Eigen::Quaterniond, kJointCount> global;
    for (int f = 0; f < motion.frame_count; ++f) {
        motion.forward(f, rot, pos);
        retarget_frame(rot, pos, map, *source, alignment, report.leg_scale * units, smpl, global, rec.frames[f]);
        smpl.forward(rec.frames[f], fk);
        score_frame(fk, pos, *source, global, report);
        foot_heights.push_back(std::min(fk.positions[joints::kLeftFoot].y(), fk.positions[joints::kRightFoot].y()));
    }
    for (RetargetReport::Bone& bone : report.bones) bone.mean_deg /= motion.frame_count;
    for (RetargetReport::Orientation& o : report.orientations) o.mean_deg /= motion.frame_count;
    report.foot_height_m = median(std::move(foot_heights));
    if (std::abs(rec.frame_rate - frame_rate) > 1e-9) rec = resample(rec, frame_rate);
    return out;
}

std::string format_report(const RetargetReport& report)
{
    std::ostringstream out;
    char line[160];
    std::snprintf(line, sizeof line,
                  "retargeting error over %d frames (units x%g, leg scale %.3f, feet %.3f m above floor)\n",
                  report.frames, report.units_to_metres, report.leg_scale, report.foot_height_m);
    out << line << "  bone direction (degrees)            mean     max\n";
    for (const auto& b : report.bones) {
        const std::string name = std::string(kJointNames[b.from]) + " -> " + std::string(kJointNames[b.to]);
        std::snprintf(line, sizeof line, "    %-32s %6.2f  %6.2f%s\n", name.c_str(), b.mean_deg, b.max_deg,
                      b.mean_deg > 10.0 ? "   <- check the joint map" : "");
        out << line;
    }
    std::snprintf(line, sizeof line, "    %-32s %6.2f\n", "all bones", report.mean_bone_error_deg());
    out << line << "  tracker orientation (degrees)\n";
    for (const auto& o : report.orientations) {
        std::snprintf(line, sizeof line, "    %-32s %6.2f  %6.2f\n", std::string(kJointNames[o.joint]).c_str(),
                      o.mean_deg, o.max_deg);
        out << line;
    }
    return out.str();
}

}  // namespace relia::data
