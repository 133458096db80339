// SPDX-License-Identifier: Apache-2.0
#include "relia/model/calibration.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>

namespace relia::model {
namespace {

using std::numbers::pi_v;

// What a capture must be to be trusted.
constexpr float kMinTrackedShare = 0.9f;  // of the steps, with every tracker the stance needs
constexpr float kMaxDriftM = 0.05f;       // a tracker's farthest from its mean position
constexpr float kMaxWobbleRad = 0.1745f;  // and from its mean orientation (10 degrees)
constexpr float kMinHeightM = 1.0f, kMaxHeightM = 2.3f;
constexpr float kMaxFloorM = 10.0f;  // as the floor_height key allows
constexpr float kMinHandsApartM = 0.15f, kMaxHandsApartM = 1.2f;
// Wrists hanging at the sides are about 0.55 of the height up (the mean
// shape's: 0.89 of 1.63 m); more than this far off, the arms were not down.
constexpr float kHangingWristShare = 0.55f, kHangingWristTolerance = 0.12f;

constexpr std::uint8_t kStanceRoles = kHeadAndHands;

// The neck's share of a head's turn, as the training set's subjects move
// (`relia dataset stance /tmp/bandai-new/train`: the median over recordings
// of the neck's rotation against the head's, both from the chest, of a nod
// and of a turn left or right).
constexpr float kNeckShareOfNod = 0.505f, kNeckShareOfTurn = 0.405f;

// From SMPL's neck joint to its head joint, standing (the mean shape's rest pose).
Eigen::Vector3f neck_to_head_rest()
{
    const Skeleton mean;
    return mean.rest_joints()[joints::kHead] - mean.rest_joints()[joints::kNeck];
}

// The second pose: each tracker must turn at least this much (RMS) about
// the axes of its weakest direction, or its offset along it is not seen...
constexpr float kMinPivotTurnRad = 0.1047f;  // 6 degrees
// ...and its joint may wander this far (RMS) from the fixed point it turns about.
constexpr float kMaxPivotWanderM = 0.02f;

// What each role's tracker does in the second pose, and what must stay still.
struct PivotAsk {
    const char* turn;
    const char* keep_still;
};
constexpr std::array<PivotAsk, kTrackerRoleCount> kPivotAsks{{
    {"look left and right, then up and down", "keep the shoulders still"},
    {"roll and bend the left wrist", "keep the forearm still"},
    {"roll and bend the right wrist", "keep the forearm still"},
    {"twist the hips left and right and tilt them forward and back", "keep the feet planted"},
}};

std::string role_name(int role) { return std::string(kTrackerRoleNames[role]); }

// Each role's joint moved by `offsets`, given in its configured joint's frame.
void move_joints(InputCalibration& input, const std::array<Eigen::Vector3f, kTrackerRoleCount>& offsets)
{
    for (int r = 0; r < kTrackerRoleCount; ++r) input.offsets[r].position += input.offsets[r].orientation * offsets[r];
}

// The head joint's height above the floor, standing, as a share of the height.
float head_joint_share()
{
    const Skeleton mean;
    return (mean.rest_joints()[joints::kHead].y() + mean.rest_pelvis_height()) / Skeleton::kMeanShapeHeight;
}

float degrees(float radians) { return radians * 180.0f / pi_v<float>; }

std::string centimetres(float metres)
{
    char text[32];
    std::snprintf(text, sizeof text, "%.0f cm", metres * 100.0f);
    return text;
}

struct Mean {
    Eigen::Vector3f position = Eigen::Vector3f::Zero();
    Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
};

// How people stand when asked to stand straight, arms down, and look ahead,
// relative to arms_down_frames(): the mean joints of the training set's
// subjects standing so, still, wrists at the hips (`relia dataset stance
// /tmp/bandai-new/train`: 98 frames; the head looks 14 degrees down, the
// wrists hang palms back and in, 61 and 50 degrees from palms in, thumbs
// forward). The network learnt these joints, so a user calibrated onto them
// gives it wrists it knows.
const Eigen::Quaternionf kStandingHead(0.9928f, 0.1142f, -0.0361f, -0.0055f);  // w, x, y, z
const Eigen::Quaternionf kStandingLeftWrist(0.8634f, 0.4397f, -0.1880f, 0.1609f);
const Eigen::Quaternionf kStandingRightWrist(0.9080f, 0.3162f, 0.2206f, -0.1639f);

}  // namespace

std::array<Eigen::Quaternionf, kTrackerRoleCount> arms_down_frames(float yaw)
{
    const Eigen::Quaternionf facing(Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitY()));
    // SMPL's T-pose arms turned down about the body's forward axis: the left
    // (along +x) by -90 degrees, the right (along -x) by +90; palms in, thumbs forward.
    return {facing, facing * Eigen::Quaternionf(Eigen::AngleAxisf(-pi_v<float> / 2, Eigen::Vector3f::UnitZ())),
            facing * Eigen::Quaternionf(Eigen::AngleAxisf(pi_v<float> / 2, Eigen::Vector3f::UnitZ())), facing};
}

