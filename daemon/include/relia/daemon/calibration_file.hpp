// SPDX-License-Identifier: Apache-2.0
// The user's calibration on disk (docs/daemon.md, "Calibration"): what
// `relia calibrate` measured, kept by reliad over reloads and restarts.
// A small TOML file: height, floor_height, each measured tracker's turn
// as a rotation vector in degrees (the axis scaled by the angle), and, from
// the second pose, where each tracker's joint is in metres ([offsets]).
#pragma once

#include "relia/core/result.hpp"
#include "relia/daemon/config.hpp"
#include "relia/model/calibration.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace relia::daemon {

// Where it lives without a `calibration_file` key: the service's
// $STATE_DIRECTORY (systemd's StateDirectory=), else
// $XDG_STATE_HOME/relia, else ~/.local/state/relia; empty when none is known.
std::filesystem::path default_calibration_path();

Result<model::Calibration> parse_calibration(std::string_view text, const std::string& file_name);
// No file: nullopt (never calibrated). A bad one: an error naming the file, line and key.
Result<std::optional<model::Calibration>> load_calibration(const std::filesystem::path& file);
// Written whole and renamed into place, so a reader never sees half of it; creates the folder.
Status save_calibration(const std::filesystem::path& file, const model::Calibration& calibration);
// The configuration's calibration read from its calibration_path() into it;
// a bad file leaves it uncalibrated and says why.
Status attach_calibration(DaemonConfig& config);

}  // namespace relia::daemon
