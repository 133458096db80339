// SPDX-License-Identifier: Apache-2.0
#include "relia/data/amass.hpp"

#include "relia/core/rotations.hpp"
#include "relia/data/npz.hpp"

#include <cmath>

namespace relia::data {

using replay::kModelFrameRate;
using replay::Recording;
using replay::resample;

namespace {

std::string shape_text(const std::vector<std::size_t>& shape)
{
    std::string text = "(";
    for (std::size_t i = 0; i < shape.size(); ++i) text += (i ? ", " : "") + std::to_string(shape[i]);
    return text + (shape.size() == 1 ? ",)" : ")");
}

}  // namespace

Eigen::Matrix3d amass_to_project_frame()
{
    Eigen::Matrix3d m;
    m << 1, 0, 0,  //
        0, 0, 1,   //
        0, -1, 0;
    return m;
}

Result<Recording> import_amass(const std::filesystem::path& npz, double frame_rate)
{
    auto arrays = read_npz(npz);
    if (!arrays) return arrays.error();
    const std::string file = npz.string();
    const auto find = [&](std::string_view key) -> const NpyArray* {
        const auto it = arrays->arrays.find(std::string(key));
        return it == arrays->arrays.end() ? nullptr : &it->second;
    };
    for (const char* key : {"poses", "trans", "mocap_framerate"})
        if (const auto it = arrays->set_aside.find(key); it != arrays->set_aside.end())
            return Error{file + ": field " + key + " cannot be read: " + it->second};
    const NpyArray* poses = find("poses");
    const NpyArray* trans = find("trans");
    const NpyArray* rate = find("mocap_framerate");
    if (!rate) rate = find("mocap_frame_rate");  // the SMPL-X releases spell it so
    if (!poses || !trans || !rate)
        return Error{file + ": not an AMASS motion file: needs the arrays poses, trans and mocap_framerate"};
    constexpr std::size_t kBodyValues = 3 * kJointCount;
    if (poses->shape.size() != 2 || poses->shape[1] < kBodyValues)
        return Error{file + ": field poses: expected shape (N, >= 66) (22 joints x axis-angle), got " +
                     shape_text(poses->shape)};
    const std::size_t n = poses->shape[0];
    if (n == 0) return Error{file + ": field poses: no frames"};
    if (trans->shape.size() != 2 || trans->shape[0] != n || trans->shape[1] != 3)
        return Error{file + ": field trans: expected shape (" + std::to_string(n) + ", 3), got " +
                     shape_text(trans->shape)};
    if (rate->values.size() != 1 || !replay::sane_frame_rate(rate->values[0]))
        return Error{file + ": field mocap_framerate: expected a rate from 1 to 1000 Hz, got " +
                     (rate->values.empty() ? std::string("nothing") : std::to_string(rate->values[0]))};

    const Eigen::Matrix3d to_project = amass_to_project_frame();
    const Eigen::Quaterniond to_project_q(to_project);
    // SMPL places the pelvis at trans + J0 (J0 not rotated by the root orientation).
    const Eigen::Vector3d j0(-0.001795, -0.223333, 0.028219);
    Recording rec;
    rec.frame_rate = rate->values[0];
    rec.provenance = "AMASS " + npz.filename().string();
    rec.licence = "AMASS licence (non-commercial research use; see amass.is.tue.mpg.de)";
    rec.frames.resize(n);
    const std::size_t stride = poses->shape[1];
    for (std::size_t f = 0; f < n; ++f) {
        LocalPose& pose = rec.frames[f];
        for (int j = 0; j < kJointCount; ++j) {
            const double* v = &poses->values[f * stride + 3 * j];
            const Eigen::Vector3d rotvec(v[0], v[1], v[2]);
            if (!rotvec.allFinite())
                return Error{file + ": field poses, frame " + std::to_string(f) + ", joint " +
                             std::string(kJointNames[j]) + ": NaN or Inf"};
            Eigen::Quaterniond q = quaternion_from_axis_angle(rotvec);
            if (j == 0) q = to_project_q * q;
            pose.rotations[j] = q.cast<float>().normalized();
        }
        const Eigen::Vector3d t(trans->values[3 * f], trans->values[3 * f + 1], trans->values[3 * f + 2]);
        if (!t.allFinite()) return Error{file + ": field trans, frame " + std::to_string(f) + ": NaN or Inf"};
        pose.root_position = (to_project * (t + j0)).cast<float>();
    }
    if (std::abs(rec.frame_rate - frame_rate) < 1e-9) return rec;
    return resample(rec, frame_rate);
}

}  // namespace relia::data