float heading_from_hands(const Eigen::Vector3f& left, const Eigen::Vector3f& right)
{
    Eigen::Vector3f across = left - right;
    across.y() = 0.0f;
    const Eigen::Vector3f forward = across.normalized().cross(Eigen::Vector3f::UnitY());
    return std::atan2(forward.x(), forward.z());
}

std::array<Eigen::Quaternionf, kTrackerRoleCount> standing_joints(float yaw)
{
    std::array<Eigen::Quaternionf, kTrackerRoleCount> joints = arms_down_frames(yaw);
    joints[0] = (joints[0] * kStandingHead).normalized();
    joints[1] = (joints[1] * kStandingLeftWrist).normalized();
    joints[2] = (joints[2] * kStandingRightWrist).normalized();
    return joints;
}

void Calibration::apply_to(InputCalibration& input) const
{
    move_joints(input, offsets);  // before the turn: the offsets are in the configured joints' frames
    for (int r = 0; r < kTrackerRoleCount; ++r)
        input.offsets[r].orientation = (input.offsets[r].orientation * turns[r]).normalized();
    input.height = height;
}

std::string Calibration::describe() const
{
    char text[64];
    std::snprintf(text, sizeof text, "height %.2f m, floor %.2f m", height, floor_height);
    std::string out = text;
    // "; turned head 12, left_hand 20 deg": one figure per role in `mask`.
    const auto list = [&](std::uint8_t mask, const char* what, const char* unit, int decimals, auto value) {
        if (!mask) return;
        out += std::string("; ") + what;
        const char* separator = " ";
        for (int r = 0; r < kTrackerRoleCount; ++r) {
            if (!(mask & role_bit(r))) continue;
            std::snprintf(text, sizeof text, "%s%s %.*f", separator, role_name(r).c_str(), decimals, value(r));
            out += text;
            separator = ", ";
        }
        out += std::string(" ") + unit;
    };
    list(measured_mask, "turned", "deg", 0, [&](int r) { return degrees(Eigen::AngleAxisf(turns[r]).angle()); });
    list(offset_mask, "moved", "cm", 1, [&](int r) { return offsets[r].norm() * 100.0f; });
    out += offset_mask ? " (standing and second pose)" : " (standing)";
    return out;
}

