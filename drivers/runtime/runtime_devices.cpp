// SPDX-License-Identifier: Apache-2.0
#include "relia/drivers/runtime_devices.hpp"

#include "slimevr_bridge.pb.h"

#include <algorithm>

namespace relia::drivers {
namespace {

// The driver's tracker_role values (feeder.c) for the devices Relia uses.
constexpr int kHmd = 19, kLeftController = 13, kRightController = 14;
// SlimeVR's bridge TrackerStatus values: only OK is tracked (0 DISCONNECTED,
// 2 BUSY, 3 ERROR, 4 OCCLUDED are not).
constexpr int kStatusOk = 1;
// The runtime's messages are small; a larger one is not the driver's.
constexpr std::uint32_t kMaxMessageBytes = 64 * 1024;

// OpenXR's view space looks along its -Z with +X to the right (OpenXR 1.0,
// section 7.1, XR_REFERENCE_SPACE_TYPE_VIEW); SMPL's head joint faces its +Z
// with +X to the subject's left (docs/conventions.md): the same axes turned
// half a turn about +Y. Without it the body came back turned about 137 degrees.
const Eigen::Quaternionf kViewToHeadJoint(0.0f, 0.0f, 1.0f, 0.0f);  // w, x, y, z: 180 degrees about +Y

// The grip space's axes in SMPL's wrist frame (+X along the left arm to the
// fingers, +Y out of the back of the hand in the T-pose, +Z forward), from
// the spec's definitions with the hand closed round the handle: -Z from the
// little finger to the thumb is the wrist's +Z; +X is out of the left palm
// (the wrist's -Y) and into the right one (its +Y). A hand hanging at the side,
// palm in, thumb forward, then holds its controller at the identity when the
// user faces -Z, as the spec draws it.
const Eigen::Matrix3f kGripAxesInLeftWrist = (Eigen::Matrix3f() << 0, -1, 0, -1, 0, 0, 0, 0, -1).finished();
const Eigen::Matrix3f kGripAxesInRightWrist = (Eigen::Matrix3f() << 0, 1, 0, 1, 0, 0, 0, 0, -1).finished();
// grip = wrist x (the grip axes in the wrist), so wrist = grip x their inverse.
const Eigen::Quaternionf kWristInLeftGrip(Eigen::Matrix3f(kGripAxesInLeftWrist.transpose()));
const Eigen::Quaternionf kWristInRightGrip(Eigen::Matrix3f(kGripAxesInRightWrist.transpose()));
// The grip's origin (the middle of the handle in the closed hand) in the
// wrist's frame, for SMPL's mean hand (about 10 cm from the wrist joint to
// the knuckles): 8 cm along the hand and 2.5 cm to the palm's side.
constexpr float kGripAlongHand = 0.08f, kGripToPalmSide = 0.025f;

std::optional<TrackerRole> role_of(int tracker_role)
{
    switch (tracker_role) {
        case kHmd: return TrackerRole::Head;
        case kLeftController: return TrackerRole::LeftHand;
        case kRightController: return TrackerRole::RightHand;
        default: return std::nullopt;
    }
}

}  // namespace

RigidPose openxr_pose_to_joint(TrackerRole device, const RigidPose& pose)
{
    RigidPose joint;
    if (device == TrackerRole::Head) {
        joint.orientation = pose.orientation * kViewToHeadJoint;
        joint.position = pose.position - joint.orientation * kEyesInHeadJoint;
        return joint;
    }
    const bool left = device == TrackerRole::LeftHand;
    joint.orientation = pose.orientation * (left ? kWristInLeftGrip : kWristInRightGrip);
    const Eigen::Vector3f grip_in_wrist(left ? kGripAlongHand : -kGripAlongHand, -kGripToPalmSide, 0.0f);
    joint.position = pose.position - joint.orientation * grip_in_wrist;
    return joint;
}

RuntimeDevices::Feed::~Feed()
{
    for (int role : role_of_id_)
        if (role != 0) devices_.set(static_cast<TrackerRole>(role - 1), std::nullopt);
    if (heard_message_) devices_.feed_count(-1);
}

bool RuntimeDevices::Feed::consume(std::span<const std::uint8_t> bytes, std::string& error)
{
    pending_.insert(pending_.end(), bytes.begin(), bytes.end());
    std::size_t at = 0;
    while (pending_.size() - at >= 4) {
        const std::uint32_t length =
            pending_[at] | pending_[at + 1] << 8 | pending_[at + 2] << 16 | std::uint32_t(pending_[at + 3]) << 24;
        if (length < 4 || length > kMaxMessageBytes) {
            error = "a message length of " + std::to_string(length) + " on SlimeVRInput";
            return false;
        }
        if (pending_.size() - at < length) break;
        relia::slimevr_bridge::ProtobufMessage message;
        if (!message.ParseFromArray(pending_.data() + at + 4, static_cast<int>(length - 4))) {
            error = std::to_string(length) + " bytes on SlimeVRInput that are not a SlimeVR bridge message";
            return false;
        }
        at += length;
        if (!heard_message_) devices_.feed_count(1);
        heard_message_ = true;
        if (message.has_tracker_added()) {
            const auto& added = message.tracker_added();
            const int id = added.tracker_id();
            if (id < 0 || id >= static_cast<int>(role_of_id_.size())) continue;
            const std::optional<TrackerRole> role = role_of(added.tracker_role());
            const int previous = role_of_id_[id];
            role_of_id_[id] = role ? static_cast<int>(*role) + 1 : 0;
            not_tracked_[id] = false;
            // Re-announced as another device (or one Relia does not use): the role it fed has no device now.
            if (previous != 0 && previous != role_of_id_[id])
                devices_.set(static_cast<TrackerRole>(previous - 1), std::nullopt);
        } else if (message.has_position()) {
            const auto& p = message.position();
            const int id = p.tracker_id();
            if (id < 0 || id >= static_cast<int>(role_of_id_.size()) || role_of_id_[id] == 0) continue;
            const auto role = static_cast<TrackerRole>(role_of_id_[id] - 1);
            // Without a position (the runtime lost it), or while the runtime
            // says the device is not tracked, the sample is not a pose Relia can use.
            if (!p.has_x() || !p.has_y() || !p.has_z() || not_tracked_[id]) {
                devices_.set(role, std::nullopt);
                continue;
            }
            RigidPose pose;
            pose.position = Eigen::Vector3f(p.x(), p.y(), p.z());
            pose.orientation = Eigen::Quaternionf(p.qw(), p.qx(), p.qy(), p.qz());
            // The one plausibility rule, as every driver applies it, on what
            // the runtime sent; the distance limit is the input stage's, as
            // for every source. A refusal is counted, as the input stage's are.
            if (const Refusal refusal = check_plausible(pose, kNoDistanceLimit, Eigen::Vector3f::Zero());
                refusal == Refusal::None)
                devices_.set(role, openxr_pose_to_joint(role, pose));
            else
                devices_.set(role, std::nullopt, refusal);
        } else if (message.has_tracker_status()) {
            const auto& s = message.tracker_status();
            const int id = s.tracker_id();
            if (id < 0 || id >= static_cast<int>(role_of_id_.size())) continue;
            not_tracked_[id] = s.status() != kStatusOk;
            if (role_of_id_[id] != 0 && not_tracked_[id])
                devices_.set(static_cast<TrackerRole>(role_of_id_[id] - 1), std::nullopt);
        }
    }
    pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(at));
    return true;
}

