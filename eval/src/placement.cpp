// SPDX-License-Identifier: Apache-2.0
#include "relia/eval/placement.hpp"

#include "relia/core/random.hpp"
#include "relia/core/rotations.hpp"
#include "relia/model/calibration.hpp"

#include <cmath>
#include <numbers>

namespace relia::eval {
namespace {

using std::numbers::pi;

constexpr double kMinOffsetM = 0.01, kMaxOffsetM = 0.05;
constexpr double kMinTurnDeg = 10.0, kMaxTurnDeg = 20.0;
constexpr double kMaxHeightError = 0.10;
// A person's own way of standing, about the training set's mean: its spread
// (`relia dataset stance /tmp/bandai-new/train`: 7 degrees for the head, 12
// and 14 for the wrists).
constexpr double kHeadOwnDeg = 7.0, kWristOwnDeg = 13.0;
constexpr float kSwayM = 0.01f, kNoiseM = 0.002f, kNoiseDeg = 1.0f;

double between(std::mt19937_64& rng, double low, double high) { return low + (high - low) * uniform01(rng); }

Eigen::Vector3f random_direction(std::mt19937_64& rng)
{
    const double z = between(rng, -1.0, 1.0), angle = between(rng, 0.0, 2.0 * pi);
    const double r = std::sqrt(1.0 - z * z);
    return Eigen::Vector3d(r * std::cos(angle), r * std::sin(angle), z).cast<float>();
}

Eigen::Quaternionf random_turn(std::mt19937_64& rng, double degrees)
{
    return Eigen::Quaternionf(
        Eigen::AngleAxisf(static_cast<float>(degrees * kRadiansPerDegree), random_direction(rng)));
}

}  // namespace

Miscalibration draw_miscalibration(std::uint64_t seed)
{
    std::mt19937_64 rng(seed);
    Miscalibration m;
    for (RigidPose& mount : m.mounts) {
        mount.position = static_cast<float>(between(rng, kMinOffsetM, kMaxOffsetM)) * random_direction(rng);
        mount.orientation = random_turn(rng, between(rng, kMinTurnDeg, kMaxTurnDeg));
    }
    m.height_factor = static_cast<float>(1.0 + between(rng, -kMaxHeightError, kMaxHeightError));
    return m;
}

RigidPose worn(const RigidPose& joint, const RigidPose& mount)
{
    RigidPose device;
    device.orientation = (joint.orientation * mount.orientation.conjugate()).normalized();
    device.position = joint.position - device.orientation * mount.position;
    return device;
}

std::vector<std::array<TrackerSample, kTrackerRoleCount>> standing_capture(
    float yaw, const std::array<RigidPose, kTrackerRoleCount>& mounts, std::uint64_t seed)
{
    std::mt19937_64 rng(seed);
    // The mean shape standing, arms hanging from the shoulders.
    const Skeleton skeleton;
    LocalPose pose = LocalPose::rest(Eigen::Vector3f(0.0f, skeleton.rest_pelvis_height(), 0.0f));
    pose.rotations[joints::kPelvis] = Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitY());
    pose.rotations[joints::kLeftShoulder] = Eigen::AngleAxisf(static_cast<float>(-pi / 2), Eigen::Vector3f::UnitZ());
    pose.rotations[joints::kRightShoulder] = Eigen::AngleAxisf(static_cast<float>(pi / 2), Eigen::Vector3f::UnitZ());
    const GlobalPose body = skeleton.forward(pose);
    std::array<Eigen::Quaternionf, kTrackerRoleCount> joints = model::standing_joints(yaw);
    joints[0] = joints[0] * random_turn(rng, kHeadOwnDeg);
    for (int hand = 1; hand <= 2; ++hand) joints[hand] = joints[hand] * random_turn(rng, kWristOwnDeg);

