// SPDX-License-Identifier: Apache-2.0
#include "retarget_checks.hpp"

#include "relia/core/rotations.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace relia::data {
namespace {

// A frame counts as standing when the spine is within this of vertical.
constexpr double kStandingDeg = 20.0;
// A hinge axis is measured only where the limb is bent at least this much.
constexpr double kBentDeg = 30.0;

enum CheckId : int {
    kUpright,
    kPelvisFrame,
    kHeadFrame,
    kHeadDirection,
    kLeftHandAlongForearm,
    kRightHandAlongForearm,
    kLeftThumbSide,
    kRightThumbSide,
    kLeftElbowInUpperArm,
    kRightElbowInUpperArm,
    kLeftElbowInForearm,
    kRightElbowInForearm,
    kLeftKneeInThigh,
    kRightKneeInThigh,
    kLeftKneeInShin,
    kRightKneeInShin,
    kCheckCount
};

struct CheckSpec {
    const char* what;
    double limit;
    std::array<int, 4> needs;  // SMPL joints the map must drive (-1: none)
};

using namespace joints;
// The limits leave room for real motion (a head turned to look about, a
// wrist held bent through a stylised walk, forearm roll in the elbow joint)
// and none for a map off by a quarter turn. On the 3,076 Bandai files each
// check passes in at least 95 % of the files (docs/measured.md).
constexpr CheckSpec kChecks[kCheckCount] = {
    {"body up (hips to neck) vs the file's +Y", 45.0, {kLeftHip, kRightHip, kNeck, -1}},
    {"pelvis frame vs hip line and spine", 25.0, {kLeftHip, kRightHip, kNeck, -1}},
    {"head frame vs shoulder line and spine", 45.0, {kLeftShoulder, kRightShoulder, kNeck, kHead}},
    {"head seen from the hips vs the source's", 10.0, {kLeftHip, kRightHip, kHead, -1}},
    {"left hand along the forearm", 45.0, {kLeftElbow, kLeftWrist, -1, -1}},
    {"right hand along the forearm", 45.0, {kRightElbow, kRightWrist, -1, -1}},
    {"left thumb side vs the forearm's", 60.0, {kLeftElbow, kLeftWrist, -1, -1}},
    {"right thumb side vs the forearm's", 60.0, {kRightElbow, kRightWrist, -1, -1}},
    {"left elbow hinge in the upper arm frame", 35.0, {kLeftShoulder, kLeftElbow, kLeftWrist, -1}},
    {"right elbow hinge in the upper arm frame", 35.0, {kRightShoulder, kRightElbow, kRightWrist, -1}},
    {"left elbow hinge in the forearm frame", 50.0, {kLeftShoulder, kLeftElbow, kLeftWrist, -1}},
    {"right elbow hinge in the forearm frame", 50.0, {kRightShoulder, kRightElbow, kRightWrist, -1}},
    {"left knee hinge in the thigh frame", 35.0, {kLeftHip, kLeftKnee, kLeftAnkle, -1}},
    {"right knee hinge in the thigh frame", 35.0, {kRightHip, kRightKnee, kRightAnkle, -1}},
    {"left knee hinge in the shin frame", 50.0, {kLeftHip, kLeftKnee, kLeftAnkle, -1}},
    {"right knee hinge in the shin frame", 50.0, {kRightHip, kRightKnee, kRightAnkle, -1}},
};

// SMPL's hinge axes in its rest frames: the elbows flex the forearm forward
// about -y (left) and +y (right); the knees flex the shin back about +x.
const Eigen::Vector3d kLeftElbowHinge = -Eigen::Vector3d::UnitY();
const Eigen::Vector3d kRightElbowHinge = Eigen::Vector3d::UnitY();
const Eigen::Vector3d kKneeHinge = Eigen::Vector3d::UnitX();

// A body frame (columns: left, up, forward) from a left-right pair of points
// and a spine from `bottom` to `top`; nullopt where degenerate.
std::optional<Eigen::Matrix3d> body_frame(const Eigen::Vector3d& left_point, const Eigen::Vector3d& right_point,
                                          const Eigen::Vector3d& bottom, const Eigen::Vector3d& top)
{
    const Eigen::Vector3d spine = top - bottom;
    if (spine.norm() < 1e-9) return std::nullopt;
    const Eigen::Vector3d up = spine.normalized();
    Eigen::Vector3d left = left_point - right_point;
    left -= left.dot(up) * up;
    if (left.norm() < 1e-9) return std::nullopt;
    left.normalize();
    Eigen::Matrix3d frame;
    frame << left, up, left.cross(up);
    return frame;
}

double frame_angle_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b)
{
    return rotation_angle_between(Eigen::Quaterniond(a), Eigen::Quaterniond(b)) * kDegreesPerRadian;
}

