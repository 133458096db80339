// SPDX-License-Identifier: Apache-2.0
// Anything that turns one tracker frame into one body pose: the animator,
// the baselines and the reference models (eval/) all run through the same
// evaluation as this.
#pragma once

#include "relia/core/skeleton.hpp"
#include "relia/model/features.hpp"
#include "relia/model/network_config.hpp"

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace relia::model {

// The rate every model steps at: its training data's (reliad's frame_rate default).
inline constexpr float kModelFrameRate = 60.0f;  // Hz

inline constexpr std::uint8_t kLeftFootPlanted = 1, kRightFootPlanted = 2;  // BodyPose::planted_feet

struct BodyPose {
    std::array<Eigen::Quaternionf, kJointCount> local_rotations;   // joint 0: global root orientation
    std::array<Eigen::Vector3f, kJointCount> positions;            // world, by forward kinematics
    std::array<Eigen::Quaternionf, kJointCount> global_rotations;  // world
    Eigen::Vector3f root_translation = Eigen::Vector3f::Zero();    // world position of the pelvis
    int valid_trackers = 0;  // how many trackers measured this frame (and fed the regression path)
    bool predicted = false;  // no tracker measured: the body is the model's prediction
    // The feet that stand on the floor (kLeftFootPlanted, kRightFootPlanted):
    // the grounding's contact, or a procedural body's planted feet; 0 when
    // nothing decides contact (the grounding off).
    std::uint8_t planted_feet = 0;
    // Each foot's probability of standing (left, right), from a network's
    // contact head; meaningful only where contact_learned.
    std::array<float, 2> contact_probability{};
    bool contact_learned = false;

    // The mean-shape rest pose standing at the origin.
    static BodyPose rest();
    // Every rotation and position finite: what may be shown or sent.
    bool finite() const;
    // `pose` by `skeleton`'s forward kinematics (a recording's frame, a test's body).
    static BodyPose from_local(const LocalPose& pose, const Skeleton& skeleton = Skeleton());
};

class FrameModel {
public:
    virtual ~FrameModel() = default;
    // One tracker frame in, one body pose out; state carries over.
    virtual const BodyPose& step(const TrackerInput& input) = 0;
    // Forget the motion so far (a new session or recording).
    virtual void reset() = 0;
    // Whether the model reads the pelvis tracker (a 4-tracker network); the
    // evaluation replays the pelvis to the models that do.
    virtual bool uses_pelvis() const { return false; }
    // A whole stream at once, from a reset: the same poses as step() on each
    // frame in turn (which is what this does unless a model can batch).
    virtual void run(std::span<const TrackerInput> inputs, std::vector<BodyPose>& poses);
};

// The decoder's output (22 x (6D rotation, position), in the canonical frame
// `frame`; joint 0's rotation relative to the frame) as a body: the world
// rotation matrices (joint 0 global, others local) and decoded world
// positions, and the pose by forward kinematics from the decoded pelvis.
using Decoded = Eigen::Matrix<float, kJointCount, kDecodedPerJoint, Eigen::RowMajor>;
void decode_body(const Decoded& decoded, const CanonicalFrame& frame, const Skeleton& skeleton,
                 std::array<Eigen::Matrix3f, kJointCount>& rotations,
                 std::array<Eigen::Vector3f, kJointCount>& decoded_positions, GlobalPose& scratch, BodyPose& pose);

}  // namespace relia::model