    const int steps = static_cast<int>(std::lround(model::kCalibrationSeconds * kModelFrameRate));
    std::vector<std::array<TrackerSample, kTrackerRoleCount>> capture(static_cast<std::size_t>(steps));
    const Eigen::Vector3f sway_direction = random_direction(rng).cwiseProduct(Eigen::Vector3f(1, 0, 1)).normalized();
    // The pelvis tracker's noise from a stream of its own: the head and hands draw as without it.
    std::mt19937_64 pelvis_rng(seed ^ 0x5bd1e995u);
    for (int s = 0; s < steps; ++s) {
        const float sway = kSwayM * std::sin(static_cast<float>(2.0 * pi * s / steps));
        for (int r = 0; r < kTrackerRoleCount; ++r) {
            std::mt19937_64& noise = r == static_cast<int>(TrackerRole::Pelvis) ? pelvis_rng : rng;
            RigidPose joint{body.positions[kTrackerJoint[r]], joints[r]};
            joint.position += sway * sway_direction + kNoiseM * random_direction(noise);
            joint.orientation = joint.orientation * random_turn(noise, kNoiseDeg);
            TrackerSample& sample = capture[static_cast<std::size_t>(s)][r];
            sample.flags = kTrackerValid;
            sample.pose = worn(joint, mounts[r]);
        }
    }
    return capture;
}

StandingStance measure_standing_stance(const std::vector<TestRecording>& recordings)
{
    // Still (head and wrists slower than 10 cm/s), the wrists at the hips
    // (0.53-0.63 of the head joint's height) and 30-55 cm apart.
    constexpr float kStillSpeed = 0.1f, kWristShare = 0.58f, kWristShareTolerance = 0.05f;
    constexpr float kMinApart = 0.30f, kMaxApart = 0.55f;
    constexpr std::size_t kEvery = 5;  // frames apart, so one long stand does not outweigh the rest
    std::array<std::vector<Eigen::Quaternionf>, 3> relative;
    for (const TestRecording& recording : recordings)
        for (std::size_t f = 1; f < recording.truth.size(); f += kEvery) {
            const GlobalPose& body = recording.truth[f];
            const GlobalPose& before = recording.truth[f - 1];
            const float floor =
                std::min(body.positions[joints::kLeftFoot].y(), body.positions[joints::kRightFoot].y()) - 0.03f;
            const float head = body.positions[joints::kHead].y() - floor;
            bool standing = true;
            for (int j : {joints::kLeftWrist, joints::kRightWrist}) {
                const float share = (body.positions[j].y() - floor) / head;
                standing = standing && std::abs(share - kWristShare) <= kWristShareTolerance;
            }
            for (int r = 0; r < 3; ++r) {
                const int j = kTrackerJoint[r];
                standing =
                    standing && (body.positions[j] - before.positions[j]).norm() * kModelFrameRate <= kStillSpeed;
            }
            Eigen::Vector3f across = body.positions[joints::kLeftWrist] - body.positions[joints::kRightWrist];
            across.y() = 0.0f;
            standing = standing && across.norm() >= kMinApart && across.norm() <= kMaxApart;
            if (!standing) continue;
            const auto frames = model::arms_down_frames(
                model::heading_from_hands(body.positions[joints::kLeftWrist], body.positions[joints::kRightWrist]));
            for (int r = 0; r < 3; ++r) {
                Eigen::Quaternionf q = frames[r].conjugate() * body.rotations[kTrackerJoint[r]];
                if (q.w() < 0) q.coeffs() *= -1.0f;
                relative[r].push_back(q);
            }
        }
    StandingStance stance;
    stance.frames = static_cast<long>(relative[0].size());
    for (int r = 0; r < 3 && stance.frames; ++r) {
        Eigen::Vector4f sum = Eigen::Vector4f::Zero();
        for (const Eigen::Quaternionf& q : relative[r]) sum += q.coeffs();
        stance.mean[r] = Eigen::Quaternionf(sum.normalized());
        double spread = 0;
        for (const Eigen::Quaternionf& q : relative[r]) spread += q.angularDistance(stance.mean[r]);
        stance.spread_deg[r] = spread / static_cast<double>(relative[r].size()) * kDegreesPerRadian;
    }
    return stance;
}

}  // namespace relia::eval