// The angle between two directions seen along `axis` (their parts across it).
std::optional<double> angle_about(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& axis)
{
    const Eigen::Vector3d n = axis.normalized();
    const Eigen::Vector3d pa = a - a.dot(n) * n, pb = b - b.dot(n) * n;
    if (pa.norm() < 1e-9 || pb.norm() < 1e-9) return std::nullopt;
    return angle_between(pa, pb) * kDegreesPerRadian;
}

// The 10th percentile: how close the mapped frame comes to the source's
// geometry in the frames it comes closest. Motion (a bent wrist, a turned
// head, forearm roll) moves the median; a wrong map keeps even this far off.
double closest_approach(std::vector<double> v)
{
    const std::size_t at = v.size() / 10;
    std::nth_element(v.begin(), v.begin() + at, v.end());
    return v[at];
}

}  // namespace

RetargetChecks::RetargetChecks(const SourceJoints& source, const Skeleton& smpl)
    : source_(source),
      smpl_(smpl),
      samples_(kCheckCount)
{
    // SMPL's own body frames in its rest pose, where every global frame is the identity.
    const auto rest = [&](int j) { return Eigen::Vector3d(smpl.rest_joints()[j].cast<double>()); };
    const Eigen::Vector3d hips_mid = 0.5 * (rest(kLeftHip) + rest(kRightHip));
    rest_hips_ = body_frame(rest(kLeftHip), rest(kRightHip), hips_mid, rest(kNeck));
    rest_shoulders_ = body_frame(rest(kLeftShoulder), rest(kRightShoulder), hips_mid, rest(kNeck));
}

std::optional<Eigen::Vector3d> RetargetChecks::source(const std::vector<Eigen::Vector3d>& positions, int joint) const
{
    if (source_[joint] < 0) return std::nullopt;
    return positions[source_[joint]];
}

