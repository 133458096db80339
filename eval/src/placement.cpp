// SPDX-License-Identifier: Apache-2.0
#include "relia/eval/placement.hpp"

#include "relia/core/random.hpp"
#include "relia/core/rotations.hpp"
#include "relia/model/calibration.hpp"

#include <algorithm>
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
// The second pose as people do it when asked, per role: two turns, the
// first about up (a wrist's: about its forearm), the second about the body's
// left; each's amplitude drawn from a range (degrees either way) and its period.
struct SwingRange {
    double degrees[2][2];
    double period_s[2];
};
constexpr std::array<SwingRange, kTrackerRoleCount> kSecondPose{{
    {{{20.0, 40.0}, {12.0, 25.0}}, {1.2, 0.8}},   // the head: looking left and right, nodding
    {{{25.0, 50.0}, {15.0, 35.0}}, {0.9, 0.7}},   // a wrist: rolling, bending
    {{{25.0, 50.0}, {15.0, 35.0}}, {0.9, 0.7}},   //
    {{{10.0, 20.0}, {10.0, 20.0}}, {1.25, 0.8}},  // the hips: twisting, tilting
}};
// The neck's share of the head's turn left and right, and of its nod:
// between the 10th and 90th percentiles over the training set's recordings
// (`relia dataset stance /tmp/bandai-new/train`; measure_neck_shares). And
// each joint wanders 3 mm of its own.
constexpr double kNeckShareOfTurn[2] = {0.127, 0.638}, kNeckShareOfNod[2] = {0.349, 0.716};
constexpr float kPivotSwayM = 0.003f;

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

// The mean shape standing, arms hanging from the shoulders, facing `yaw`.
GlobalPose standing_body(float yaw)
{
    const Skeleton skeleton;
    LocalPose pose = LocalPose::rest(Eigen::Vector3f(0.0f, skeleton.rest_pelvis_height(), 0.0f));
    pose.rotations[joints::kPelvis] = Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitY());
    pose.rotations[joints::kLeftShoulder] = Eigen::AngleAxisf(static_cast<float>(-pi / 2), Eigen::Vector3f::UnitZ());
    pose.rotations[joints::kRightShoulder] = Eigen::AngleAxisf(static_cast<float>(pi / 2), Eigen::Vector3f::UnitZ());
    return skeleton.forward(pose);
}

// The joints' orientations standing as the training set's subjects stand,
// each off that by a person's own way of standing.
std::array<Eigen::Quaternionf, kTrackerRoleCount> own_stance(float yaw, std::mt19937_64& rng)
{
    std::array<Eigen::Quaternionf, kTrackerRoleCount> joints = model::standing_joints(yaw);
    joints[0] = joints[0] * random_turn(rng, kHeadOwnDeg);
    for (int hand = 1; hand <= 2; ++hand) joints[hand] = joints[hand] * random_turn(rng, kWristOwnDeg);
    return joints;
}

// What a tracker worn with `mount` reports for `joint`, with its noise.
TrackerSample measured(RigidPose joint, const RigidPose& mount, std::mt19937_64& noise)
{
    joint.position += kNoiseM * random_direction(noise);
    joint.orientation = joint.orientation * random_turn(noise, kNoiseDeg);
    TrackerSample sample;
    sample.flags = kTrackerValid;
    sample.pose = worn(joint, mount);
    return sample;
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
    const GlobalPose body = standing_body(yaw);
    const std::array<Eigen::Quaternionf, kTrackerRoleCount> joints = own_stance(yaw, rng);
    const int steps = static_cast<int>(std::lround(model::kCalibrationSeconds * kModelFrameRate));
    std::vector<std::array<TrackerSample, kTrackerRoleCount>> capture(static_cast<std::size_t>(steps));
    const Eigen::Vector3f sway_direction = random_direction(rng).cwiseProduct(Eigen::Vector3f(1, 0, 1)).normalized();
    // The pelvis tracker's noise from a stream of its own: the head and hands draw as without it.
    std::mt19937_64 pelvis_rng(seed ^ 0x5bd1e995u);
    for (int s = 0; s < steps; ++s) {
        const float sway = kSwayM * std::sin(static_cast<float>(2.0 * pi * s / steps));
        for (int r = 0; r < kTrackerRoleCount; ++r) {
            std::mt19937_64& noise = r == static_cast<int>(TrackerRole::Pelvis) ? pelvis_rng : rng;
            const RigidPose joint{body.positions[kTrackerJoint[r]] + sway * sway_direction, joints[r]};
            capture[static_cast<std::size_t>(s)][r] = measured(joint, mounts[r], noise);
        }
    }
    return capture;
}

