// SPDX-License-Identifier: Apache-2.0
#include "relia/outputs/vmc_output.hpp"

#include "osc_bundle.hpp"
#include "relia/outputs/unity_frame.hpp"

#include <array>
#include <optional>

namespace relia::outputs {
namespace {

// SMPL-22 joints as Unity HumanBodyBones (docs/outputs.md): each bone's
// Transform sits at the joint and moves the same segment.
constexpr std::array<const char*, kJointCount> kHumanBodyBones = {
    "Hips",         "LeftUpperLeg",  "RightUpperLeg", "Spine",      "LeftLowerLeg", "RightLowerLeg",
    "Chest",        "LeftFoot",      "RightFoot",     "UpperChest", "LeftToes",     "RightToes",
    "Neck",         "LeftShoulder",  "RightShoulder", "Head",       "LeftUpperArm", "RightUpperArm",
    "LeftLowerArm", "RightLowerArm", "LeftHand",      "RightHand"};

// Two bundles a frame, each under the 1,500 bytes the specification asks
// for: the hips, legs and lower spine, then the upper body.
constexpr std::array<int, 11> kFirstBundle = {0, 1, 2, 4, 5, 7, 8, 10, 11, 3, 6};
constexpr std::array<int, 11> kSecondBundle = {9, 12, 15, 13, 14, 16, 17, 18, 19, 20, 21};

class VmcEncoder final : public OscEncoder {
public:
    explicit VmcEncoder(float height)
    {
        const Skeleton skeleton;
        const float scale = height / Skeleton::kMeanShapeHeight;
        for (int j = 0; j < kJointCount; ++j) bone_offsets_[j] = unity::bone_offset(skeleton.bone_offset(j) * scale);
    }

    bool send(const model::BodyFrame& f, lo_address address) override
    {
        if (!start_s_) start_s_ = f.time_ns * 1e-9;
        const model::BodyPose& body = f.body;
        OscBundle first, second;
        lo_message_add_float(first.add("/VMC/Ext/T"), static_cast<float>(f.time_ns * 1e-9 - *start_s_));
        lo_message ok = first.add("/VMC/Ext/OK");
        lo_message_add_int32(ok, 1);                             // a model is loaded: bones follow
        lo_message_add_int32(ok, 3);                             // calibrated
        lo_message_add_int32(ok, 0);                             // normal calibration mode
        lo_message_add_int32(ok, f.confidence >= 1.0f ? 1 : 0);  // tracking OK: every tracker valid
        lo_message root = first.add("/VMC/Ext/Root/Pos");
        lo_message_add_string(root, "root");
        add_floats(root, Eigen::Vector3f::Zero());
        add_quaternion(root, Eigen::Quaternionf::Identity());
        for (const auto& [bundle, bones] : {std::pair{&first, kFirstBundle}, std::pair{&second, kSecondBundle}})
            for (int j : bones) {
                lo_message m = bundle->add("/VMC/Ext/Bone/Pos");
                lo_message_add_string(m, kHumanBodyBones[j]);
                const Eigen::Quaternionf local = body.local_rotations[j].normalized();
                if (j == joints::kPelvis) {  // the body's world pose goes into the hips, the root stays put
                    add_floats(m, unity::world_position(body.root_translation));
                    add_quaternion(m, unity::bone_rotation(local));
                } else {
                    add_floats(m, bone_offsets_[j]);
                    add_quaternion(m, unity::local_rotation(local));
                }
            }
        return first.send(address) && second.send(address);
    }

private:
    std::array<Eigen::Vector3f, kJointCount> bone_offsets_;  // Unity frame, scaled to the user
    std::optional<double> start_s_;                          // the first frame's time: /VMC/Ext/T counts from it
};

}  // namespace

Result<std::unique_ptr<VmcOutput>> VmcOutput::open(const VmcConfig& config, float height)
{
    Result<std::unique_ptr<OscSender>> sender =
        OscSender::open(config.target, "outputs.vmc", std::make_unique<VmcEncoder>(height));
    if (!sender) return sender.error();
    return std::unique_ptr<VmcOutput>(new VmcOutput(std::move(*sender)));
}

}  // namespace relia::outputs
