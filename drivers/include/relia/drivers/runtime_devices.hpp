// SPDX-License-Identifier: Apache-2.0
// The OpenXR runtime's own headset and controllers as a tracker source
// (`driver = "solarxr"`). Monado's newer solarxr driver (the one current
// WiVRn needs) writes their poses to the SolarXR server's SlimeVRInput
// socket, in the same tracking space it reads the body in; the server feeds
// them here, and the source hands them to the loop like any driver's.
#pragma once

#include "relia/core/tracker_frame.hpp"
#include "relia/core/tracker_source.hpp"

#include <array>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace relia::drivers {

// The runtime's poses as the SMPL joints the animator takes (docs/daemon.md,
// "The runtime's poses"): the headset's view pose (OpenXR 1.0, section 7.1:
// at the eyes, looking along -Z) as the head joint; a controller's grip pose
// (section 6.3.2, the standard pose identifiers: origin in the handle, -Z
// from the little finger to the thumb, +X out of the left palm and into the
// right one) as that hand's wrist joint. `device`: Head, LeftHand or RightHand.
RigidPose openxr_pose_to_joint(TrackerRole device, const RigidPose& pose);

// What the runtime reported, shared by the server (writer) and the source.
class RuntimeDevices {
public:
    // One SlimeVRInput byte stream's messages (each a u32 length counting
    // itself, then a ProtobufMessage); false on a malformed one (the
    // connection should go), with the reason in `error`.
    class Feed {
    public:
        // It counts as the runtime's connection (the source CONNECTED) from its
        // first whole, valid message, not from the connect.
        explicit Feed(RuntimeDevices& devices) : devices_(devices) {}
        ~Feed();  // the runtime's devices go lost with its connection
        bool consume(std::span<const std::uint8_t> bytes, std::string& error);
        // A whole, valid message has arrived: a runtime, not an idle connection.
        bool heard_message() const { return heard_message_; }

    private:
        RuntimeDevices& devices_;
        std::vector<std::uint8_t> pending_;
        std::array<int, 64> role_of_id_{};  // tracker id -> TrackerRole + 1; 0: not one Relia uses
        // The runtime's word on each id: a position after a status other
        // than OK is not a tracked pose until the status is OK again.
        std::array<bool, 64> not_tracked_{};
        bool heard_message_ = false;
    };

    // Every device's newest sample, and the change count at each one's last
    // report: a device that reported after `sequence` is newer than it.
    struct Snapshot {
        TrackerFrame frame;  // its sequence counts every report of any device
        std::array<std::uint64_t, kTrackerRoleCount> reported_at{};
        std::array<std::int64_t, kTrackerRoleCount> measured_ns{};  // CLOCK_MONOTONIC, at its last report
        std::array<Refusal, kTrackerRoleCount> refusals{};          // why its last pose was refused, if it was
    };
    // The snapshot once some device reported after `sequence`, waiting at most `timeout`.
    std::optional<Snapshot> wait_newer(std::uint64_t sequence, std::chrono::nanoseconds timeout);
    // The count of every report so far: a source made now takes only what comes after it.
    std::uint64_t sequence() const;
    bool connected() const;

private:
    void set(TrackerRole role, const std::optional<RigidPose>& pose, Refusal refusal = Refusal::None);
    void feed_count(int delta);

    mutable std::mutex mutex_;
    std::condition_variable changed_;
    Snapshot snapshot_;
    int feeds_ = 0;
};

class RuntimeSource final : public TrackerSource {
public:
    // `device_of_role[r]`: which of the runtime's devices (head, left_hand,
    // right_hand) feeds role r; none: the role is not fed by this source.
    using DeviceOfRole = std::array<std::optional<TrackerRole>, kTrackerRoleCount>;
    // It starts at the devices' current reports (a source made at a reload
    // must not take a device that reported long ago, and fell silent, for fresh).
    RuntimeSource(std::shared_ptr<RuntimeDevices> devices, DeviceOfRole device_of_role, std::string name)
        : devices_(std::move(devices)),
          device_of_role_(device_of_role),
          name_(std::move(name)),
          sequence_(devices_->sequence())
    {
    }
    PollResult poll(TrackerFrame& frame, std::chrono::nanoseconds timeout) override;
    DeviceStatus status() const override;
    std::string_view name() const override { return name_; }

private:
    std::shared_ptr<RuntimeDevices> devices_;
    DeviceOfRole device_of_role_;
    std::string name_;
    std::uint64_t sequence_;
};

}  // namespace relia::drivers