void RetargetChecks::add_frame(const std::vector<Eigen::Vector3d>& p,
                               const std::array<Eigen::Quaterniond, kJointCount>& global, const GlobalPose& fk)
{
    const auto& rest = smpl_.rest_joints();
    const auto rest_point = [&](int j) { return Eigen::Vector3d(rest[j].cast<double>()); };
    const auto frame = [&](int j) { return global[j].toRotationMatrix(); };
    const auto s = [&](int j) { return source(p, j); };

    // The body frames from the source alone.
    std::optional<Eigen::Matrix3d> hips, shoulders;
    if (s(kLeftHip) && s(kRightHip) && s(kNeck)) {
        const Eigen::Vector3d mid = 0.5 * (*s(kLeftHip) + *s(kRightHip));
        hips = body_frame(*s(kLeftHip), *s(kRightHip), mid, *s(kNeck));
        if (s(kLeftShoulder) && s(kRightShoulder))
            shoulders = body_frame(*s(kLeftShoulder), *s(kRightShoulder), mid, *s(kNeck));
    }
    if (hips && rest_hips_) {
        const double lean_deg =
            angle_between(Eigen::Vector3d(hips->col(1)), Eigen::Vector3d(0, 1, 0)) * kDegreesPerRadian;
        add_sample(kUpright, lean_deg);
        if (lean_deg < kStandingDeg) {
            add_sample(kPelvisFrame, frame_angle_deg(frame(kPelvis) * *rest_hips_, *hips));
            if (shoulders && rest_shoulders_ && source_[kHead] >= 0)
                add_sample(kHeadFrame, frame_angle_deg(frame(kHead) * *rest_shoulders_, *shoulders));
        }
    }
    // Where the head sits over the hips (a zig-zag spine moves it); not how
    // far, which is the actor's proportions against SMPL's.
    if (s(kHead) && s(kLeftHip) && s(kRightHip)) {
        const Eigen::Vector3d smpl_hips = 0.5 * (fk.positions[kLeftHip] + fk.positions[kRightHip]).cast<double>();
        const Eigen::Vector3d source_hips = 0.5 * (*s(kLeftHip) + *s(kRightHip));
        add_sample(kHeadDirection, angle_between(Eigen::Vector3d(fk.positions[kHead].cast<double>() - smpl_hips),
                                                 Eigen::Vector3d(*s(kHead) - source_hips)) *
                                       kDegreesPerRadian);
    }

    struct Arm {
        int shoulder, elbow, wrist;
        CheckId along, thumb, hinge_upper, hinge_fore;
        Eigen::Vector3d hinge;
    };
    for (const Arm& arm : {Arm{kLeftShoulder, kLeftElbow, kLeftWrist, kLeftHandAlongForearm, kLeftThumbSide,
                               kLeftElbowInUpperArm, kLeftElbowInForearm, kLeftElbowHinge},
                           Arm{kRightShoulder, kRightElbow, kRightWrist, kRightHandAlongForearm, kRightThumbSide,
                               kRightElbowInUpperArm, kRightElbowInForearm, kRightElbowHinge}}) {
        if (!s(arm.elbow) || !s(arm.wrist)) continue;
        const Eigen::Vector3d forearm = *s(arm.wrist) - *s(arm.elbow);
        if (forearm.norm() < 1e-9) continue;
        // In SMPL's rest pose the hand frame is the identity, so its rest
        // forearm direction is where the mapped hand should point.
        const Eigen::Vector3d rest_forearm = rest_point(arm.wrist) - rest_point(arm.elbow);
        add_sample(arm.along,
                   angle_between(Eigen::Vector3d(frame(arm.wrist) * rest_forearm), forearm) * kDegreesPerRadian);
        if (const auto thumb = angle_about(frame(arm.wrist).col(2), frame(arm.elbow).col(2), forearm))
            add_sample(arm.thumb, *thumb);
        add_hinge(p, global, arm.shoulder, arm.elbow, arm.wrist, arm.hinge, arm.hinge_upper, arm.hinge_fore);
    }
    add_hinge(p, global, kLeftHip, kLeftKnee, kLeftAnkle, kKneeHinge, kLeftKneeInThigh, kLeftKneeInShin);
    add_hinge(p, global, kRightHip, kRightKnee, kRightAnkle, kKneeHinge, kRightKneeInThigh, kRightKneeInShin);
}

void RetargetChecks::add_hinge(const std::vector<Eigen::Vector3d>& p,
                               const std::array<Eigen::Quaterniond, kJointCount>& global, int root, int middle, int end,
                               const Eigen::Vector3d& expected, int in_upper, int in_lower)
{
    if (source_[root] < 0 || source_[middle] < 0 || source_[end] < 0) return;
    const Eigen::Vector3d upper = p[source_[middle]] - p[source_[root]];
    const Eigen::Vector3d lower = p[source_[end]] - p[source_[middle]];
    if (upper.norm() < 1e-9 || lower.norm() < 1e-9 || angle_between(upper, lower) * kDegreesPerRadian < kBentDeg)
        return;
    const Eigen::Vector3d hinge = upper.cross(lower).normalized();
    add_sample(in_upper,
               angle_between(Eigen::Vector3d(global[root].conjugate() * hinge), expected) * kDegreesPerRadian);
    add_sample(in_lower,
               angle_between(Eigen::Vector3d(global[middle].conjugate() * hinge), expected) * kDegreesPerRadian);
}

std::vector<RetargetReport::Check> RetargetChecks::results() const
{
    std::vector<RetargetReport::Check> out;
    for (int c = 0; c < kCheckCount; ++c) {
        const CheckSpec& spec = kChecks[c];
        if (std::any_of(spec.needs.begin(), spec.needs.end(), [&](int j) { return j >= 0 && source_[j] < 0; }))
            continue;
        RetargetReport::Check check{spec.what, 0.0, spec.limit, static_cast<int>(samples_[c].size())};
        if (!samples_[c].empty()) check.value = closest_approach(samples_[c]);
        out.push_back(std::move(check));
    }
    return out;
}

}  // namespace relia::data