void RuntimeDevices::set(TrackerRole role, const std::optional<RigidPose>& pose, Refusal refusal)
{
    {
        std::lock_guard lock(mutex_);
        TrackerSample& sample = snapshot_.frame[role];
        sample.flags = pose ? kTrackerValid : 0u;
        if (pose) sample.pose = *pose;
        const auto r = static_cast<std::size_t>(role);
        snapshot_.measured_ns[r] = monotonic_now_ns();
        snapshot_.reported_at[r] = ++snapshot_.frame.sequence;
        snapshot_.refusals[r] = refusal;
    }
    changed_.notify_all();
}

std::uint64_t RuntimeDevices::sequence() const
{
    std::lock_guard lock(mutex_);
    return snapshot_.frame.sequence;
}

void RuntimeDevices::feed_count(int delta)
{
    std::lock_guard lock(mutex_);
    feeds_ += delta;
}

bool RuntimeDevices::connected() const
{
    std::lock_guard lock(mutex_);
    return feeds_ > 0;
}

std::optional<RuntimeDevices::Snapshot> RuntimeDevices::wait_newer(std::uint64_t sequence,
                                                                   std::chrono::nanoseconds timeout)
{
    std::unique_lock lock(mutex_);
    if (!changed_.wait_for(lock, timeout, [&] { return snapshot_.frame.sequence > sequence; })) return std::nullopt;
    return snapshot_;
}

PollResult RuntimeSource::poll(TrackerFrame& frame, std::chrono::nanoseconds timeout)
{
    const std::optional<RuntimeDevices::Snapshot> newer = devices_->wait_newer(sequence_, timeout);
    if (!newer) return PollResult::Timeout;
    // Only the roles whose device reported since the last poll are new; the
    // others keep their own age in the loop, so a silent device goes lost.
    // Each role is stamped with its own device's report, not the newest one's.
    frame.updated_mask = 0;
    frame.timestamp_ns = 0;
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        frame.trackers[r] = TrackerSample{};
        frame.role_timestamp_ns[r] = 0;
        frame.refusals[r] = Refusal::None;
        if (!device_of_role_[r]) continue;
        const auto device = static_cast<std::size_t>(*device_of_role_[r]);
        frame.trackers[r] = newer->frame.trackers[device];
        if (newer->reported_at[device] <= sequence_) continue;
        frame.updated_mask |= role_bit(r);
        frame.role_timestamp_ns[r] = newer->measured_ns[device];
        frame.refusals[r] = newer->refusals[device];
        frame.timestamp_ns = std::max(frame.timestamp_ns, newer->measured_ns[device]);
    }
    sequence_ = newer->frame.sequence;
    frame.sequence = newer->frame.sequence;
    if (!frame.updated_mask) return PollResult::Timeout;  // a device no role of this source uses
    return PollResult::Frame;
}

DeviceStatus RuntimeSource::status() const
{
    if (devices_->connected()) return {DeviceState::Connected, ""};
    return {DeviceState::Lost,
            "waiting for Monado/WiVRn's solarxr driver to connect to SlimeVRInput (start a headset session)"};
}

}  // namespace relia::drivers
