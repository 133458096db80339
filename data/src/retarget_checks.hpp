// SPDX-License-Identifier: Apache-2.0
// The retargeting report's checks (RetargetReport::checks): measurements a
// correct joint map keeps small and a wrong one cannot, because each
// compares a mapped SMPL frame with geometry taken from the source positions
// alone (the hip and shoulder lines, the spine, the limbs).
#pragma once

#include "relia/data/retarget.hpp"

#include <array>
#include <optional>
#include <vector>

namespace relia::data {

using SourceJoints = std::array<int, kJointCount>;  // the BVH joint of each SMPL joint; -1 unmapped

class RetargetChecks {
public:
    RetargetChecks(const SourceJoints& source, const Skeleton& smpl);

    // One frame: source positions, the SMPL global frames and forward kinematics.
    void add_frame(const std::vector<Eigen::Vector3d>& source_positions,
                   const std::array<Eigen::Quaterniond, kJointCount>& smpl_global, const GlobalPose& smpl_fk);

    // The checks whose joints the map drives, in a fixed order.
    std::vector<RetargetReport::Check> results() const;

private:
    std::optional<Eigen::Vector3d> source(const std::vector<Eigen::Vector3d>& positions, int joint) const;
    void add_sample(int check, double value) { samples_[check].push_back(value); }
    // The hinge of root -> middle -> end where it is bent, in the frames of
    // `root` and `middle`, against SMPL's `expected` axis.
    void add_hinge(const std::vector<Eigen::Vector3d>& positions,
                   const std::array<Eigen::Quaterniond, kJointCount>& global, int root, int middle, int end,
                   const Eigen::Vector3d& expected, int in_upper, int in_lower);

    SourceJoints source_;
    Skeleton smpl_;
    std::optional<Eigen::Matrix3d> rest_hips_, rest_shoulders_;  // SMPL's body frames at rest
    std::vector<std::vector<double>> samples_;                   // per check
};

}  // namespace relia::data