namespace {

// The roles a capture measures: the head and hands, and a pelvis tracker when there is one.
Result<std::uint8_t> capture_roles(const InputCalibration& configured)
{
    if ((configured.configured_mask & kStanceRoles) != kStanceRoles)
        return Error{"calibration needs the head and both hands tracked; this configuration does not feed them all"};
    return static_cast<std::uint8_t>(configured.configured_mask & kAllRoles);
}

// Each step's joints (world, metres), placed as the loop places them; the
// steps with every `needed` role tracked. `what`: the capture, for people.
Result<std::vector<PlacedTrackers>> placed_steps(CalibrationCapture samples, const InputCalibration& configured,
                                                 std::uint8_t needed, const std::string& what)
{
    const InputStage stage(configured);
    std::vector<PlacedTrackers> steps;
    std::array<int, kTrackerRoleCount> tracked_steps{};
    for (const auto& step : samples) {
        TrackerInput input;
        PlacedTrackers placed;
        stage.apply(step, input, placed);
        for (int r = 0; r < kTrackerRoleCount; ++r) tracked_steps[r] += input.valid(r);
        if ((input.valid_mask & needed) == needed) steps.push_back(placed);
    }
    for (int r = 0; r < kTrackerRoleCount; ++r)
        if ((needed & role_bit(r)) && tracked_steps[r] < kMinTrackedShare * static_cast<float>(samples.size()))
            return Error{"the " + role_name(r) + " tracker was lost for " +
                         std::to_string(samples.empty() ? 100 : 100 - 100 * tracked_steps[r] / samples.size()) +
                         " % of " + what + ": keep every tracker tracked and try again"};
    if (steps.empty()) return Error{"no steps in " + what + ": hold the pose for the whole capture and try again"};
    return steps;
}

// `heading`, when given: which way the body faced (heading_from_hands).
Result<Calibration> calibrate_standing(CalibrationCapture samples, const InputCalibration& configured,
                                       const CalibrationRequest& request, float* heading = nullptr)
{
    const Result<std::uint8_t> roles = capture_roles(configured);
    if (!roles) return roles.error();
    const std::uint8_t measured = *roles;
    const Result<std::vector<PlacedTrackers>> placed = placed_steps(samples, configured, measured, "the capture");
    if (!placed) return placed.error();
    const std::vector<PlacedTrackers>& steps = *placed;
    std::array<Mean, kTrackerRoleCount> mean;
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        if (!(measured & role_bit(r))) continue;
        Eigen::Vector4f sum = Eigen::Vector4f::Zero();
        const Eigen::Quaternionf& reference = steps.front().joints[r].orientation;
        for (const PlacedTrackers& step : steps) {
            mean[r].position += step.joints[r].position;
            const Eigen::Quaternionf& q = step.joints[r].orientation;
            sum += (q.dot(reference) < 0 ? -1.0f : 1.0f) * q.coeffs();  // one hemisphere
        }
        mean[r].position /= static_cast<float>(steps.size());
        mean[r].orientation = Eigen::Quaternionf(sum.normalized());
        float drift = 0.0f, wobble = 0.0f;
        for (const PlacedTrackers& step : steps) {
            drift = std::max(drift, (step.joints[r].position - mean[r].position).norm());
            wobble = std::max(wobble, step.joints[r].orientation.angularDistance(mean[r].orientation));
        }
        if (drift > kMaxDriftM || wobble > kMaxWobbleRad)
            return Error{"you moved: the " + std::string(kTrackerRoleNames[r]) + " tracker moved " +
                         centimetres(drift) + " and turned " + std::to_string(std::lround(degrees(wobble))) +
                         " deg; stand still for the whole capture and try again"};
    }

