// SPDX-License-Identifier: Apache-2.0
#include "relia/train/augmentation.hpp"

#include "relia/core/random.hpp"
#include "relia/core/rotations.hpp"

#include <cmath>
#include <numbers>

namespace relia::train {
namespace {

double uniform(std::mt19937_64& rng, double low, double high) { return low + (high - low) * uniform01(rng); }

// A direction drawn uniformly on the unit sphere.
Eigen::Vector3f random_direction(std::mt19937_64& rng)
{
    const double z = uniform(rng, -1.0, 1.0), angle = uniform(rng, 0.0, 2.0 * std::numbers::pi);
    const double r = std::sqrt(1.0 - z * z);
    return Eigen::Vector3d(r * std::cos(angle), r * std::sin(angle), z).cast<float>();
}

}  // namespace

Eigen::Quaternionf mirror_rotation(const Eigen::Quaternionf& r) { return {r.w(), r.x(), -r.y(), -r.z()}; }

LocalPose mirror_pose(const LocalPose& pose)
{
    LocalPose mirrored;
    for (int j = 0; j < kJointCount; ++j) mirrored.rotations[j] = mirror_rotation(pose.rotations[kMirrorJoint[j]]);
    mirrored.root_position = {-pose.root_position.x(), pose.root_position.y(), pose.root_position.z()};
    return mirrored;
}

int source_frames_for(int count, double speed)
{
    return count <= 0 ? 0 : static_cast<int>(std::ceil((count - 1) * speed - 1e-9)) + 1;
}

void change_speed(std::span<const LocalPose> frames, double speed, std::span<LocalPose> out)
{
    const auto last = static_cast<double>(frames.size() - 1);
    for (std::size_t k = 0; k < out.size(); ++k) {
        const double time = std::min(static_cast<double>(k) * speed, last);
        const auto before = static_cast<std::size_t>(time);
        const std::size_t after = std::min(before + 1, frames.size() - 1);
        const auto t = static_cast<float>(time - static_cast<double>(before));
        const LocalPose &a = frames[before], &b = frames[after];
        for (int j = 0; j < kJointCount; ++j)
            out[k].rotations[j] = a.rotations[j].slerp(t, b.rotations[j]).normalized();
        out[k].root_position = (1.0f - t) * a.root_position + t * b.root_position;
    }
}

Result<Augmentation> Augmentation::parse(std::string_view list)
{
    Augmentation a;
    if (list == "none" || list.empty()) return a;
    if (list == "all") return Augmentation{true, true, true, true, true};
    while (!list.empty()) {
        const std::size_t comma = list.find(',');
        const std::string_view name = list.substr(0, comma);
        if (name == "mirror")
            a.mirror = true;
        else if (name == "speed")
            a.speed = true;
        else if (name == "height")
            a.height = true;
        else if (name == "placement")
            a.placement = true;
        else if (name == "calibration")
            a.calibration = true;
        else
            return Error{"unknown augmentation \"" + std::string(name) + "\" (none, all, or a list of " +
                         std::string(kNames) + ")"};
        list = comma == std::string_view::npos ? std::string_view() : list.substr(comma + 1);
    }
    return a;
}

std::string Augmentation::to_string() const
{
    std::string s;
    for (const auto& [on, name] : {std::pair{mirror, "mirror"},
                                   {speed, "speed"},
                                   {height, "height"},
                                   {placement, "placement"},
                                   {calibration, "calibration"}})
        if (on) s += (s.empty() ? "" : ",") + std::string(name);
    return s.empty() ? "none" : s;
}

SequenceAugmentation SequenceAugmentation::draw(const Augmentation& a, std::mt19937_64& rng)
{
    // Every draw is made whether or not it is used, so that switching one
    // augmentation off leaves the others' draws (and the batches) unchanged.
    SequenceAugmentation s;
    const bool mirrored = uniform01(rng) < 0.5;
    const double speed = uniform(rng, Augmentation::kMinSpeed, Augmentation::kMaxSpeed);
    const double height = uniform(rng, Augmentation::kMinHeight, Augmentation::kMaxHeight);
    const double yaw = uniform(rng, -std::numbers::pi, std::numbers::pi);
    const Eigen::Vector3d offset(uniform(rng, -Augmentation::kRoomHalfWidth, Augmentation::kRoomHalfWidth), 0.0,
                                 uniform(rng, -Augmentation::kRoomHalfWidth, Augmentation::kRoomHalfWidth));
    std::array<RigidPose, kTrackerRoleCount> calibration{};
    for (RigidPose& c : calibration) {
        const double angle = uniform01(rng) * Augmentation::kCalibrationDegrees * kRadiansPerDegree;
        c.orientation = Eigen::Quaternionf(Eigen::AngleAxisf(static_cast<float>(angle), random_direction(rng)));
        c.position = random_direction(rng) * static_cast<float>(uniform01(rng) * Augmentation::kCalibrationMetres);
    }
    if (a.mirror) s.mirrored = mirrored;
    if (a.speed) s.speed = speed;
    if (a.height) s.scale = static_cast<float>(height / Skeleton::kMeanShapeHeight);
    if (a.placement) {
        s.yaw = static_cast<float>(yaw);
        s.offset = offset.cast<float>();
    }
    if (a.calibration) s.calibration = calibration;
    return s;
}

LocalPose SequenceAugmentation::apply(const LocalPose& pose) const
{
    LocalPose out = mirrored ? mirror_pose(pose) : pose;
    const Eigen::Quaternionf turn(Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitY()));
    out.rotations[joints::kPelvis] = (turn * out.rotations[joints::kPelvis]).normalized();
    out.root_position = turn * (scale * out.root_position) + offset;
    return out;
}

RigidPose SequenceAugmentation::tracker(int role, const RigidPose& joint) const
{
    const RigidPose& c = calibration[role];
    return {joint.position + joint.orientation * c.position, (joint.orientation * c.orientation).normalized()};
}

}  // namespace relia::train
