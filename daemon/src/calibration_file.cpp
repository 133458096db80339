// SPDX-License-Identifier: Apache-2.0
#include "relia/daemon/calibration_file.hpp"

#include "relia/core/file_io.hpp"
#include "relia/core/rotations.hpp"
#include "table_reader.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>

namespace relia::daemon {
namespace {

// The ranges reliad's configuration allows for the same quantities.
constexpr double kMinHeight = 0.5, kMaxHeight = 2.5, kMaxFloor = 10.0;

Eigen::Vector3f rotation_vector_degrees(const Eigen::Quaternionf& q)
{
    const Eigen::AngleAxisf turn(q.normalized());
    return turn.axis() * static_cast<float>(turn.angle() / kRadiansPerDegree);
}

Eigen::Quaternionf from_rotation_vector_degrees(const Eigen::Vector3f& v)
{
    const float angle = v.norm();
    if (angle == 0.0f) return Eigen::Quaternionf::Identity();
    return Eigen::Quaternionf(Eigen::AngleAxisf(angle * static_cast<float>(kRadiansPerDegree), v / angle));
}

}  // namespace

std::filesystem::path default_calibration_path()
{
    if (const char* state = std::getenv("STATE_DIRECTORY"); state && *state) {
        // systemd may list several folders, separated by ':': the first is ours.
        const std::string_view folders(state);
        return std::filesystem::path(folders.substr(0, folders.find(':'))) / "calibration.toml";
    }
    if (const char* xdg = std::getenv("XDG_STATE_HOME"); xdg && *xdg)
        return std::filesystem::path(xdg) / "relia" / "calibration.toml";
    if (const char* home = std::getenv("HOME"); home && *home)
        return std::filesystem::path(home) / ".local" / "state" / "relia" / "calibration.toml";
    return {};
}

Result<model::Calibration> parse_calibration(std::string_view text, const std::string& file_name)
{
    Result<toml::table> parsed = parse_toml(text, file_name);
    if (!parsed) return parsed.error();
    const toml::table& table = *parsed;
    model::Calibration calibration;
    TableReader top(table, file_name, "");
    calibration.height = 0.0f;  // required
    if (Status s = top.number("height", calibration.height, kMinHeight, kMaxHeight, " m"); !s) return s.error();
    if (calibration.height == 0.0f) return Error{file_name + ": 'height' is missing"};
    if (Status s = top.number("floor_height", calibration.floor_height, -kMaxFloor, kMaxFloor, " m"); !s)
        return s.error();
    // Each [table]'s roles: a 3-vector each, its length at most `limit` (`what` says so otherwise).
    const auto per_role = [&](const std::string& name, float limit, const std::string& what,
                              const auto& keep) -> Status {
        Status status = Ok{};
        const toml::table* t = top.subtable(name, status);
        if (!t) return status;
        TableReader roles(*t, file_name, name);
        for (int r = 0; r < kTrackerRoleCount; ++r) {
            const std::string role(kTrackerRoleNames[r]);
            if (!t->get(role)) continue;
            Eigen::Vector3f v = Eigen::Vector3f::Zero();
            if (Status s = roles.vector3(role, v, limit); !s) return s;
            if (v.norm() > limit) return roles.error_at(t->get(role)->source(), role, what);
            keep(r, v);
        }
        return roles.finish();
    };
    if (Status s = per_role("turns", 360.0f, "must turn by 360 degrees at most",
                            [&](int r, const Eigen::Vector3f& degrees) {
                                calibration.turns[r] = from_rotation_vector_degrees(degrees);
                                calibration.measured_mask |= role_bit(r);
                            });
        !s)
        return s.error();
    if (Status s = per_role("offsets", model::kMaxPivotOffsetM, "must move the joint 0.3 m at most",
                            [&](int r, const Eigen::Vector3f& metres) {
                                calibration.offsets[r] = metres;
                                calibration.offset_mask |= role_bit(r);
                            });
        !s)
        return s.error();
    if (Status s = top.finish(); !s) return s.error();
    return calibration;
}

Result<std::optional<model::Calibration>> load_calibration(const std::filesystem::path& file)
{
    std::error_code error;
    if (!std::filesystem::exists(file, error)) return std::optional<model::Calibration>();
    Result<std::vector<std::byte>> bytes = read_file(file, kMaxTextFileBytes);
    if (!bytes) return bytes.error();
    Result<model::Calibration> calibration =
        parse_calibration(std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()), file.string());
    if (!calibration) return calibration.error();
    return std::optional(*calibration);
}

Status save_calibration(const std::filesystem::path& file, const model::Calibration& calibration)
{
    std::error_code error;
    std::filesystem::create_directories(file.parent_path(), error);
    if (error) return Error{"cannot create " + file.parent_path().string() + ": " + error.message()};
    // Another user who may write in the folder could swap the file under reliad.
    if (Status own = check_own_folder(file.parent_path(), 0700, false,
                                      "make it writable by its owner only (chmod go-w), or set calibration_file "
                                      "to a file in a folder of reliad's own");
        !own)
        return Error{"not saving the calibration: " + own.error().message};
    char line[160];
    const std::time_t now = std::time(nullptr);
    std::tm utc{};
    gmtime_r(&now, &utc);
    std::strftime(line, sizeof line, "%Y-%m-%d %H:%M UTC", &utc);
    std::string text = "# The user's calibration, measured by reliad (relia calibrate) on " + std::string(line) +
                       ".\n# Run relia calibrate again to replace it; delete it to go back to the configuration.\n";
    std::snprintf(line, sizeof line, "height = %.4f        # metres\nfloor_height = %.4f  # metres\n",
                  calibration.height, calibration.floor_height);
    text += line;
    // A [table] of one 3-vector per role in `mask`.
    const auto per_role = [&](const char* heading, std::uint8_t mask, const auto& vector) {
        if (!mask) return;
        text += heading;
        for (int r = 0; r < kTrackerRoleCount; ++r) {
            if (!(mask & role_bit(r))) continue;
            const Eigen::Vector3f v = vector(r);
            std::snprintf(line, sizeof line, "%s = [%.4f, %.4f, %.4f]\n", std::string(kTrackerRoleNames[r]).c_str(),
                          v.x(), v.y(), v.z());
            text += line;
        }
    };
    per_role("\n# Each tracker's joint turned by this, in its own frame: a rotation vector in degrees.\n[turns]\n",
             calibration.measured_mask, [&](int r) { return rotation_vector_degrees(calibration.turns[r]); });
    per_role("\n# Where each tracker's joint is, from the second pose: metres in its joint's frame.\n[offsets]\n",
             calibration.offset_mask, [&](int r) { return calibration.offsets[r]; });
    return write_file_atomically(file, std::as_bytes(std::span(text.data(), text.size())));
}

Status attach_calibration(DaemonConfig& config)
{
    config.calibration.reset();
    const std::filesystem::path file = config.calibration_path();
    if (file.empty()) return Ok{};
    Result<std::optional<model::Calibration>> loaded = load_calibration(file);
    if (!loaded) return Error{loaded.error().message + "; running uncalibrated (run relia calibrate again)"};
    config.calibration = *loaded;
    return Ok{};
}

}  // namespace relia::daemon