std::vector<std::array<TrackerSample, kTrackerRoleCount>> pivot_capture(
    float yaw, const std::array<RigidPose, kTrackerRoleCount>& mounts, std::uint64_t seed)
{
    std::mt19937_64 rng(seed ^ 0x2545f4914f6cdd1dull);  // not the standing capture's draws
    const GlobalPose body = standing_body(yaw);
    const std::array<Eigen::Quaternionf, kTrackerRoleCount> joints = own_stance(yaw, rng);
    const Eigen::Vector3f up = Eigen::Vector3f::UnitY();
    const Eigen::Vector3f across = Eigen::AngleAxisf(yaw, up) * Eigen::Vector3f::UnitX();  // toward the left
    // Per role, two turns about its axes, each with its amplitude (drawn), period and phase.
    struct Swing {
        Eigen::Vector3f axes[2];
        double degrees[2], phase;
    };
    std::array<Swing, kTrackerRoleCount> swings;
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        const SwingRange& range = kSecondPose[static_cast<std::size_t>(r)];
        const int joint = kTrackerJoint[r];
        const bool wrist =
            r == static_cast<int>(TrackerRole::LeftHand) || r == static_cast<int>(TrackerRole::RightHand);
        // A wrist rolls about its forearm: from its parent, the elbow.
        const Eigen::Vector3f first =
            wrist ? Eigen::Vector3f((body.positions[joint] - body.positions[kParents[joint]]).normalized()) : up;
        swings[static_cast<std::size_t>(r)] = {{first, across},
                                               {between(rng, range.degrees[0][0], range.degrees[0][1]),
                                                between(rng, range.degrees[1][0], range.degrees[1][1])},
                                               between(rng, 0.0, 2.0 * pi)};
    }
    // Some of each turn of the head is the neck's, so the head joint is not still.
    const float turn_share = static_cast<float>(between(rng, kNeckShareOfTurn[0], kNeckShareOfTurn[1]));
    const float nod_share = static_cast<float>(between(rng, kNeckShareOfNod[0], kNeckShareOfNod[1]));
    const Eigen::Vector3f neck = body.positions[joints::kNeck];

    const int steps = static_cast<int>(std::lround(model::kPivotSeconds * kModelFrameRate));
    std::vector<std::array<TrackerSample, kTrackerRoleCount>> capture(static_cast<std::size_t>(steps));
    for (int s = 0; s < steps; ++s) {
        const double t = s / kModelFrameRate;
        for (int r = 0; r < kTrackerRoleCount; ++r) {
            const Swing& swing = swings[static_cast<std::size_t>(r)];
            const SwingRange& range = kSecondPose[static_cast<std::size_t>(r)];
            Eigen::Quaternionf turn = Eigen::Quaternionf::Identity(), neck_turn = Eigen::Quaternionf::Identity();
            for (int axis = 0; axis < 2; ++axis) {
                const double phase = axis == 0 ? swing.phase : 0.0;
                const double radians =
                    swing.degrees[axis] * kRadiansPerDegree * std::sin(2.0 * pi * t / range.period_s[axis] + phase);
                turn = turn * Eigen::AngleAxisf(static_cast<float>(radians), swing.axes[axis]);
                const float share = axis == 0 ? turn_share : nod_share;
                neck_turn = neck_turn * Eigen::AngleAxisf(share * static_cast<float>(radians), swing.axes[axis]);
            }
            RigidPose joint{body.positions[kTrackerJoint[r]], (turn * joints[r]).normalized()};
            if (r == static_cast<int>(TrackerRole::Head)) joint.position = neck + neck_turn * (joint.position - neck);
            joint.position += kPivotSwayM * random_direction(rng);
            capture[static_cast<std::size_t>(s)][r] = measured(joint, mounts[r], rng);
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

NeckShares measure_neck_shares(const std::vector<TestRecording>& recordings)
{
    // Per recording, the slope of the neck's rotation (from the chest) over
    // the head's, about the chest's left (a nod) and up (a turn).
    constexpr int kAxes[2] = {1, 0};  // turn: y; nod: x
    std::array<std::vector<double>, 2> slopes;
    for (const TestRecording& recording : recordings) {
        std::vector<Eigen::Vector3d> head, neck;
        Eigen::Vector3d head_mean = Eigen::Vector3d::Zero(), neck_mean = Eigen::Vector3d::Zero();
        for (const GlobalPose& body : recording.truth) {
            const Eigen::Quaternionf chest(body.rotations[joints::kSpine3]);
            const Eigen::AngleAxisf h(chest.conjugate() * Eigen::Quaternionf(body.rotations[joints::kHead]));
            const Eigen::AngleAxisf n(chest.conjugate() * Eigen::Quaternionf(body.rotations[joints::kNeck]));
            head.push_back((h.axis() * h.angle()).cast<double>());
            neck.push_back((n.axis() * n.angle()).cast<double>());
            head_mean += head.back();
            neck_mean += neck.back();
        }
        if (head.size() < 2) continue;
        head_mean /= static_cast<double>(head.size());
        neck_mean /= static_cast<double>(neck.size());
        for (int k = 0; k < 2; ++k) {
            double both = 0.0, head_only = 0.0;
            for (std::size_t f = 0; f < head.size(); ++f) {
                const double dh = head[f][kAxes[k]] - head_mean[kAxes[k]];
                both += (neck[f][kAxes[k]] - neck_mean[kAxes[k]]) * dh;
                head_only += dh * dh;
            }
            if (head_only > 0.0) slopes[static_cast<std::size_t>(k)].push_back(both / head_only);
        }
    }
    NeckShares shares;
    shares.recordings = static_cast<long>(slopes[0].size());
    for (int k = 0; k < 2; ++k) {
        std::vector<double>& v = slopes[static_cast<std::size_t>(k)];
        if (v.empty()) continue;
        std::sort(v.begin(), v.end());
        const auto at = [&](double q) { return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))]; };
        (k == 0 ? shares.turn : shares.nod) = {at(0.1), at(0.5), at(0.9)};
    }
    return shares;
}

}  // namespace relia::eval
