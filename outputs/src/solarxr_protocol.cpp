// SPDX-License-Identifier: Apache-2.0
#include "solarxr_protocol.hpp"

#include "all_generated.h"

#include <cmath>
#include <cstring>

namespace relia::outputs::solarxr {
namespace {

namespace fb = solarxr_protocol;
using fb::datatypes::BodyPart;

// A bone end: an SMPL joint, or one of these.
constexpr int kHipsMidpoint = -2;      // between the hip joints
constexpr int kBeyondWrist = -3;       // the hand's tip: a hand length from the wrist, along its own frame
constexpr int kHeadset = -4;           // the headset's view pose, kEyesInHeadJoint from the head joint
constexpr float kHandLengthM = 0.09f;  // SMPL-22 ends at the wrist; a mean hand, scaled with the body

// How a bone's rotation_g is made from its SMPL joint's global rotation G
// (docs/outputs.md, "SMPL-22 joints as SolarXR bones"); F is SMPL's frame
// turned to face -z, as SolarXR's identity does.
enum class Shape : std::uint8_t {
    // G F: identity when standing, the joint's own turn. The head alone: it
    // must nod with the headset. As SlimeVR-Server's HEAD bone (HumanSkeleton.kt,
    // updateHeadTransforms: the head bone's position and rotation are the head
    // tracker's), it starts at the headset and is as long as from there to the
    // head joint; its tail, a length below the headset in its own frame, is
    // near the head joint, not on it (it lies 9 cm behind the eyes).
    OwnTurn,
    // G F A, A turning "tail down" onto the bone's rest direction: the joint
    // turns the segment to its child, so the tail is exact (limbs, hips).
    AlongRest,
    // The spine hangs from the head in SolarXR but from the pelvis in SMPL,
    // so the segment below a spine joint is turned by the joint below: G F A
    // swung, by the least rotation, onto where the tail is. Exact tails; the
    // twist about the bone stays the joint's own.
    SwungToTail,
    // Along the foot and horizontal in the rest pose, as SlimeVR's foot and
    // the driver's T-pose lay it (forward, -z): G F Rx(90). Its tail is
    // above the ball of the foot, which is 5-6 cm lower than the ankle.
    Horizontal,
};

struct BoneSpec {
    BodyPart part;
    int head, tail, rotation_joint;
    Shape shape;
};

using namespace joints;
// Each bone's head sits at the SMPL joint of the OpenXR joint the driver maps it to, and turns with that joint.
constexpr std::array<BoneSpec, kBoneCount> kBones = {{
    {BodyPart::HEAD, kHeadset, kHead, kHead, Shape::OwnTurn},
    {BodyPart::NECK, kNeck, kSpine3, kNeck, Shape::SwungToTail},
    {BodyPart::UPPER_CHEST, kSpine3, kSpine2, kSpine3, Shape::SwungToTail},
    {BodyPart::CHEST, kSpine2, kSpine1, kSpine2, Shape::SwungToTail},
    {BodyPart::WAIST, kSpine1, kPelvis, kSpine1, Shape::SwungToTail},
    {BodyPart::HIP, kPelvis, kHipsMidpoint, kPelvis, Shape::AlongRest},
    {BodyPart::LEFT_HIP, kHipsMidpoint, kLeftHip, kPelvis, Shape::AlongRest},
    {BodyPart::RIGHT_HIP, kHipsMidpoint, kRightHip, kPelvis, Shape::AlongRest},
    {BodyPart::LEFT_UPPER_LEG, kLeftHip, kLeftKnee, kLeftHip, Shape::AlongRest},
    {BodyPart::RIGHT_UPPER_LEG, kRightHip, kRightKnee, kRightHip, Shape::AlongRest},
    {BodyPart::LEFT_LOWER_LEG, kLeftKnee, kLeftAnkle, kLeftKnee, Shape::AlongRest},
    {BodyPart::RIGHT_LOWER_LEG, kRightKnee, kRightAnkle, kRightKnee, Shape::AlongRest},
    {BodyPart::LEFT_FOOT, kLeftAnkle, kLeftFoot, kLeftAnkle, Shape::Horizontal},
    {BodyPart::RIGHT_FOOT, kRightAnkle, kRightFoot, kRightAnkle, Shape::Horizontal},
    {BodyPart::LEFT_SHOULDER, kLeftCollar, kLeftShoulder, kLeftCollar, Shape::AlongRest},
    {BodyPart::RIGHT_SHOULDER, kRightCollar, kRightShoulder, kRightCollar, Shape::AlongRest},
    {BodyPart::LEFT_UPPER_ARM, kLeftShoulder, kLeftElbow, kLeftShoulder, Shape::AlongRest},
    {BodyPart::RIGHT_UPPER_ARM, kRightShoulder, kRightElbow, kRightShoulder, Shape::AlongRest},
    {BodyPart::LEFT_LOWER_ARM, kLeftElbow, kLeftWrist, kLeftElbow, Shape::AlongRest},
    {BodyPart::RIGHT_LOWER_ARM, kRightElbow, kRightWrist, kRightElbow, Shape::AlongRest},
    {BodyPart::LEFT_HAND, kLeftWrist, kBeyondWrist, kLeftWrist, Shape::AlongRest},
    {BodyPart::RIGHT_HAND, kRightWrist, kBeyondWrist, kRightWrist, Shape::AlongRest},
}};

struct TrackerSpec {
    BodyPart part;
    const char* name;
    int position_joint, rotation_joint;
};
// The body parts the driver's enable mask can switch on (its settings
// toggles waist, chest, feet, knees, elbows); knees and elbows carry the
// rotation of the thigh and upper arm they end, as SlimeVR's do.
constexpr std::array<TrackerSpec, kTrackerCount> kTrackers = {{
    {BodyPart::HIP, "Relia hip", kPelvis, kPelvis},
    {BodyPart::UPPER_CHEST, "Relia chest", kSpine3, kSpine3},
    {BodyPart::LEFT_FOOT, "Relia left foot", kLeftAnkle, kLeftAnkle},
    {BodyPart::RIGHT_FOOT, "Relia right foot", kRightAnkle, kRightAnkle},
    {BodyPart::LEFT_UPPER_LEG, "Relia left knee", kLeftKnee, kLeftHip},
    {BodyPart::RIGHT_UPPER_LEG, "Relia right knee", kRightKnee, kRightHip},
    {BodyPart::LEFT_UPPER_ARM, "Relia left elbow", kLeftElbow, kLeftShoulder},
    {BodyPart::RIGHT_UPPER_ARM, "Relia right elbow", kRightElbow, kRightShoulder},
}};

// SMPL's body frame faces +z, SolarXR's identity faces -z: a half turn about y.
const Eigen::Quaternionf kFaceMinusZ(0.0f, 0.0f, 1.0f, 0.0f);
const Eigen::Vector3f kTailDown = -Eigen::Vector3f::UnitY();

// The rest direction of the hand, in the wrist's own frame: along the forearm.
Eigen::Vector3f rest_hand_direction(const Skeleton& rest, int wrist)
{
    return (rest.rest_joints()[wrist] - rest.rest_joints()[kParents[wrist]]).normalized();
}

Eigen::Vector3f point(const std::array<Eigen::Vector3f, kJointCount>& joints,
                      const std::array<Eigen::Quaternionf, kJointCount>& global, int which)
{
    if (which == kHipsMidpoint) return 0.5f * (joints[kLeftHip] + joints[kRightHip]);
    if (which == kHeadset) return joints[kHead] + global[kHead] * kEyesInHeadJoint;
    return joints[which];
}

// The bone from head to tail in the rest pose, SMPL's frame; a foot's laid flat.
Eigen::Vector3f rest_bone(const Skeleton& rest, const BoneSpec& spec)
{
    if (spec.tail == kBeyondWrist) return kHandLengthM * rest.scale() * rest_hand_direction(rest, spec.head);
    std::array<Eigen::Quaternionf, kJointCount> upright;
    upright.fill(Eigen::Quaternionf::Identity());
    Eigen::Vector3f bone =
        point(rest.rest_joints(), upright, spec.tail) - point(rest.rest_joints(), upright, spec.head);
    if (spec.shape == Shape::Horizontal) bone.y() = 0.0f;
    return bone;
}

}  // namespace

BodyMapper::BodyMapper(float height)
{
    const Skeleton rest = Skeleton::for_height(height);
    for (int b = 0; b < kBoneCount; ++b) {
        const BoneSpec& spec = kBones[b];
        const Eigen::Vector3f bone = rest_bone(rest, spec);
        lengths_[b] = bone.norm();
        switch (spec.shape) {
            case Shape::OwnTurn: rest_alignment_[b] = Eigen::Quaternionf::Identity(); break;
            case Shape::Horizontal:  // tail down turned forward (SolarXR's -z): 90 degrees about +x
                rest_alignment_[b] = Eigen::Quaternionf::FromTwoVectors(kTailDown, -Eigen::Vector3f::UnitZ());
                break;
            case Shape::AlongRest:
            case Shape::SwungToTail:
                rest_alignment_[b] = Eigen::Quaternionf::FromTwoVectors(kTailDown, kFaceMinusZ * bone.normalized());
                break;
        }
    }
}

void BodyMapper::map(const model::BodyFrame& frame, Body& out) const
{
    const auto& joints = frame.body.positions;
    const auto& global = frame.body.global_rotations;
    for (int b = 0; b < kBoneCount; ++b) {
        const BoneSpec& spec = kBones[b];
        const Eigen::Vector3f head = point(joints, global, spec.head);
        Eigen::Quaternionf rotation = global[spec.rotation_joint] * kFaceMinusZ * rest_alignment_[b];
        if (spec.shape == Shape::SwungToTail) {
            const Eigen::Vector3f to_tail = point(joints, global, spec.tail) - head;
            if (to_tail.squaredNorm() > 1e-12f)
                rotation = Eigen::Quaternionf::FromTwoVectors(rotation * kTailDown, to_tail) * rotation;
        }
        out.bones[b] = {static_cast<std::uint8_t>(spec.part), rotation.normalized(), head, lengths_[b]};
    }
    for (int t = 0; t < kTrackerCount; ++t) {
        const TrackerSpec& spec = kTrackers[t];
        out.trackers[t] = {static_cast<std::uint8_t>(spec.part), spec.name,
                           (global[spec.rotation_joint] * kFaceMinusZ).normalized(), joints[spec.position_joint]};
    }
}

namespace {

fb::datatypes::math::Quat quat(const Eigen::Quaternionf& q) { return {q.x(), q.y(), q.z(), q.w()}; }
fb::datatypes::math::Vec3f vec(const Eigen::Vector3f& v) { return {v.x(), v.y(), v.z()}; }

// The length (counting itself), then the finished buffer.
std::vector<std::uint8_t> framed(const flatbuffers::FlatBufferBuilder& builder)
{
    const std::uint32_t length = static_cast<std::uint32_t>(builder.GetSize() + kLengthBytes);
    std::vector<std::uint8_t> out(kLengthBytes + builder.GetSize());
    for (std::size_t k = 0; k < kLengthBytes; ++k) out[k] = static_cast<std::uint8_t>(length >> (8 * k));
    std::memcpy(out.data() + kLengthBytes, builder.GetBufferPointer(), builder.GetSize());
    return out;
}

}  // namespace

std::vector<std::uint8_t> encode_update(const Body& body)
{
    flatbuffers::FlatBufferBuilder builder(4096);
    std::vector<flatbuffers::Offset<fb::data_feed::Bone>> bones;
    for (const Bone& bone : body.bones) {
        const auto rotation = quat(bone.rotation);
        const auto head = vec(bone.head);
        bones.push_back(
            fb::data_feed::CreateBone(builder, static_cast<BodyPart>(bone.body_part), &rotation, bone.length, &head));
    }
    std::vector<flatbuffers::Offset<fb::data_feed::tracker::TrackerData>> trackers;
    for (int t = 0; t < kTrackerCount; ++t) {
        const Tracker& tracker = body.trackers[t];
        const auto id = fb::datatypes::CreateTrackerId(builder, nullptr, static_cast<std::uint8_t>(t));
        const auto info = fb::data_feed::tracker::CreateTrackerInfo(
            builder, fb::datatypes::hardware_info::ImuType::Other, static_cast<BodyPart>(tracker.body_part), nullptr,
            nullptr, false, true, false, builder.CreateString(tracker.name));
        const auto rotation = quat(tracker.rotation);
        const auto position = vec(tracker.position);
        trackers.push_back(fb::data_feed::tracker::CreateTrackerData(
            builder, id, info, fb::datatypes::TrackerStatus::OK, &rotation, &position));
    }
    const auto update =
        fb::data_feed::CreateDataFeedUpdate(builder, 0, builder.CreateVector(trackers), builder.CreateVector(bones));
    const auto header = fb::data_feed::CreateDataFeedMessageHeader(
        builder, fb::data_feed::DataFeedMessage::DataFeedUpdate, update.Union());
    builder.Finish(fb::CreateMessageBundle(builder, builder.CreateVector(&header, 1)));
    return framed(builder);
}

std::vector<std::uint8_t> encode_settings_response()
{
    flatbuffers::FlatBufferBuilder builder(256);
    // Every tracker Relia sends is on (the driver gates its generic trackers by these).
    const auto toggles =
        fb::rpc::CreateSteamVRTrackersSetting(builder, true, true, false, true, true, true, true, true, true);
    const auto settings = fb::rpc::CreateSettingsResponse(builder, toggles);
    const auto header =
        fb::rpc::CreateRpcMessageHeader(builder, nullptr, fb::rpc::RpcMessage::SettingsResponse, settings.Union());
    builder.Finish(fb::CreateMessageBundle(builder, 0, builder.CreateVector(&header, 1)));
    return framed(builder);
}

Result<Requests> parse_bundle(std::span<const std::uint8_t> body)
{
    flatbuffers::Verifier verifier(body.data(), body.size());
    if (!verifier.VerifyBuffer<fb::MessageBundle>(nullptr)) return Error{"not a SolarXR MessageBundle"};
    const fb::MessageBundle* bundle = flatbuffers::GetRoot<fb::MessageBundle>(body.data());
    Requests requests;
    if (const auto* feeds = bundle->data_feed_msgs())
        for (const auto* header : *feeds) {
            if (header->message_as_PollDataFeed()) requests.poll = true;
            if (const auto* start = header->message_as_StartDataFeed()) {
                requests.start = true;
                if (const auto* configs = start->data_feeds(); configs && configs->size() > 0)
                    requests.min_interval_ms = configs->Get(0)->minimum_time_since_last();
            }
        }
    if (const auto* rpcs = bundle->rpc_msgs())
        for (const auto* header : *rpcs)
            if (header->message_as_SettingsRequest()) requests.settings = true;
    return requests;
}

}  // namespace relia::outputs::solarxr
