// SPDX-License-Identifier: Apache-2.0
#include "relia/model/tracker_input.hpp"

namespace relia::model {

bool TrackerInput::usable(int role) const
{
    return valid(role) && poses[role].position.allFinite() && is_unit_quaternion(poses[role].orientation);
}

void InputStage::apply(const std::array<TrackerSample, kTrackerRoleCount>& samples, TrackerInput& input,
                       PlacedTrackers& placed) const
{
    const float scale = calibration_.scale();
    input.valid_mask = 0;
    placed.rejected_mask = 0;
    placed.refusals.fill(Refusal::None);
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        const std::uint8_t bit = role_bit(r);
        const TrackerSample& sample = samples[r];
        if (!sample.valid() || !(calibration_.configured_mask & bit)) continue;
        const RigidPose& offset = calibration_.offsets[r];
        RigidPose joint;
        joint.position = sample.pose.position + sample.pose.orientation * offset.position;
        joint.orientation = sample.pose.orientation * offset.orientation;
        const DistanceLimit& limit = calibration_.limits[r];
        if (const Refusal refusal = check_plausible(joint, limit.max_distance, limit.centre);
            refusal != Refusal::None) {
            placed.rejected_mask |= bit;
            placed.refusals[r] = refusal;
            continue;
        }
        placed.joints[r] = joint;
        input.poses[r] = {joint.position / scale, joint.orientation};
        input.valid_mask |= bit;
    }
}

TrackerInput InputStage::apply(const TrackerFrame& frame, RefusalCounts* refusals) const
{
    TrackerInput input;
    PlacedTrackers placed;
    apply(frame.trackers, input, placed);
    if (refusals)
        for (int r = 0; r < kTrackerRoleCount; ++r) refusals->add(r, placed.refusals[r]);
    return input;
}

}  // namespace relia::model
