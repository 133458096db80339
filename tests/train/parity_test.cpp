// SPDX-License-Identifier: Apache-2.0
// The Eigen animator and the libtorch network are one model: over a 300-frame
// sequence with tracker losses they must agree to 1e-4, the contact head too.
#include "relia/model/animator.hpp"
#include "relia/model/features.hpp"
#include "relia/replay/loss.hpp"
#include "relia/train/torch_network.hpp"

#include <gtest/gtest.h>

using namespace relia;

namespace {

// 300 frames of a body turning and walking, with instantaneous losses.
std::vector<model::TrackerInput> tracker_stream(int trackers)
{
    const Skeleton skeleton;
    replay::LossInjector loss({replay::LossSpec::Kind::Instantaneous, 0.3, 0, 80}, 9);
    std::vector<model::TrackerInput> stream;
    for (int f = 0; f < 300; ++f) {
        LocalPose pose = LocalPose::rest(Eigen::Vector3f(0.3f * std::sin(f * 0.02f), 0.95f, 0.01f * f));
        pose.rotations[0] = Eigen::Quaternionf(Eigen::AngleAxisf(0.01f * f, Eigen::Vector3f::UnitY()));
        pose.rotations[16] =
            Eigen::Quaternionf(Eigen::AngleAxisf(-1.0f + 0.5f * std::sin(f * 0.05f), Eigen::Vector3f::UnitZ()));
        pose.rotations[19] =
            Eigen::Quaternionf(Eigen::AngleAxisf(0.8f * std::sin(f * 0.07f), Eigen::Vector3f::UnitY()));
        pose.rotations[15] =
            Eigen::Quaternionf(Eigen::AngleAxisf(0.3f * std::sin(f * 0.03f), Eigen::Vector3f::UnitX()));
        const GlobalPose g = skeleton.forward(pose);
        model::TrackerInput in;
        const std::uint8_t lost = f > 120 && f < 160 ? 0x0F : loss.next_lost_mask();  // and a prolonged gap
        for (int r = 0; r < trackers; ++r) {
            in.poses[r] = g.joint(kTrackerJoint[r]);
            if (!(lost & role_bit(r))) in.valid_mask |= role_bit(r);
        }
        stream.push_back(in);
    }
    return stream;
}

}  // namespace

// Every config on every kernel path (relia/model/kernels.hpp); a path this CPU lacks is skipped.
class Parity : public ::testing::TestWithParam<std::tuple<const char*, model::KernelPath>> {};

TEST_P(Parity, EigenStepMatchesTorchForward)
{
    const auto [name, path] = GetParam();
    if (!model::kernel_path_supported(path)) GTEST_SKIP() << "this CPU cannot run " << model::kernel_path_name(path);
    const model::NetworkConfig config = *model::find_config(name);
    torch::manual_seed(3);
    const train::TorchNetwork net(config, /*contact_head=*/true);
    const model::Weights weights = net.to_weights();
    const auto stream = tracker_stream(static_cast<int>(config.trackers));
    const int length = static_cast<int>(stream.size());

    // The torch side gets the features the animator's FeatureBuilder makes.
    const int features = model::feature_count(static_cast<int>(config.trackers));
    std::vector<float> f(length * features), rot(length * 9), origin(length * 3);
    model::FeatureBuilder builder(static_cast<int>(config.trackers));
    for (int t = 0; t < length; ++t) {
        model::CanonicalFrame frame;
        builder.push(stream[t], f.data() + t * features, frame);
        Eigen::Map<Eigen::Matrix<float, 3, 3, Eigen::RowMajor>>(rot.data() + t * 9) = frame.rotation();
        Eigen::Map<Eigen::Vector3f>(origin.data() + t * 3) = frame.origin;
    }
    torch::NoGradGuard no_grad;
    const train::SequenceOutput out = net.forward({torch::from_blob(f.data(), {1, length, features}).clone(),
                                                   torch::from_blob(rot.data(), {1, length, 3, 3}).clone(),
                                                   torch::from_blob(origin.data(), {1, length, 3}).clone()});

    model::Animator animator(weights, {path});
    animator.set_corrections(false);  // the network's own output; the corrections come after it
    ASSERT_TRUE(animator.has_contact_head());
    double worst_rotation = 0, worst_position = 0, worst_contact = 0;
    for (int t = 0; t < length; ++t) {
        animator.step(stream[t]);
        ASSERT_TRUE(animator.pose().contact_learned);
        for (int side = 0; side < 2; ++side)
            worst_contact = std::max(worst_contact, std::abs(double(animator.pose().contact_probability[side]) -
                                                             torch::sigmoid(out.contact[0][t][side]).item<double>()));
        const Eigen::Matrix3f frame_rotation =
            Eigen::Map<Eigen::Matrix<float, 3, 3, Eigen::RowMajor>>(rot.data() + t * 9);
        for (int j = 0; j < kJointCount; ++j) {
            const auto r = out.rotations[0][t][j];
            const auto p = out.positions[0][t][j];
            Eigen::Matrix3f torch_rotation;
            for (int a = 0; a < 3; ++a)
                for (int b = 0; b < 3; ++b) torch_rotation(a, b) = r[a][b].item<float>();
            const Eigen::Vector3f torch_position(p[0].item<float>(), p[1].item<float>(), p[2].item<float>());
            // The animator reports the world; the network its canonical frame.
            Eigen::Matrix3f eigen_rotation = animator.pose().local_rotations[j].toRotationMatrix();
            if (j == 0) eigen_rotation = frame_rotation.transpose() * eigen_rotation;
            const Eigen::Vector3f eigen_position = animator.decoded().row(j).tail<3>().transpose();
            worst_rotation = std::max(worst_rotation, double((eigen_rotation - torch_rotation).cwiseAbs().maxCoeff()));
            worst_position = std::max(worst_position, double((eigen_position - torch_position).cwiseAbs().maxCoeff()));
        }
    }
    EXPECT_LT(worst_rotation, 1e-4) << config.name << " on " << model::kernel_path_name(path);
    EXPECT_LT(worst_position, 1e-4) << config.name << " on " << model::kernel_path_name(path);
    EXPECT_LT(worst_contact, 1e-4) << config.name << " on " << model::kernel_path_name(path);
    RecordProperty("worst_rotation", std::to_string(worst_rotation));
    RecordProperty("worst_position", std::to_string(worst_position));
}

INSTANTIATE_TEST_SUITE_P(Configs, Parity,
                         ::testing::Combine(::testing::Values("tiny", "default", "default-pelvis", "paper"),
                                            ::testing::ValuesIn(model::kKernelPaths)),
                         [](const auto& info) {
                             std::string name = std::get<0>(info.param);
                             std::erase(name, '-');
                             return name + "_" + std::string(model::kernel_path_name(std::get<1>(info.param)));
                         });
