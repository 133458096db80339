// SPDX-License-Identifier: Apache-2.0
#include "relia/data/bvh_describe.hpp"

#include "relia/core/rotations.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <sstream>

namespace relia::data {
namespace {

// Past this, a joint's axes are worth a `rotate` in the suggested map line.
constexpr double kOffAxisDeg = 10.0;

constexpr std::array<const char*, 6> kDirections = {"left", "right", "up", "down", "forward", "back"};

// The body direction nearest `v` (body coordinates: +x left, +y up, +z
// forward) and how far off it is, e.g. "down 4".
std::string nearest_direction(const Eigen::Vector3d& v)
{
    if (v.norm() < 1e-9) return "(no length)";
    const Eigen::Vector3d u = v.normalized();
    int best = 0;
    for (int k = 1; k < 6; ++k) {
        const double along = (k % 2 ? -1.0 : 1.0) * u[k / 2];
        if (along > (best % 2 ? -1.0 : 1.0) * u[best / 2]) best = k;
    }
    const double along = (best % 2 ? -1.0 : 1.0) * u[best / 2];
    char text[40];
    std::snprintf(text, sizeof text, "%s %.0f", kDirections[best],
                  std::acos(std::clamp(along, -1.0, 1.0)) * kDegreesPerRadian);
    return text;
}

// The left-right pairs by name (Left/Right, _L/_R, L/R prefixes): their
// summed left-minus-right difference, across the file's +Y, is the body's left.
std::optional<Eigen::Vector3d> left_from_names(const BvhMotion& motion, const std::vector<Eigen::Vector3d>& positions)
{
    static constexpr std::pair<std::string_view, std::string_view> kSides[] = {
        {"Left", "Right"}, {"left", "right"}, {"_L", "_R"}, {"_l", "_r"}, {"L_", "R_"}, {".L", ".R"}};
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < motion.joints.size(); ++i) {
        const std::string& name = motion.joints[i].name;
        for (const auto& [l, r] : kSides) {
            const auto at = name.find(l);
            if (at == std::string::npos) continue;
            std::string mirrored = name;
            mirrored.replace(at, l.size(), r);
            if (const int other = motion.find(mirrored); other >= 0) sum += positions[i] - positions[other];
            break;
        }
        // CMU's LHipJoint / RHipJoint: a single capital L or R before a capital.
        if (name.size() > 2 && name[0] == 'L' && std::isupper(static_cast<unsigned char>(name[1])))
            if (const int other = motion.find("R" + name.substr(1)); other >= 0) sum += positions[i] - positions[other];
    }
    sum.y() = 0.0;
    if (sum.norm() < 1e-9) return std::nullopt;
    return sum.normalized();
}

// The SMPL joint's frame in body coordinates when standing with arms
// hanging: the arm frames are turned 90 degrees about z (the T-pose arms hang).
Eigen::Matrix3d smpl_standing_frame(int joint)
{
    using namespace joints;
    const bool left_arm = joint == kLeftShoulder || joint == kLeftElbow || joint == kLeftWrist;
    const bool right_arm = joint == kRightShoulder || joint == kRightElbow || joint == kRightWrist;
    if (!left_arm && !right_arm) return Eigen::Matrix3d::Identity();
    return Eigen::AngleAxisd((left_arm ? -0.5 : 0.5) * std::numbers::pi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// A map line's axes and rotate for a joint whose local axes, in body
// coordinates, are the columns of `local`.
std::string suggested_line(int joint, const std::string& source, const Eigen::Matrix3d& local)
{
    // axes * rotate = A, with A(k, i) = local axis k . SMPL axis i.
    const Eigen::Matrix3d a = local.transpose() * smpl_standing_frame(joint);
    Eigen::Matrix3d axes = Eigen::Matrix3d::Zero();
    std::string text = std::string(kJointNames[joint]) + " " + source;
    std::array<bool, 3> used{};
    for (int i = 0; i < 3; ++i) {
        int best = -1;
        for (int k = 0; k < 3; ++k)
            if (!used[k] && (best < 0 || std::abs(a(k, i)) > std::abs(a(best, i)))) best = k;
        used[best] = true;
        axes(best, i) = a(best, i) < 0 ? -1.0 : 1.0;
        text += std::string(" ") + (a(best, i) < 0 ? "-" : "") + static_cast<char>('X' + best);
    }
    if (axes.determinant() < 0) return text + "   (axes mirrored: check this joint by hand)";
    const Eigen::Matrix3d rotate = axes.transpose() * a;
    const double off =
        rotation_angle_between(Eigen::Quaterniond(rotate), Eigen::Quaterniond::Identity()) * kDegreesPerRadian;
    if (off > kOffAxisDeg) {
        // rotate = Rz(c) * Ry(b) * Rx(a) (degrees about x, then y, then z),
        // with b in [-90, 90] so that a small rotation reads as small angles.
        const double b = std::asin(std::clamp(-rotate(2, 0), -1.0, 1.0));
        const double a = std::atan2(rotate(2, 1), rotate(2, 2));
        const double c = std::atan2(rotate(1, 0), rotate(0, 0));
        char extra[80];
        std::snprintf(extra, sizeof extra, " rotate %.0f %.0f %.0f", a * kDegreesPerRadian, b * kDegreesPerRadian,
                      c * kDegreesPerRadian);
        text += extra;
    }
    char tail[60];
    std::snprintf(tail, sizeof tail, "   (axes %.0f degrees off the nearest axes)", off);
    return text + tail;
}

}  // namespace

Result<std::string> describe_bvh(const BvhMotion& motion, int frame, const JointMap* map)
{
    if (frame < 0 || frame >= motion.frame_count)
        return Error{"--frame " + std::to_string(frame) + " is not a frame of the file (0 to " +
                     std::to_string(motion.frame_count - 1) + ")"};
    std::vector<Eigen::Quaterniond> rotations;
    std::vector<Eigen::Vector3d> positions;
    motion.forward(frame, rotations, positions);

    std::optional<Eigen::Vector3d> left;
    std::string left_from = "left-right joint names";
    if (map && map->joints[joints::kLeftHip] && map->joints[joints::kRightHip]) {
        const int l = motion.find(map->joints[joints::kLeftHip]->source);
        const int r = motion.find(map->joints[joints::kRightHip]->source);
        if (l >= 0 && r >= 0) {
            Eigen::Vector3d d = positions[l] - positions[r];
            d.y() = 0.0;
            if (d.norm() > 1e-9) left = d.normalized();
            left_from = "the mapped hips";
        }
    }
    if (!left) left = left_from_names(motion, positions);
    std::ostringstream out;
    Eigen::Matrix3d to_body = Eigen::Matrix3d::Identity();  // world -> body coordinates
    if (left) {
        const Eigen::Vector3d up = Eigen::Vector3d::UnitY();
        to_body.row(0) = left->transpose();
        to_body.row(1) = up.transpose();
        to_body.row(2) = left->cross(up).transpose();
        out << "frame " << frame << ": body left from " << left_from
            << ", up the file's +Y, forward = left x up. Each joint: where its local X, Y, Z axes and its bone point,\n"
               "with degrees off that direction. Take a frame where the actor stands, arms hanging, palms to the "
               "thighs.\n";
    } else {
        out << "frame " << frame << ": no left-right joint pair found, so directions are the file's axes "
            << "(left = +X, up = +Y, forward = +Z); pass --joint-map with the hips mapped for body directions.\n";
    }
    std::vector<int> depth(motion.joints.size(), 0);
    for (std::size_t i = 0; i < motion.joints.size(); ++i) {
        const BvhJoint& joint = motion.joints[i];
        if (joint.end_site) continue;
        if (joint.parent >= 0) depth[i] = depth[joint.parent] + 1;
        const Eigen::Matrix3d local = to_body * rotations[i].toRotationMatrix();
        // The bone: toward the first child, or the End Site.
        Eigen::Vector3d bone = Eigen::Vector3d::Zero();
        for (std::size_t c = i + 1; c < motion.joints.size(); ++c)
            if (motion.joints[c].parent == static_cast<int>(i)) {
                bone = to_body * (positions[c] - positions[i]);
                break;
            }
        char line[320];
        std::snprintf(line, sizeof line, "%*s%-24s X: %-11s Y: %-11s Z: %-11s bone: %s\n", 2 * depth[i], "",
                      joint.name.c_str(), nearest_direction(local.col(0)).c_str(),
                      nearest_direction(local.col(1)).c_str(), nearest_direction(local.col(2)).c_str(),
                      nearest_direction(bone).c_str());
        out << line;
    }
    if (map && left) {
        out << "\nmap lines these axes suggest (review each; twist and rotate are relative to SMPL's frame):\n";
        for (int j = 0; j < kJointCount; ++j) {
            if (!map->joints[j]) continue;
            const int i = motion.find(map->joints[j]->source);
            if (i < 0) {
                out << "  " << kJointNames[j] << ": " << map->joints[j]->source << " is not in the file\n";
                continue;
            }
            out << "  " << suggested_line(j, map->joints[j]->source, to_body * rotations[i].toRotationMatrix()) << "\n";
        }
    }
    return out.str();
}

}  // namespace relia::data
