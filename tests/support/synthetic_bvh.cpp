// SPDX-License-Identifier: Apache-2.0
#include "synthetic_bvh.hpp"

#include "relia/data/joint_map.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

namespace relia::testing {
namespace {

std::string axis_name(const Eigen::Vector3d& v)
{
    for (int k = 0; k < 3; ++k) {
        if (v[k] > 0.5) return std::string(1, static_cast<char>('X' + k));
        if (v[k] < -0.5) return "-" + std::string(1, static_cast<char>('X' + k));
    }
    return "?";
}

}  // namespace

SyntheticRig SyntheticRig::from_map(std::string_view map_text)
{
    SyntheticRig rig;
    const auto map = data::parse_joint_map(map_text, "rig map");
    for (int j = 0; j < kJointCount; ++j) {
        rig.axes[j] = Eigen::Matrix3d::Identity();
        rig.rotation_order[j] = "ZXY";
        if (map->joints[j]) {
            rig.names[j] = map->joints[j]->source;
            rig.axes[j] = map->joints[j]->axes * map->joints[j]->rotate;
        }
    }
    rig.units_per_metre = map->metres_per_unit ? 1.0 / *map->metres_per_unit : 100.0;
    return rig;
}

SyntheticRig SyntheticRig::bandai()
{
    SyntheticRig rig = from_map(data::bandai_joint_map_text());
    rig.ground_root = true;
    return rig;
}

SyntheticRig SyntheticRig::random(std::mt19937& rng)
{
    // The 24 rotations among signed axis permutations.
    std::vector<Eigen::Matrix3d> cube;
    const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (const auto& p : perms)
        for (int signs = 0; signs < 8; ++signs) {
            Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
            for (int k = 0; k < 3; ++k) m(p[k], k) = (signs >> k) & 1 ? -1.0 : 1.0;
            if (m.determinant() > 0) cube.push_back(m);
        }
    const char* orders[] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};
    SyntheticRig rig;
    for (int j = 0; j < kJointCount; ++j) {
        rig.names[j] = "src_" + std::string(kJointNames[j]);
        rig.axes[j] = cube[rng() % cube.size()];
        rig.rotation_order[j] = orders[rng() % 6];
    }
    rig.units_per_metre = 1.0;
    return rig;
}

std::string SyntheticRig::joint_map() const
{
    std::ostringstream out;
    out << "# synthetic rig\nunits " << 1.0 / units_per_metre << "\n";
    for (int j = 0; j < kJointCount; ++j) {
        if (names[j].empty()) continue;
        out << kJointNames[j] << " " << names[j];
        for (int k = 0; k < 3; ++k) out << " " << axis_name(axes[j].col(k));
        out << "\n";
    }
    return out.str();
}

