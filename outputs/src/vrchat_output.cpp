// SPDX-License-Identifier: Apache-2.0
#include "relia/outputs/vrchat_output.hpp"

#include "osc_bundle.hpp"
#include "relia/outputs/unity_frame.hpp"

#include <array>

namespace relia::outputs {
namespace {

// Where each tracker slot (kVrchatTrackerNames) sits and which segment's
// rotation it carries (the knees and elbows: the thigh and upper arm they end).
struct Slot {
    int position_joint, rotation_joint;
    const char* position_address;
    const char* rotation_address;
};
constexpr std::array<Slot, kVrchatTrackerNames.size()> kSlots = {{
    {joints::kPelvis, joints::kPelvis, "/tracking/trackers/1/position", "/tracking/trackers/1/rotation"},
    {joints::kLeftAnkle, joints::kLeftAnkle, "/tracking/trackers/2/position", "/tracking/trackers/2/rotation"},
    {joints::kRightAnkle, joints::kRightAnkle, "/tracking/trackers/3/position", "/tracking/trackers/3/rotation"},
    {joints::kLeftKnee, joints::kLeftHip, "/tracking/trackers/4/position", "/tracking/trackers/4/rotation"},
    {joints::kRightKnee, joints::kRightHip, "/tracking/trackers/5/position", "/tracking/trackers/5/rotation"},
    {joints::kSpine3, joints::kSpine3, "/tracking/trackers/6/position", "/tracking/trackers/6/rotation"},
    {joints::kLeftElbow, joints::kLeftShoulder, "/tracking/trackers/7/position", "/tracking/trackers/7/rotation"},
    {joints::kRightElbow, joints::kRightShoulder, "/tracking/trackers/8/position", "/tracking/trackers/8/rotation"},
}};

class VrchatEncoder final : public OscEncoder {
public:
    explicit VrchatEncoder(const VrchatConfig& config) : config_(config) {}

    bool send(const model::BodyFrame& f, lo_address address) override
    {
        const model::BodyPose& body = f.body;
        OscBundle b;
        for (std::size_t slot = 0; slot < kSlots.size(); ++slot) {
            if (!(config_.trackers & (1u << slot))) continue;
            add_floats(b.add(kSlots[slot].position_address),
                       unity::world_position(body.positions[kSlots[slot].position_joint]));
            add_floats(b.add(kSlots[slot].rotation_address),
                       unity::euler_degrees(
                           unity::bone_rotation(body.global_rotations[kSlots[slot].rotation_joint].normalized())));
        }
        if (config_.head_position)
            add_floats(b.add("/tracking/trackers/head/position"), unity::world_position(body.positions[joints::kHead]));
        if (config_.head_yaw) {
            const float yaw =
                unity::euler_degrees(unity::bone_rotation(body.global_rotations[joints::kHead].normalized())).y();
            add_floats(b.add("/tracking/trackers/head/rotation"), Eigen::Vector3f(0.0f, yaw, 0.0f));
        }
        return b.send(address);
    }

private:
    VrchatConfig config_;
};

}  // namespace

Result<std::unique_ptr<VrchatOutput>> VrchatOutput::open(const VrchatConfig& config)
{
    Result<std::unique_ptr<OscSender>> sender =
        OscSender::open(config.target, "outputs.vrchat", std::make_unique<VrchatEncoder>(config));
    if (!sender) return sender.error();
    return std::unique_ptr<VrchatOutput>(new VrchatOutput(std::move(*sender)));
}

}  // namespace relia::outputs
