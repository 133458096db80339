// SPDX-License-Identifier: Apache-2.0
#include "relia/daemon/config.hpp"

#include "relia/daemon/calibration_file.hpp"

#include "relia/core/file_io.hpp"
#include "relia/core/rotations.hpp"
#include "relia/model/weights.hpp"
#include "relia/replay/loss.hpp"
#include "relia/replay/recording.hpp"
#include "table_reader.hpp"

#include <toml++/toml.h>

#include <cmath>
#include <initializer_list>
#include <numbers>
#include <sstream>

namespace relia::daemon {
namespace {

Result<int> role_named(std::string_view name)
{
    for (int r = 0; r < kTrackerRoleCount; ++r)
        if (kTrackerRoleNames[r] == name) return r;
    return Error{};
}

std::string role_list()
{
    std::string out;
    for (std::string_view n : kTrackerRoleNames) out += (out.empty() ? "" : ", ") + std::string(n);
    return out;
}

Status read_output(TableReader& reader, OutputConfig& output)
{
    if (Status s = reader.string("name", output.name); !s) return s;
    const bool name_ok = !output.name.empty() && output.name.size() < 60 && output.name != "." && output.name != ".." &&
                         output.name.find_first_not_of(
                             "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_.") == std::string::npos;
    if (!name_ok)
        return reader.error_at(
            reader.table().get("name")->source(), "name",
            "must be 1-59 letters, digits, '-', '_' or '.', and not . or .. (got \"" + output.name + "\")");
    std::string mode;
    if (Status s = reader.string("mode", mode); !s) return s;
    if (!mode.empty()) {
        // Octal digits only: strtoul alone would also take spaces and a sign.
        const bool digits = mode.size() <= 4 && mode.find_first_not_of("01234567") == std::string::npos;
        char* end = nullptr;
        const unsigned long value = std::strtoul(mode.c_str(), &end, 8);
        const auto& where = reader.table().get("mode")->source();
        if (!digits || *end != '\0' || value > 0777)
            return reader.error_at(where, "mode", "must be an octal mode such as \"0640\" (got \"" + mode + "\")");
        if (value & 0022)
            return reader.error_at(where, "mode",
                                   "must let only the daemon write: no group or other w (got \"" + mode + "\")");
        if (!(value & 0200))
            return reader.error_at(where, "mode", "must let the daemon write (owner w) (got \"" + mode + "\")");
        output.mode = static_cast<std::uint32_t>(value);
    }
    if (Status s = reader.string("group", output.group); !s) return s;
    if (Status s = reader.number("slots", output.slots, 4, 4096); !s) return s;
    return reader.finish();
}

Status read_realtime(TableReader& reader, RealtimeConfig& realtime)
{
    if (Status s = reader.boolean("enabled", realtime.enabled); !s) return s;
    if (Status s = reader.number("priority", realtime.priority, 1, 99); !s) return s;
    if (Status s = reader.boolean("lock_memory", realtime.lock_memory); !s) return s;
    return reader.finish();
}

// Degrees about x, then y, then z.
Status rotation(TableReader& reader, const std::string& key, Eigen::Quaternionf& out)
{
    Eigen::Vector3f degrees = Eigen::Vector3f::Zero();
    if (Status s = reader.vector3(key, degrees, 360.0); !s) return s;
    const Eigen::Vector3f radians = degrees * static_cast<float>(kRadiansPerDegree);
    out = Eigen::AngleAxisf(radians.x(), Eigen::Vector3f::UnitX()) *
          Eigen::AngleAxisf(radians.y(), Eigen::Vector3f::UnitY()) *
          Eigen::AngleAxisf(radians.z(), Eigen::Vector3f::UnitZ());
    return Ok{};
}

Status read_device(TableReader& reader, drivers::DeviceOptions& device)
{
    const bool can = device.kind == drivers::DeviceKind::Can;
    if (Status s = reader.string(can ? "interface" : "device", device.where); !s) return s;
    if (can) {
        if (device.where.empty()) device.where = "can0";
        if (Status s = reader.number("base_id", device.can_base_id, 0, 0x7ff - 2 * 16 + 1); !s) return s;
    }
    if (Status s = reader.vector3("base_position", device.placement.base.position, 100.0); !s) return s;
    if (Status s = rotation(reader, "base_rotation", device.placement.base.orientation); !s) return s;
    std::string recording;
    if (Status s = reader.string("recording", recording); !s) return s;
    device.recording = recording;
    std::error_code unreadable;  // a parent folder we may not search counts as "does not exist", not an exception
    if (!recording.empty() && !std::filesystem::exists(device.recording, unreadable))
        return reader.error_at(reader.table().get("recording")->source(), "recording",
                               "names a file that does not exist (got \"" + recording + "\")");
    return reader.finish();
}

// The source drivers besides the devices' own names (drivers::kDeviceKinds).
constexpr std::string_view kReplayDriver = "replay", kRuntimeDriver = "solarxr";

std::string driver_list()
{
    std::string out(kReplayDriver);
    for (drivers::DeviceKind kind : drivers::kDeviceKinds) out += ", " + std::string(drivers::device_kind_name(kind));
    return out + ", " + std::string(kRuntimeDriver);
}

Status read_source(TableReader& reader, SourceConfig& source)
{
    std::string driver;
    if (Status s = reader.string("driver", driver); !s) return s;
    if (driver.empty())
        return Error{reader.file() + ": [" + reader.path() + "] needs 'driver' (supported: " + driver_list() + ")"};
    if (Status s = reader.number("max_sample_age_ms", source.max_sample_age_ms, 1.0, 1000.0); !s) return s;
    float limit = 0.0f;
    if (Status s = reader.number("max_tracker_distance", limit, 0.0, 1000.0, " m (0: no limit)"); !s) return s;
    if (reader.table().get("max_tracker_distance")) source.max_tracker_distance = limit;
    if (Status s = reader.vector3("play_space_centre", source.play_space_centre, 1000.0); !s) return s;
    if (const std::optional<drivers::DeviceKind> kind = drivers::device_kind_named(driver)) {
        drivers::DeviceOptions& device = source.kind.emplace<drivers::DeviceOptions>();
        device.kind = *kind;
        return read_device(reader, device);
    }
    if (driver == kRuntimeDriver) {
        source.kind = RuntimeSettings{};
        return reader.finish();
    }
    if (driver != kReplayDriver)
        return reader.error_at(reader.table().get("driver")->source(), "driver",
                               "must be one of " + driver_list() + " (got \"" + driver + "\")");
    ReplaySettings& replay = source.kind.emplace<ReplaySettings>();
    std::string file;
    if (Status s = reader.string("file", file); !s) return s;
    replay.file = file.empty() ? replay::default_recording_path() : std::filesystem::path(file);
    if (Status s = reader.boolean("loop", replay.loop); !s) return s;
    if (Status s = reader.string("loss", replay.loss); !s) return s;
    if (const auto spec = replay::parse_loss_spec(replay.loss); !spec)
        return reader.error_at(reader.table().get("loss")->source(), "loss", spec.error().message);
    if (Status s = reader.number("seed", replay.seed, 0, 9.0e15); !s) return s;
    return reader.finish();
}

Status read_role(TableReader& reader, const std::vector<SourceConfig>& sources, int role, RoleBinding& binding)
{
    std::string source;
    if (Status s = reader.string("source", source); !s) return s;
    for (std::size_t i = 0; i < sources.size(); ++i)
        if (sources[i].name == source) binding.source = static_cast<int>(i);
    if (binding.source < 0) {
        std::string listed;
        for (const SourceConfig& s : sources) listed += (listed.empty() ? "" : ", ") + s.name;
        const toml::node* node = reader.table().get("source");
        const std::string what = "must name a [sources.NAME] table (" +
                                 (listed.empty() ? std::string("there are none") : "have: " + listed) + ")";
        if (!node) return Error{reader.file() + ": [" + reader.path() + "] needs 'source': it " + what};
        return reader.error_at(node->source(), "source", what + ", got \"" + source + "\"");
    }
    if (const drivers::DeviceOptions* device = sources[binding.source].device()) {
        const drivers::SensorRange range = drivers::sensor_range(device->kind);
        const toml::node* node = reader.find("sensor");
        const std::string what = "must be a sensor number of the " +
                                 std::string(drivers::device_description(device->kind)) + ", " +
                                 std::to_string(range.first) + " to " + std::to_string(range.last);
        if (!node) return Error{reader.file() + ": [" + reader.path() + "] needs 'sensor': it " + what};
        const std::optional<std::int64_t> number = node->value<std::int64_t>();
        if (!node->is_integer() || *number < range.first || *number > range.last)
            return reader.error_at(node->source(), "sensor", what);
        binding.device_sensor = static_cast<int>(*number);
    } else {
        std::string sensor(kTrackerRoleNames[role]);  // a replay's trackers are named by role
        if (Status s = reader.string("sensor", sensor); !s) return s;
        const Result<int> sensor_role = role_named(sensor);
        if (!sensor_role)
            return reader.error_at(reader.table().get("sensor")->source(), "sensor",
                                   "must be one of " + role_list() + " for a replay source (got \"" + sensor + "\")");
        binding.sensor = static_cast<TrackerRole>(*sensor_role);
        if (sources[binding.source].runtime() && binding.sensor == TrackerRole::Pelvis) {
            const std::string what =
                "is head, left_hand or right_hand for a solarxr source (the runtime reports a "
                "headset and two controllers)";
            const toml::node* node = reader.table().get("sensor");
            if (!node) return Error{reader.file() + ": [" + reader.path() + "] 'sensor' " + what};
            return reader.error_at(node->source(), "sensor", what);
        }
    }
    if (Status s = reader.vector3("offset_position", binding.offset.position, 1.0); !s) return s;
    if (Status s = rotation(reader, "offset_rotation", binding.offset.orientation); !s) return s;
    return reader.finish();
}

Status read_top(TableReader& top, DaemonConfig& config)
{
    int level = 2;
    if (Status s = top.choice("log_level", {"error", "warning", "info", "debug"}, level); !s) return s;
    config.log_level = std::array{LogLevel::Error, LogLevel::Warning, LogLevel::Info, LogLevel::Debug}[level];
    if (Status s = top.number("frame_rate", config.frame_rate, 1.0, 1000.0, " Hz"); !s) return s;
    if (Status s = top.number("output_rate", config.output_rate, 1.0, 1000.0, " Hz"); !s) return s;
    if (Status s = top.number("height", config.height, 0.5, 2.5, " m"); !s) return s;
    if (Status s = top.boolean("grounding", config.grounding); !s) return s;
    if (Status s = top.number("floor_height", config.floor_height, -10.0, 10.0, " m"); !s) return s;
    std::string calibration_file;
    if (Status s = top.string("calibration_file", calibration_file); !s) return s;
    // reliad saves it from wherever it runs (a service's folder is /): a relative name has no fixed place.
    if (!calibration_file.empty() && !std::filesystem::path(calibration_file).is_absolute())
        return top.error_at(top.find("calibration_file")->source(), "calibration_file",
                            "must be an absolute path (got \"" + calibration_file +
                                "\"); leave it out for the state folder's calibration.toml");
    config.calibration_file = calibration_file;
    std::string model_file;
    if (Status s = top.string("model", model_file); !s) return s;
    config.model = model_file;
    int precision = 0;
    if (Status s = top.choice("weight_precision", {"fp32", "fp16"}, precision); !s) return s;
    config.weight_precision = precision ? model::WeightPrecision::Float16 : model::WeightPrecision::Float32;
    if (Status s = top.number("max_tracker_distance", config.max_tracker_distance, 0.0, 1000.0, " m (0: no limit)"); !s)
        return s;

    Status status = Ok{};
    if (const toml::table* t = top.subtable("output", status)) {
        TableReader reader(*t, top.file(), "output");
        if (Status s = read_output(reader, config.output); !s) return s;
    }
    if (!status) return status;
    if (const toml::table* t = top.subtable("outputs", status)) {
        TableReader outputs(*t, top.file(), "outputs");
        if (Status s = read_outputs(outputs, config.outputs); !s) return s;
    }
    if (!status) return status;
    if (const toml::table* t = top.subtable("realtime", status)) {
        TableReader reader(*t, top.file(), "realtime");
        if (Status s = read_realtime(reader, config.realtime); !s) return s;
    }
    if (!status) return status;
    if (const toml::table* t = top.subtable("sources", status)) {
        TableReader sources(*t, top.file(), "sources");
        for (auto&& [key, node] : *t) {
            const std::string name(key.str());
            const toml::table* table = sources.subtable(name, status);
            if (!status) return status;
            TableReader reader(*table, top.file(), "sources." + name);
            SourceConfig& source = config.sources.emplace_back();
            source.name = name;
            if (Status s = read_source(reader, source); !s) return s;
        }
    }
    if (!status) return status;
    if (const toml::table* t = top.subtable("roles", status)) {
        TableReader roles(*t, top.file(), "roles");
        for (int r = 0; r < kTrackerRoleCount; ++r) {
            const std::string name(kTrackerRoleNames[r]);
            const toml::table* table = roles.subtable(name, status);
            if (!status) return status;
            if (!table) continue;
            TableReader reader(*table, top.file(), "roles." + name);
            RoleBinding binding;
            if (Status s = read_role(reader, config.sources, r, binding); !s) return s;
            config.roles[r] = binding;
        }
        if (Status s = roles.finish(); !s) return s;
    }
    if (!status) return status;
    if (Status s = top.finish(); !s) return s;
    for (const SourceConfig& source : config.sources)
        if (source.runtime() && !config.solarxr())
            return Error{top.file() + ": [sources." + source.name +
                         "] reads the runtime's headset and controllers through the SolarXR server: add "
                         "[outputs.solarxr] with enabled = true"};
    if (config.configured_mask() == 0)
        return Error{top.file() + ": no tracker role is fed: add a [roles.head] table (and others) naming a source"};
    return Ok{};
}

}  // namespace

const outputs::SolarxrConfig* DaemonConfig::solarxr() const
{
    for (const OutputSettings& settings : outputs)
        if (const auto* solarxr = std::get_if<outputs::SolarxrConfig>(&settings)) return solarxr;
    return nullptr;
}

std::uint32_t DaemonConfig::configured_mask() const
{
    std::uint32_t mask = 0;
    for (int r = 0; r < kTrackerRoleCount; ++r)
        if (roles[r]) mask |= role_bit(r);
    return mask;
}

std::filesystem::path DaemonConfig::model_file() const
{
    if (!model.empty()) return model;
    return roles[static_cast<int>(TrackerRole::Pelvis)] ? model::default_pelvis_weights_path()
                                                        : model::default_weights_path();
}

std::filesystem::path DaemonConfig::calibration_path() const
{
    return calibration_file.empty() ? default_calibration_path() : calibration_file;
}

model::InputCalibration DaemonConfig::input_calibration(bool calibrated) const
{
    model::InputCalibration calibration;
    for (int r = 0; r < kTrackerRoleCount; ++r)
        if (roles[r]) calibration.offsets[r] = roles[r]->offset;
    calibration.configured_mask = static_cast<std::uint8_t>(configured_mask());
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        const SourceConfig* source = roles[r] ? &sources[static_cast<std::size_t>(roles[r]->source)] : nullptr;
        calibration.limits[r].max_distance =
            source && source->max_tracker_distance ? *source->max_tracker_distance : max_tracker_distance;
        if (source) calibration.limits[r].centre = source->play_space_centre;
    }
    calibration.height = height;
    if (calibrated && this->calibration) this->calibration->apply_to(calibration);
    return calibration;
}

DaemonConfig default_config()
{
    DaemonConfig config;
    config.origin = "built-in defaults";
    SourceConfig& source = config.sources.emplace_back();
    source.name = "replay";
    source.kind = ReplaySettings{replay::default_recording_path()};
    for (TrackerRole role : {TrackerRole::Head, TrackerRole::LeftHand, TrackerRole::RightHand})
        config.roles[static_cast<int>(role)] = RoleBinding{0, role, -1, {}};
    return config;
}

Result<DaemonConfig> parse_config(std::string_view text, const std::string& file_name)
{
    Result<toml::table> parsed = parse_toml(text, file_name);
    if (!parsed) return parsed.error();
    const toml::table& table = *parsed;
    DaemonConfig config;
    config.origin = file_name;
    TableReader top(table, file_name, "");
    if (Status s = read_top(top, config); !s) return s.error();
    return config;
}

Result<DaemonConfig> load_config(const std::filesystem::path& file)
{
    Result<std::vector<std::byte>> bytes = read_file(file, kMaxTextFileBytes);
    if (!bytes) return bytes.error();
    return parse_config(std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()), file.string());
}

std::filesystem::path default_config_path() { return RELIA_DEFAULT_CONFIG; }

}  // namespace relia::daemon
