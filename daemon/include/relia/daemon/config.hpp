// SPDX-License-Identifier: Apache-2.0
// reliad's configuration: a TOML file (daemon/reliad.example.toml documents
// every key). Unknown keys and bad values are errors naming the key and line.
#pragma once

#include "relia/core/log.hpp"
#include "relia/core/result.hpp"
#include "relia/core/skeleton.hpp"
#include "relia/daemon/output_table.hpp"
#include "relia/drivers/devices.hpp"
#include "relia/model/calibration.hpp"
#include "relia/model/kernels.hpp"
#include "relia/model/tracker_input.hpp"

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace relia::daemon {

struct OutputConfig {
    std::string name = "relia";  // the segment is <segment_folder()>/<name>, e.g. /run/relia/relia
    std::uint32_t mode = 0640;
    std::string group;  // empty: the daemon's own group
    std::uint32_t slots = 64;
};

struct RealtimeConfig {
    bool enabled = true;  // SCHED_FIFO on the loop thread; a warning when not permitted
    int priority = 20;
    bool lock_memory = true;  // mlockall
};

// driver = "replay": a recording in place of hardware.
struct ReplaySettings {
    std::filesystem::path file;
    bool loop = true;
    std::string loss = "none";  // replay::parse_loss_spec syntax
    std::uint64_t seed = 1;
};

// driver = "solarxr": the OpenXR runtime's headset and controllers, which
// the SolarXR server ([outputs.solarxr]) receives; no keys of its own.
struct RuntimeSettings {};

// A tracker source instance, e.g. [sources.replay] or [sources.hydra].
struct SourceConfig {
    std::string name;  // the table name, referred to by roles
    // How long a sample stays good for the loop, from its own timestamp; 0:
    // about one period of its device's own rate (SampleWindow), learned as it streams.
    double max_sample_age_ms = 0.0;
    // Where its play space's centre is in the room (the distance limit is
    // measured from it), and its own limit instead of the top-level one (0: none).
    Eigen::Vector3f play_space_centre = Eigen::Vector3f::Zero();
    std::optional<float> max_tracker_distance;
    // What it is: a hardware device (device.placement.sensor_of_role is
    // filled from the [roles] that name this source), a recording, or the runtime.
    std::variant<ReplaySettings, drivers::DeviceOptions, RuntimeSettings> kind;

    const ReplaySettings* replay() const { return std::get_if<ReplaySettings>(&kind); }
    const drivers::DeviceOptions* device() const { return std::get_if<drivers::DeviceOptions>(&kind); }
    bool runtime() const { return std::holds_alternative<RuntimeSettings>(kind); }
};

// Which source and sensor feed a tracker role, and the device-to-joint offset
// (a controller's origin is not the wrist): joint = device * offset.
struct RoleBinding {
    int source = -1;                         // index into DaemonConfig::sources
    TrackerRole sensor = TrackerRole::Head;  // a replay's tracker
    int device_sensor = -1;                  // a device's sensor number
    RigidPose offset;
};

struct DaemonConfig {
    std::string origin;  // the file it came from, for messages; "built-in defaults" otherwise
    LogLevel log_level = LogLevel::Info;
    double frame_rate = 60.0;  // Hz: the model steps at this rate (it is trained at 60 Hz)
    // Hz: frames are published at this rate, each predicted to its own tick's
    // time from the last two steps (docs/daemon.md); 0: at frame_rate.
    double output_rate = 0.0;
    double published_rate() const { return output_rate > 0 ? output_rate : frame_rate; }
    float height = Skeleton::kMeanShapeHeight;  // metres
    // The feet stand on the floor (model/grounding.hpp), at this height in the
    // sources' frame (y up, metres; 0 in a stage space), unless grounding is off.
    bool grounding = true;
    float floor_height = 0.0f;
    // The user's calibration (`relia calibrate`): read from calibration_path()
    // when the configuration is loaded; it replaces the height (and the
    // floor) and turns each tracker's joint.
    std::filesystem::path calibration_file;  // empty: default_calibration_path()
    std::optional<model::Calibration> calibration;
    std::filesystem::path calibration_path() const;
    float body_height() const { return calibration ? calibration->height : height; }
    float floor() const { return calibration ? calibration->floor_height : floor_height; }
    std::filesystem::path model;  // empty: the shipped default
    // Half precision halves the bytes the animator streams a frame but moves
    // the body up to a few mm under long losses (docs/measured.md): float by default.
    model::WeightPrecision weight_precision = model::WeightPrecision::Float32;
    // Metres from the play-space centre of a tracker's source; farther is a bad sample (0: no limit).
    float max_tracker_distance = kDefaultMaxTrackerDistance;
    OutputConfig output;
    std::vector<OutputSettings> outputs;  // the enabled ones, in the output table's order
    RealtimeConfig realtime;
    std::vector<SourceConfig> sources;
    std::array<std::optional<RoleBinding>, kTrackerRoleCount> roles;

    // The SolarXR server's settings, when it is enabled (a solarxr source needs it).
    const outputs::SolarxrConfig* solarxr() const;
    // Bit r set when role r is fed by some source.
    std::uint32_t configured_mask() const;
    // The model's input stage for these roles, offsets, height and range;
    // with the user's calibration unless `calibrated` is false.
    model::InputCalibration input_calibration(bool calibrated = true) const;
    // The weights to load: `model` when set; otherwise the shipped default,
    // or its pelvis twin when a pelvis role is configured.
    std::filesystem::path model_file() const;
    // The animator's kernels: this CPU's widest path, at weight_precision.
    model::KernelChoice kernels() const { return {model::best_kernel_path(), weight_precision}; }
};

// The configuration used when the default file does not exist: the bundled
// recording replayed in a loop, feeding head and both hands.
DaemonConfig default_config();

Result<DaemonConfig> parse_config(std::string_view text, const std::string& file_name);
Result<DaemonConfig> load_config(const std::filesystem::path& file);

// Where reliad looks without --config.
std::filesystem::path default_config_path();

}  // namespace relia::daemon