std::string SyntheticRig::bvh(const std::vector<LocalPose>& poses, double frame_time) const
{
    const Skeleton smpl;
    const auto source_parent = [&](int j) {
        int p = kParents[j];
        while (p >= 0 && names[p].empty()) p = kParents[p];
        return p;
    };
    // Hierarchy: SMPL order restricted to the rig's joints, written depth first.
    std::ostringstream out;
    out.precision(10);
    out << "HIERARCHY\n";
    std::vector<int> order;  // joints in the order their channels appear
    const auto write_joint = [&](auto&& self, int j, int depth) -> void {
        const std::string indent(depth, '\t');
        const int p = source_parent(j);
        const bool is_root = p < 0 && !ground_root;
        out << indent << (is_root ? "ROOT " : "JOINT ") << names[j] << "\n" << indent << "{\n";
        Eigen::Vector3d offset = Eigen::Vector3d::Zero();
        if (p >= 0)
            offset = units_per_metre * axes[p] *
                     bone_override[j].value_or((smpl.rest_joints()[j] - smpl.rest_joints()[p]).cast<double>());
        else if (root_offset_added)
            offset = units_per_metre * *root_offset_added;
        out << indent << "\tOFFSET " << offset.x() << " " << offset.y() << " " << offset.z() << "\n";
        out << indent << "\tCHANNELS " << (p < 0 ? 6 : 3) << (p < 0 ? " Xposition Yposition Zposition" : "");
        for (char c : rotation_order[j]) out << " " << c << "rotation";
        out << "\n";
        order.push_back(j);
        bool leaf = true;
        for (int c = 0; c < kJointCount; ++c)
            if (!names[c].empty() && source_parent(c) == j) {
                self(self, c, depth + 1);
                leaf = false;
            }
        if (leaf)
            out << indent << "\tEnd Site\n" << indent << "\t{\n" << indent << "\t\tOFFSET 0 5 0\n" << indent << "\t}\n";
        out << indent << "}\n";
    };
    if (ground_root)
        out << "ROOT joint_Root\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
               "Yrotation\n";
    write_joint(write_joint, 0, ground_root ? 1 : 0);
    if (ground_root) out << "}\n";

    out << "MOTION\nFrames: " << poses.size() << "\nFrame Time: " << frame_time << "\n";
    GlobalPose global;
    for (const LocalPose& pose : poses) {
        smpl.forward(pose, global);
        if (ground_root) out << "0 0 0 0 0 0 ";
        for (int j : order) {
            // Source global frame B = G * axes^-1; local = B_parent^-1 * B.
            const Eigen::Matrix3d b = global.rotations[j].cast<double>().toRotationMatrix() * axes[j].transpose();
            Eigen::Matrix3d local = b;
            const int p = source_parent(j);
            if (p >= 0)
                local = axes[p] * global.rotations[p].cast<double>().toRotationMatrix().transpose() * b;
            else {
                const Eigen::Vector3d position =
                    units_per_metre *
                    (pose.root_position.cast<double>() - root_offset_added.value_or(Eigen::Vector3d::Zero()));
                out << position.x() << " " << position.y() << " " << position.z() << " ";
            }
            const std::string& o = rotation_order[j];
            const Eigen::Vector3d e =
                local.eulerAngles(o[0] - 'X', o[1] - 'X', o[2] - 'X') * (180.0 / std::numbers::pi);
            out << e[0] << " " << e[1] << " " << e[2] << " ";
        }
        out << "\n";
    }
    return out.str();
}

std::vector<LocalPose> random_poses(const SyntheticRig& rig, int count, double max_angle, std::mt19937& rng)
{
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<LocalPose> poses;
    for (int f = 0; f < count; ++f) {
        LocalPose pose = LocalPose::rest(Eigen::Vector3f(0.3f * u(rng), 0.95f + 0.05f * u(rng), 0.3f * u(rng)));
        for (int j = 0; j < kJointCount; ++j) {
            if (rig.names[j].empty()) continue;
            const Eigen::Vector3d axis = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
            pose.rotations[j] =
                Eigen::Quaternionf(Eigen::AngleAxisf(static_cast<float>(max_angle * u(rng)), axis.cast<float>()));
        }
        poses.push_back(pose);
    }
    return poses;
}

std::vector<LocalPose> anatomical_poses(const SyntheticRig& rig, int count, std::mt19937& rng)
{
    std::uniform_real_distribution<double> u(-1.0, 1.0), bend(0.0, 100.0 * std::numbers::pi / 180.0);
    const std::pair<int, Eigen::Vector3d> hinges[] = {{joints::kLeftElbow, -Eigen::Vector3d::UnitY()},
                                                      {joints::kRightElbow, Eigen::Vector3d::UnitY()},
                                                      {joints::kLeftKnee, Eigen::Vector3d::UnitX()},
                                                      {joints::kRightKnee, Eigen::Vector3d::UnitX()}};
    std::vector<LocalPose> poses = random_poses(rig, count, 0.2, rng);
    for (LocalPose& pose : poses)
        for (const auto& [joint, axis] : hinges)
            if (!rig.names[joint].empty())
                pose.rotations[joint] =
                    Eigen::Quaternionf(Eigen::AngleAxisf(static_cast<float>(bend(rng)), axis.cast<float>())) *
                    pose.rotations[joint];
    return poses;
}

}  // namespace relia::testing
