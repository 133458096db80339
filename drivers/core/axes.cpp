// SPDX-License-Identifier: Apache-2.0
#include "relia/drivers/axes.hpp"

namespace relia::drivers {

RigidPose from_polhemus_axes(const Eigen::Vector3f& position, const Eigen::Quaternionf& orientation)
{
    Eigen::Matrix3f axes;
    axes << 0, -1, 0,  //
        0, 0, -1,      //
        1, 0, 0;
    const Eigen::Quaternionf change(axes);
    RigidPose pose;
    pose.position = axes * position;
    pose.orientation = (change * orientation.normalized() * change.conjugate()).normalized();
    return pose;
}

}  // namespace relia::drivers
