#include "relia/daemon/osc_output.hpp"

#include "relia/daemon/unity_frame.hpp"

#include <lo/lo.h>

#include <array>
#include <cmath>
#include <string_view>

namespace relia::daemon {
namespace {

// SMPL-22 joints as Unity HumanBodyBones (vr-outputs.md, section 1): each
// bone's Transform sits at the joint and moves the same segment.
constexpr std::array<const char*, kJointCount> kHumanBodyBones = {
    "Hips",         "LeftUpperLeg",  "RightUpperLeg", "Spine",      "LeftLowerLeg", "RightLowerLeg",
    "Chest",        "LeftFoot",      "RightFoot",     "UpperChest", "LeftToes",     "RightToes",
    "Neck",         "LeftShoulder",  "RightShoulder", "Head",       "LeftUpperArm", "RightUpperArm",
    "LeftLowerArm", "RightLowerArm", "LeftHand",      "RightHand"};

// Two VMC bundles a frame, each under the 1,500 bytes the specification
// asks for: the hips, legs and lower spine, then the upper body.
constexpr std::array<int, 11> kVmcFirstBundle = {0, 1, 2, 4, 5, 7, 8, 10, 11, 3, 6};
constexpr std::array<int, 11> kVmcSecondBundle = {9, 12, 15, 13, 14, 16, 17, 18, 19, 20, 21};

// VRChat's tracker slots (config.hpp, kVrchatTrackerNames): where each sits
// and which segment's rotation it carries (the knees and elbows: the thigh
// and upper arm they end).
struct VrchatSlot {
    int position_joint, rotation_joint;
};
constexpr std::array<VrchatSlot, 8> kVrchatSlots = {{{joints::kPelvis, joints::kPelvis},
                                                     {joints::kLeftAnkle, joints::kLeftAnkle},
                                                     {joints::kRightAnkle, joints::kRightAnkle},
                                                     {joints::kLeftKnee, joints::kLeftHip},
                                                     {joints::kRightKnee, joints::kRightHip},
                                                     {joints::kSpine3, joints::kSpine3},
                                                     {joints::kLeftElbow, joints::kLeftShoulder},
                                                     {joints::kRightElbow, joints::kRightShoulder}}};

Eigen::Quaternionf quaternion(const float (&q)[4]) { return Eigen::Quaternionf(q[3], q[0], q[1], q[2]); }
Eigen::Vector3f vector(const float (&v)[3]) { return Eigen::Vector3f(v[0], v[1], v[2]); }

bool finite_frame(const relia_frame& f)
{
    for (int j = 0; j < kJointCount; ++j)
        if (!quaternion(f.local_rotations[j]).coeffs().allFinite() || !vector(f.positions[j]).allFinite()) return false;
    return vector(f.root_translation).allFinite();
}

void add_floats(lo_message m, const Eigen::Vector3f& v)
{
    for (int k = 0; k < 3; ++k) lo_message_add_float(m, v[k]);
}

void add_quaternion(lo_message m, const Eigen::Quaternionf& q)
{
    for (float c : {q.x(), q.y(), q.z(), q.w()}) lo_message_add_float(m, c);
}

// Owns a bundle and the messages in it.
struct Bundle {
    lo_bundle bundle = lo_bundle_new(LO_TT_IMMEDIATE);
    ~Bundle() { lo_bundle_free_recursive(bundle); }
    lo_message add(const char* address)
    {
        lo_message m = lo_message_new();
        lo_bundle_add_message(bundle, address, m);
        return m;
    }
};

}  // namespace

struct OscOutput::Impl {
    OscOutputConfig config;
    lo_address address = nullptr;
    std::array<Eigen::Vector3f, kJointCount> bone_offsets;  // Unity frame, scaled to the user
    double start_s = 0.0;
    ~Impl()
    {
        if (address) lo_address_free(address);
    }

    // The body's global rotations from the frame's local ones.
    static std::array<Eigen::Quaternionf, kJointCount> globals(const relia_frame& f)
    {
        std::array<Eigen::Quaternionf, kJointCount> g;
        for (int j = 0; j < kJointCount; ++j) {
            const Eigen::Quaternionf local = quaternion(f.local_rotations[j]).normalized();
            g[j] = kParents[j] < 0 ? local : (g[kParents[j]] * local).normalized();
        }
        return g;
    }

    bool send(Bundle& b) { return lo_send_bundle(address, b.bundle) >= 0; }

    bool send_vmc(const relia_frame& f)
    {
        Bundle first, second;
        lo_message_add_float(first.add("/VMC/Ext/T"), static_cast<float>(f.tick_time_ns * 1e-9 - start_s));
        lo_message ok = first.add("/VMC/Ext/OK");
        lo_message_add_int32(ok, 1);                             // a model is loaded: bones follow
        lo_message_add_int32(ok, 3);                             // calibrated
        lo_message_add_int32(ok, 0);                             // normal calibration mode
        lo_message_add_int32(ok, f.confidence >= 1.0f ? 1 : 0);  // tracking OK: every tracker valid
        lo_message root = first.add("/VMC/Ext/Root/Pos");
        lo_message_add_string(root, "root");
        add_floats(root, Eigen::Vector3f::Zero());
        add_quaternion(root, Eigen::Quaternionf::Identity());
        for (const auto& [bundle, bones] : {std::pair{&first, kVmcFirstBundle}, std::pair{&second, kVmcSecondBundle}})
            for (int j : bones) {
                lo_message m = bundle->add("/VMC/Ext/Bone/Pos");
                lo_message_add_string(m, kHumanBodyBones[j]);
                if (j == joints::kPelvis) {  // the body's world pose goes into the hips, the root stays put
                    add_floats(m, unity::world_position(vector(f.root_translation)));
                    add_quaternion(m, unity::bone_rotation(quaternion(f.local_rotations[0]).normalized()));
                } else {
                    add_floats(m, bone_offsets[j]);
                    add_quaternion(m, unity::local_rotation(quaternion(f.local_rotations[j]).normalized()));
                }
            }
        return send(first) && send(second);
    }

