// SPDX-License-Identifier: Apache-2.0
#include "relia/data/retarget.hpp"

#include "relia/core/rotations.hpp"
#include "retarget_checks.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <sstream>

namespace relia::data {

using replay::kModelFrameRate;
using replay::Recording;
using replay::resample;
namespace {

// The two legs, hip to knee to ankle: their length sets the root translation scale.
constexpr int kLegs[2][3] = {{joints::kLeftHip, joints::kLeftKnee, joints::kLeftAnkle},
                             {joints::kRightHip, joints::kRightKnee, joints::kRightAnkle}};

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

double RetargetReport::mean_bone_error_deg() const
{
    double sum = 0.0;
    int measured = 0;
    for (const Bone& b : bones)
        if (b.frames > 0) {
            sum += b.mean_deg;
            ++measured;
        }
    return measured == 0 ? 0.0 : sum / measured;
}

int RetargetReport::failed_checks() const
{
    return static_cast<int>(std::count_if(checks.begin(), checks.end(), [](const Check& c) { return c.failed(); }));
}

bool RetargetReport::suspicious() const
{
    return failed_checks() > 0 || !warnings.empty() ||
           std::any_of(bones.begin(), bones.end(), [](const Bone& b) { return b.flagged(); });
}

namespace {

using Alignment = std::array<Eigen::Quaterniond, kJointCount>;

// SMPL's mean-shape leg, hip to ankle (about 0.77 m): what `units auto` aims for.
double smpl_leg_length(const Skeleton& smpl)
{
    double length = 0.0;
    for (const auto& leg : kLegs)
        for (int k = 0; k < 2; ++k)
            length += 0.5 * (smpl.rest_joints()[leg[k + 1]] - smpl.rest_joints()[leg[k]]).norm();
    return length;
}

Result<SourceJoints> find_source_joints(const BvhMotion& motion, const JointMap& map)
{
    SourceJoints source{};
    for (int j = 0; j < kJointCount; ++j) {
        source[j] = -1;
        if (!map.joints[j]) continue;
        source[j] = motion.find(map.joints[j]->source);
        if (source[j] < 0 || motion.joints[source[j]].end_site)
            return Error{map.name + ":" + std::to_string(map.joints[j]->line) + ": source joint \"" +
                         map.joints[j]->source + "\" (for " + std::string(kJointNames[j]) +
                         ") is not in the BVH hierarchy"};
    }
    return source;
}

// Mean source leg length (hip to ankle, file units) in the zero pose; nullopt
// when a leg is not mapped.
std::optional<double> source_leg_length(const BvhMotion& motion, const SourceJoints& source)
{
    double length = 0.0;
    for (const auto& leg : kLegs)
        for (int k = 0; k < 2; ++k) {
            if (source[leg[k]] < 0 || source[leg[k + 1]] < 0) return std::nullopt;
            const auto bone = zero_pose_bone(motion, source[leg[k]], source[leg[k + 1]]);
            if (!bone) return std::nullopt;
            length += 0.5 * bone->norm();
        }
    return length;
}

// Units as the map says, or the decade (m, cm, mm) that makes the legs
// nearest SMPL's; without legs, centimetres when the skeleton spans more
// than 3 units.
double units_to_metres(const BvhMotion& motion, const JointMap& map, const SourceJoints& source, const Skeleton& smpl)
{
    if (map.metres_per_unit) return *map.metres_per_unit;
    if (const auto leg = source_leg_length(motion, source); leg && *leg > 0.0) {
        double best = 1.0;
        for (double units : {1.0, 0.01, 0.001})
            if (std::abs(std::log(*leg * units / smpl_leg_length(smpl))) <
                std::abs(std::log(*leg * best / smpl_leg_length(smpl))))
                best = units;
        return best;
    }
    double max_offset = 0.0;
    for (const BvhJoint& joint : motion.joints) max_offset = std::max(max_offset, joint.offset.norm());
    return max_offset > 3.0 ? 0.01 : 1.0;
}

// Median over (up to 64) frames of the lowest mapped foot joint's height, metres.
std::optional<double> source_foot_height(const BvhMotion& motion, const SourceJoints& source, double units)
{
    std::vector<double> heights;
    std::vector<Eigen::Quaterniond> rot;
    std::vector<Eigen::Vector3d> pos;
    const int step = std::max(1, motion.frame_count / 64);
    for (int f = 0; f < motion.frame_count; f += step) {
        motion.forward(f, rot, pos);
        double lowest = std::numeric_limits<double>::infinity();
        for (int j : {joints::kLeftAnkle, joints::kRightAnkle, joints::kLeftFoot, joints::kRightFoot})
            if (source[j] >= 0) lowest = std::min(lowest, units * pos[source[j]].y());
        if (std::isfinite(lowest)) heights.push_back(lowest);
    }
    if (heights.empty()) return std::nullopt;
    return median(std::move(heights));
}

// root-offset auto: position channels replace offsets unless that leaves the
// feet far below the floor and adding them puts the feet on it. Both
// conventions are tried on `motion` itself (no copy of its frames).
bool positions_add_to_offset(BvhMotion& motion, const JointMap& map, const SourceJoints& source, double units)
{
    if (map.root_offset != RootOffset::Auto) return map.root_offset == RootOffset::Add;
    constexpr double kFarBelowFloorM = -0.25;
    const bool offsets_matter = std::any_of(motion.joints.begin(), motion.joints.end(), [](const BvhJoint& j) {
        const bool positions =
            std::any_of(j.channels.begin(), j.channels.end(), [](BvhChannel c) { return c <= BvhChannel::Zposition; });
        return positions && j.offset.norm() > 0.0;
    });
    if (!offsets_matter) return false;
    motion.positions_add_to_offset = false;
    const auto replaced = source_foot_height(motion, source, units);
    motion.positions_add_to_offset = true;
    const auto added = source_foot_height(motion, source, units);
    return replaced && added && *replaced < kFarBelowFloorM && std::abs(*added) < std::abs(kFarBelowFloorM);
}

// The map's frame for joint `j`: its axes, turned by `rotate` and then by the
// twist about the SMPL bone.
Eigen::Matrix3d mapped_axes(const JointMapEntry& entry, int j, const Skeleton& smpl)
{
    Eigen::Matrix3d axes = entry.axes * entry.rotate;
    if (entry.twist_deg == 0.0) return axes;
    int child = -1;
    for (int c = 0; c < kJointCount && child < 0; ++c)
        if (kParents[c] == j) child = c;
    const Eigen::Vector3d bone =
        child >= 0 ? smpl.bone_offset(child).cast<double>() : smpl.bone_offset(j).cast<double>();
    return axes * Eigen::AngleAxisd(entry.twist_deg / kDegreesPerRadian, bone.normalized()).toRotationMatrix();
}

// The pelvis is aligned by its hip line (and its up axis) unless the map says
// `exact` or `by-spine`, or a hip is unmapped.
bool pelvis_by_hips(const JointMap& map)
{
    const auto& pelvis = map.joints[joints::kPelvis];
    return map.joints[joints::kLeftHip] && map.joints[joints::kRightHip] && !pelvis->exact && !pelvis->pelvis_by_spine;
}

// Rest alignment A_j (SMPL joint frame in the source joint's frame) of one joint.
Result<Eigen::Quaterniond> joint_alignment(const BvhMotion& motion, const JointMap& map, const SourceJoints& source,
                                           const std::array<int, kJointCount>& mapped_parent, const Skeleton& smpl,
                                           int j, RetargetReport& report)
{
    const JointMapEntry& entry = *map.joints[j];
    const Eigen::Matrix3d axes = mapped_axes(entry, j, smpl);
    // Bones in SMPL rest coordinates (through `axes`) and in source coordinates.
    const auto bones = [&](int c) -> Result<std::pair<Eigen::Vector3d, Eigen::Vector3d>> {
        const auto bone = zero_pose_bone(motion, source[j], source[c]);
        if (!bone)
            return Error{map.name + ":" + std::to_string(map.joints[c]->line) + ": " + map.joints[c]->source + " (" +
                         std::string(kJointNames[c]) + ") does not descend from " + entry.source + " (" +
                         std::string(kJointNames[j]) + ") in the BVH hierarchy"};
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
    if (entry.exact) return Eigen::Quaterniond(axes).normalized();
    Eigen::Matrix3d correction = Eigen::Matrix3d::Identity();
    if (j == joints::kPelvis && pelvis_by_hips(map)) {
        // The hip line exactly, then the map's up as closely as it allows:
        // how far the lumbar bone leans is body shape, not pelvis pose.
        auto left = bones(joints::kLeftHip), right = bones(joints::kRightHip);
        if (!left) return left.error();
        if (!right) return right.error();
        const Eigen::Vector3d up = axes.col(1);
        correction = align_bones(left->first - right->first, left->second - right->second, {up}, {up});
        return Eigen::Quaterniond(correction * axes).normalized();
    }
    // Two side branches (hips, collars): their joining line sets the twist,
    // since where each sits relative to the joint is body shape, not motion.
    if (side_from.size() == 2) {
        side_from = {side_from[0] - side_from[1]};
        side_to = {side_to[0] - side_to[1]};
    }
    if (primary >= 0 && primary_bone.second.norm() > 1e-9)
        correction = align_bones(primary_bone.first, primary_bone.second, side_from, side_to);
    else if (primary >= 0)
        report.warnings.push_back(std::string(kJointNames[j]) + " -> " + std::string(kJointNames[primary]) +
                                  ": the source bone " + entry.source + " -> " + map.joints[primary]->source +
                                  " has no length, so " + std::string(kJointNames[j]) +
                                  " keeps the map's axes uncorrected");
    return Eigen::Quaterniond(correction * axes).normalized();
}

// The bones compared: each link into a mapped joint, except that the two
// side branches of a joint (hips, collars) are compared as the line joining
// them, and the pelvis (aligned by its hips) only by that line.
void add_compared_bones(const JointMap& map, const std::array<int, kJointCount>& mapped_parent, RetargetReport& report)
{
    for (int j = 0; j < kJointCount; ++j) {
        if (!map.joints[j]) continue;
        const bool by_hips = j == joints::kPelvis && pelvis_by_hips(map);
        const int primary = by_hips ? -1 : primary_child(j, mapped_parent, map);
        std::vector<int> sides;
        for (int c = 0; c < kJointCount; ++c) {
            if (mapped_parent[c] != j || !map.joints[c] || (by_hips && c != joints::kLeftHip && c != joints::kRightHip))
                continue;
            if (c == primary)
                report.bones.push_back({j, c});
            else
                sides.push_back(c);
        }
        if (sides.size() == 2)
            report.bones.push_back({sides[1], sides[0]});
        else
            for (int c : sides) report.bones.push_back({j, c});
    }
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

// Adds one frame's bone direction errors to the report's sums.
void score_bones(const GlobalPose& fk, const std::vector<Eigen::Vector3d>& pos, const SourceJoints& source,
                 RetargetReport& report)
{
    for (RetargetReport::Bone& bone : report.bones) {
        const Eigen::Vector3d smpl_bone = (fk.positions[bone.to] - fk.positions[bone.from]).cast<double>();
        const Eigen::Vector3d source_bone = pos[source[bone.to]] - pos[source[bone.from]];
        if (source_bone.norm() < 1e-9) continue;
        const double angle = angle_between(smpl_bone, source_bone) * kDegreesPerRadian;
        bone.mean_deg += angle;
        bone.max_deg = std::max(bone.max_deg, angle);
        ++bone.frames;
    }
}

// What converts but should not be trusted without a look.
void add_warnings(const JointMap& map, const SourceJoints& source, std::optional<double> leg_m, RetargetReport& report)
{
    std::string unmapped;
    for (const auto& leg : kLegs)
        for (int j : leg)
            if (!map.joints[j]) unmapped += (unmapped.empty() ? "" : ", ") + std::string(kJointNames[j]);
    if (!unmapped.empty())
        report.warnings.push_back("legs not mapped (" + unmapped +
                                  "): they keep SMPL's rest pose and the root translation is not scaled");
    constexpr double kShortestLegM = 0.4, kLongestLegM = 1.3;
    if (leg_m && (*leg_m < kShortestLegM || *leg_m > kLongestLegM)) {
        char text[200];
        std::snprintf(text, sizeof text,
                      "the legs measure %.3f m (units x%g), no person's do: set \"units\" in the joint map "
                      "(m, cm, mm, in, asf or metres per unit)",
                      *leg_m, report.units_to_metres);
        report.warnings.push_back(text);
    }
    constexpr double kFeetOffFloorM = 0.15;
    if (source[joints::kLeftFoot] >= 0 && std::abs(report.foot_height_m) > kFeetOffFloorM) {
        char text[200];
        std::snprintf(text, sizeof text,
                      "the feet are %.2f m %s the floor (median): check \"units\" and \"root-offset\" (now %s)",
                      std::abs(report.foot_height_m), report.foot_height_m < 0 ? "below" : "above",
                      report.positions_add_to_offset ? "add" : "replace");
        report.warnings.push_back(text);
    }
}

}  // namespace

Result<Retargeted> retarget(BvhMotion motion, const JointMap& map, double frame_rate)
{
    if (motion.frame_count == 0) return Error{"the BVH file has no frames"};
    const Result<SourceJoints> source = find_source_joints(motion, map);
    if (!source) return source.error();
    const auto mapped_parent = mapped_parents(map);
    const Skeleton smpl;
    Retargeted out;
    RetargetReport& report = out.report;
    report.warnings = motion.warnings;  // the file's own defects first
    const double units = units_to_metres(motion, map, *source, smpl);
    motion.positions_add_to_offset = positions_add_to_offset(motion, map, *source, units);
    report.positions_add_to_offset = motion.positions_add_to_offset;
    report.units_to_metres = units;
    Alignment alignment;
    for (int j = 0; j < kJointCount; ++j) {
        if (!map.joints[j]) continue;
        Result<Eigen::Quaterniond> a = joint_alignment(motion, map, *source, mapped_parent, smpl, j, report);
        if (!a) return a.error();
        alignment[j] = *a;
    }
    const std::optional<double> leg = source_leg_length(motion, *source);
    if (leg && *leg > 0.0) report.leg_scale = smpl_leg_length(smpl) / (units * *leg);
    report.frames = motion.frame_count;
    add_compared_bones(map, mapped_parent, report);

    Recording& rec = out.recording;
    rec.frame_rate = motion.frame_rate();
    rec.frames.resize(motion.frame_count);
    std::vector<double> foot_heights;
    foot_heights.reserve(motion.frame_count);
    RetargetChecks checks(*source, smpl);
    std::vector<Eigen::Quaterniond> rot;
    std::vector<Eigen::Vector3d> pos;
    GlobalPose fk;
    std::array<Eigen::Quaterniond, kJointCount> global;
    const double scale = report.leg_scale * units;
    for (int f = 0; f < motion.frame_count; ++f) {
        motion.forward(f, rot, pos);
        retarget_frame(rot, pos, map, *source, alignment, scale, smpl, global, rec.frames[f]);
        smpl.forward(rec.frames[f], fk);
        score_bones(fk, pos, *source, report);
        checks.add_frame(pos, global, fk);
        foot_heights.push_back(std::min(fk.positions[joints::kLeftFoot].y(), fk.positions[joints::kRightFoot].y()));
    }
    for (RetargetReport::Bone& bone : report.bones)
        if (bone.frames > 0) bone.mean_deg /= bone.frames;
    report.checks = checks.results();
    report.foot_height_m = median(std::move(foot_heights));
    add_warnings(map, *source, leg ? std::optional(units * *leg) : std::nullopt, report);
    if (std::abs(rec.frame_rate - frame_rate) > 1e-9) rec = resample(rec, frame_rate);
    return out;
}

std::string format_report(const RetargetReport& report)
{
    std::ostringstream out;
    char line[240];
    std::snprintf(line, sizeof line,
                  "retargeting over %d frames (units x%g, leg scale %.3f, position channels %s offsets, feet %.3f m "
                  "above floor)\n",
                  report.frames, report.units_to_metres, report.leg_scale,
                  report.positions_add_to_offset ? "added to" : "replace", report.foot_height_m);
    out << line << "  bone direction (degrees)                      mean     max\n";
    for (const auto& b : report.bones) {
        const std::string name = std::string(kJointNames[b.from]) + " -> " + std::string(kJointNames[b.to]);
        if (b.frames == 0)
            std::snprintf(line, sizeof line, "    %-42s   not measured: the source bone has no length\n", name.c_str());
        else
            std::snprintf(line, sizeof line, "    %-42s %6.2f  %6.2f%s\n", name.c_str(), b.mean_deg, b.max_deg,
                          b.flagged() ? "   <- check the joint map" : "");
        out << line;
    }
    std::snprintf(line, sizeof line, "    %-42s %6.2f\n", "all bones", report.mean_bone_error_deg());
    out << line << "  checks a wrong map fails (10th percentile)    degrees limit  frames\n";
    for (const auto& c : report.checks) {
        if (c.frames == 0)
            std::snprintf(line, sizeof line, "    %-42s    n/a %6.0f       0   (no frame to measure)\n", c.what.c_str(),
                          c.limit);
        else
            std::snprintf(line, sizeof line, "    %-42s %6.1f %6.0f %7d%s\n", c.what.c_str(), c.value, c.limit,
                          c.frames, c.failed() ? "   <- check the joint map" : "");
        out << line;
    }
    for (const std::string& w : report.warnings) out << "  warning: " << w << "\n";
    return out.str();
}

}  // namespace relia::data