    const auto head = static_cast<int>(TrackerRole::Head), left = static_cast<int>(TrackerRole::LeftHand),
               right = static_cast<int>(TrackerRole::RightHand);
    Calibration calibration;
    calibration.measured_mask = measured;
    const float head_height = mean[head].position.y();
    if (request.height) {
        calibration.height = *request.height;
        calibration.floor_height = head_height - head_joint_share() * *request.height;
        if (std::abs(calibration.floor_height) > kMaxFloorM)
            return Error{"the floor would be at " + std::to_string(calibration.floor_height) +
                         " m: is the height right, and the head tracker's offset?"};
    } else {
        calibration.floor_height = request.floor_height;
        calibration.height = (head_height - request.floor_height) / head_joint_share();
    }
    if (!(calibration.height >= kMinHeightM && calibration.height <= kMaxHeightM)) {
        // Three decimals: 0.999 m must not read as the 1.00 the range allows.
        char text[48];
        std::snprintf(text, sizeof text, "%.3f m", calibration.height);
        if (request.height)
            return Error{std::string("a height of ") + text + " is not plausible (1.0-2.3 m): give yours in metres"};
        std::snprintf(text + std::strlen(text), sizeof text - std::strlen(text), " above a floor at %.2f m",
                      calibration.floor_height);
        return Error{std::string("a height of ") + text +
                     " is not plausible (1.0-2.3 m): is the floor right? Give the height instead (--height)"};
    }
    for (int hand : {left, right}) {
        const float share = (mean[hand].position.y() - calibration.floor_height) / calibration.height;
        if (std::abs(share - kHangingWristShare) > kHangingWristTolerance)
            return Error{"the " + std::string(kTrackerRoleNames[hand]) + " was " +
                         centimetres(mean[hand].position.y() - calibration.floor_height) +
                         " above the floor, not hanging at the side: stand with the arms down and try again"};
    }
    Eigen::Vector3f across = mean[left].position - mean[right].position;  // toward the subject's left
    across.y() = 0.0f;
    const float apart = across.norm();
    if (apart < kMinHandsApartM || apart > kMaxHandsApartM)
        return Error{"the hands were " + centimetres(apart) +
                     " apart: hold them at your sides, by the hips, and try again"};
    const float facing = heading_from_hands(mean[left].position, mean[right].position);
    if (heading) *heading = facing;
    const std::array<Eigen::Quaternionf, kTrackerRoleCount> stance = standing_joints(facing);
    for (int r = 0; r < kTrackerRoleCount; ++r)
        if (measured & role_bit(r)) calibration.turns[r] = (mean[r].orientation.conjugate() * stance[r]).normalized();
    return calibration;
}

}  // namespace