    bool send_vrchat(const relia_frame& f)
    {
        const auto g = globals(f);
        Bundle b;
        static constexpr std::array<const char*, 8> kPositions = {
            "/tracking/trackers/1/position", "/tracking/trackers/2/position", "/tracking/trackers/3/position",
            "/tracking/trackers/4/position", "/tracking/trackers/5/position", "/tracking/trackers/6/position",
            "/tracking/trackers/7/position", "/tracking/trackers/8/position"};
        static constexpr std::array<const char*, 8> kRotations = {
            "/tracking/trackers/1/rotation", "/tracking/trackers/2/rotation", "/tracking/trackers/3/rotation",
            "/tracking/trackers/4/rotation", "/tracking/trackers/5/rotation", "/tracking/trackers/6/rotation",
            "/tracking/trackers/7/rotation", "/tracking/trackers/8/rotation"};
        for (std::size_t slot = 0; slot < kVrchatSlots.size(); ++slot) {
            if (!(config.vrchat_trackers & (1u << slot))) continue;
            add_floats(b.add(kPositions[slot]),
                       unity::world_position(vector(f.positions[kVrchatSlots[slot].position_joint])));
            add_floats(b.add(kRotations[slot]),
                       unity::euler_degrees(unity::bone_rotation(g[kVrchatSlots[slot].rotation_joint])));
        }
        if (config.head_position)
            add_floats(b.add("/tracking/trackers/head/position"),
                       unity::world_position(vector(f.positions[joints::kHead])));
        if (config.head_yaw) {
            const float yaw = unity::euler_degrees(unity::bone_rotation(g[joints::kHead])).y();
            add_floats(b.add("/tracking/trackers/head/rotation"), Eigen::Vector3f(0.0f, yaw, 0.0f));
        }
        return send(b);
    }
};

OscOutput::OscOutput(std::unique_ptr<Impl> impl) : impl_(std::move(impl))
{
    thread_ = std::thread([this] { run(); });
}

Result<std::unique_ptr<OscOutput>> OscOutput::open(const OscOutputConfig& config, float height)
{
    auto impl = std::make_unique<Impl>();
    impl->config = config;
    const std::string port = std::to_string(config.port);
    impl->address = lo_address_new(config.host.c_str(), port.c_str());
    const char* what = config.protocol == OscOutputConfig::Protocol::Vmc ? "outputs.vmc" : "outputs.vrchat";
    if (!impl->address)
        return Error{std::string(what) + ": cannot resolve " + config.host + ":" + port + " (check host and port)"};
    const Skeleton skeleton;
    const float scale = height / Skeleton::kMeanShapeHeight;
    for (int j = 0; j < kJointCount; ++j) impl->bone_offsets[j] = unity::bone_offset(skeleton.bone_offset(j) * scale);
    return std::unique_ptr<OscOutput>(new OscOutput(std::move(impl)));
}

OscOutput::~OscOutput()
{
    stop_.store(true);
    offered_.fetch_add(1, std::memory_order_release);
    offered_.notify_one();
    if (thread_.joinable()) thread_.join();
}

void OscOutput::offer(const relia_frame& frame)
{
    if (ticks_++ % static_cast<std::uint64_t>(impl_->config.every) != 0) return;
    latest_.publish(frame);
    offered_.fetch_add(1, std::memory_order_release);
    offered_.notify_one();
}

void OscOutput::run()
{
    std::uint64_t seen = 0;
    relia_frame frame{};
    bool first = true;
    while (true) {
        offered_.wait(seen, std::memory_order_acquire);
        if (stop_.load()) return;
        const std::uint64_t now = offered_.load(std::memory_order_acquire);
        if (now - seen > 1) skipped_.fetch_add(now - seen - 1, std::memory_order_relaxed);
        seen = now;
        if (!latest_.take(frame)) continue;
        if (first) {
            impl_->start_s = frame.tick_time_ns * 1e-9;
            first = false;
        }
        const bool vmc = impl_->config.protocol == OscOutputConfig::Protocol::Vmc;
        const bool sent = finite_frame(frame) && (vmc ? impl_->send_vmc(frame) : impl_->send_vrchat(frame));
        (sent ? sent_ : failed_).fetch_add(1, std::memory_order_relaxed);
    }
}

OscOutput::Counts OscOutput::counts() const
{
    return {sent_.load(std::memory_order_relaxed), skipped_.load(std::memory_order_relaxed),
            failed_.load(std::memory_order_relaxed)};
}

std::string_view OscOutput::name() const
{
    return impl_->config.protocol == OscOutputConfig::Protocol::Vmc ? "vmc" : "vrchat";
}

std::string OscOutput::describe() const
{
    const Counts c = counts();
    const bool vmc = impl_->config.protocol == OscOutputConfig::Protocol::Vmc;
    return std::string(vmc ? "vmc" : "vrchat") + " to " + impl_->config.host + ":" +
           std::to_string(impl_->config.port) + ": " + std::to_string(c.sent) + " sent, " + std::to_string(c.skipped) +
           " skipped, " + std::to_string(c.failed) + " failed";
}

}  // namespace relia::daemon
