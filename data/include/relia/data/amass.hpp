// SPDX-License-Identifier: Apache-2.0
// Import of AMASS motion (.npz with `poses`, `trans`, `mocap_framerate`) into
// a Relia recording in the project frame (y up), resampled to the model rate.
#pragma once

#include "relia/replay/recording.hpp"

#include <filesystem>

namespace relia::data {

// AMASS's z-up world to the project's y-up world: (x, y, z) -> (x, z, -y).
Eigen::Matrix3d amass_to_project_frame();

Result<replay::Recording> import_amass(const std::filesystem::path& npz, double frame_rate = replay::kModelFrameRate);

}  // namespace relia::data