Result<PivotOffsets> measure_pivot_offsets(CalibrationCapture samples, const InputCalibration& configured,
                                           const PivotBody& body)
{
    const Result<std::uint8_t> roles = capture_roles(configured);
    if (!roles) return roles.error();
    const Result<std::vector<PlacedTrackers>> placed = placed_steps(samples, configured, *roles, "the second pose");
    if (!placed) return placed.error();
    const std::vector<PlacedTrackers>& steps = *placed;
    const double count = static_cast<double>(steps.size());
    PivotOffsets result;
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        if (!(*roles & role_bit(r))) continue;
        const PivotAsk& ask = kPivotAsks[static_cast<std::size_t>(r)];
        // p_i + R_i o = c for all i: with c the mean of p_i + R_i o, o minimises
        // sum |(p_i - mean p) + (R_i - mean R) o|^2.
        std::vector<Eigen::Vector3d> positions;
        std::vector<Eigen::Matrix3d> rotations;
        Eigen::Vector3d mean_position = Eigen::Vector3d::Zero();
        Eigen::Matrix3d mean_rotation = Eigen::Matrix3d::Zero();
        for (const PlacedTrackers& step : steps) {
            positions.push_back(step.joints[r].position.cast<double>());
            rotations.push_back(step.joints[r].orientation.toRotationMatrix().cast<double>());
            mean_position += positions.back() / count;
            mean_rotation += rotations.back() / count;
        }
        // Each step's joint, from where the mean puts it: (p_i - mean p) + (R_i - mean R) o.
        for (std::size_t i = 0; i < steps.size(); ++i) {
            positions[i] -= mean_position;
            rotations[i] -= mean_rotation;
        }
        Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
        Eigen::Vector3d right_side = Eigen::Vector3d::Zero();
        for (std::size_t i = 0; i < steps.size(); ++i) {
            normal += rotations[i].transpose() * rotations[i] / count;
            right_side -= rotations[i].transpose() * positions[i] / count;
        }
        // The smallest eigenvalue: the mean square turn about the axes of the
        // direction seen least (none about one axis leaves the offset along it unseen).
        const double weakest = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(normal).eigenvalues()(0);
        if (!(weakest >= double(kMinPivotTurnRad) * kMinPivotTurnRad))
            return Error{"in the second pose, the " + role_name(r) + " tracker turned " +
                         std::to_string(std::lround(degrees(static_cast<float>(std::sqrt(std::max(weakest, 0.0)))))) +
                         " deg about a second axis, under the " +
                         std::to_string(std::lround(degrees(kMinPivotTurnRad))) + " it needs: " + ask.turn +
                         " more widely, and try again"};
        const Eigen::Vector3d offset = normal.ldlt().solve(right_side);
        double wander = 0.0;
        for (std::size_t i = 0; i < steps.size(); ++i)
            wander += (positions[i] + rotations[i] * offset).squaredNorm() / count;
        wander = std::sqrt(wander);
        if (!(wander <= kMaxPivotWanderM))
            return Error{"you moved: in the second pose, the " + role_name(r) + " joint wandered " +
                         centimetres(static_cast<float>(wander)) + " as its tracker turned; " + ask.turn + ", " +
                         ask.keep_still + ", and try again"};
        result.offsets[r] = offset.cast<float>();
        if (r == static_cast<int>(TrackerRole::Head)) {
            // Part of each turn is the neck's, so the headset turned about a point
            // that share of the way from the head joint to the neck: the joint is above it.
            const Eigen::Vector3f neck_to_head = Eigen::AngleAxisf(body.heading, Eigen::Vector3f::UnitY()) *
                                                 neck_to_head_rest() * (body.height / Skeleton::kMeanShapeHeight);
            const Eigen::Vector3f lift(kNeckShareOfTurn * neck_to_head.x(), kNeckShareOfNod * neck_to_head.y(),
                                       kNeckShareOfTurn * neck_to_head.z());
            const Eigen::JacobiSVD<Eigen::Matrix3d> nearest(mean_rotation, Eigen::ComputeFullU | Eigen::ComputeFullV);
            const Eigen::Matrix3d mean_turn = nearest.matrixU() * nearest.matrixV().transpose();
            result.offsets[r] += (mean_turn.transpose() * lift.cast<double>()).cast<float>();
        }
        if (!(result.offsets[r].norm() <= kMaxPivotOffsetM))
            return Error{"in the second pose, the " + role_name(r) + " tracker turned about a point " +
                         centimetres(result.offsets[r].norm()) +
                         " from where the configuration puts its joint: is it worn as configured? Then " + ask.turn +
                         ", " + ask.keep_still + ", and try again"};
        result.measured_mask |= role_bit(r);
    }
    return result;
}

Result<Calibration> calibrate(CalibrationCapture standing, CalibrationCapture pivot, const InputCalibration& configured,
                              const CalibrationRequest& request)
{
    float heading = 0.0f;
    // Standing first, as reliad refuses it: its heading and height place the neck for the second pose.
    const Result<Calibration> first = calibrate_standing(standing, configured, request, &heading);
    if (!first || pivot.empty()) return first;
    const Result<PivotOffsets> pivots = measure_pivot_offsets(pivot, configured, {heading, first->height});
    if (!pivots) return pivots.error();
    // The standing capture with the joints where the second pose found them.
    InputCalibration moved = configured;
    move_joints(moved, pivots->offsets);
    Result<Calibration> calibration = calibrate_standing(standing, moved, request);
    if (!calibration) return calibration;
    calibration->offsets = pivots->offsets;
    calibration->offset_mask = pivots->measured_mask;
    return calibration;
}

}  // namespace relia::model
