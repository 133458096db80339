// SPDX-License-Identifier: Apache-2.0
#include "relia/data/joint_map.hpp"

#include "builtin_maps.hpp"
#include "relia/core/rotations.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <numbers>
#include <span>
#include <vector>

namespace relia::data {
namespace {

constexpr std::string_view kUtf8ByteOrderMark = "\xEF\xBB\xBF";

struct NamedUnit {
    std::string_view name;
    double metres;
};
// "asf": the CMU ASF files' "length 1/0.45" (a unit is 1/0.45 inch).
constexpr NamedUnit kUnits[] = {{"m", 1.0}, {"cm", 0.01}, {"mm", 0.001}, {"in", 0.0254}, {"asf", 0.0254 / 0.45}};

bool parse_axis(std::string_view token, Eigen::Vector3d& axis)
{
    double sign = 1.0;
    if (token.size() == 2 && (token[0] == '-' || token[0] == '+')) {
        sign = token[0] == '-' ? -1.0 : 1.0;
        token.remove_prefix(1);
    }
    if (token.size() != 1) return false;
    const int index = token[0] == 'X' ? 0 : token[0] == 'Y' ? 1 : token[0] == 'Z' ? 2 : -1;
    if (index < 0) return false;
    axis = sign * Eigen::Vector3d::Unit(index);
    return true;
}

bool parse_number(std::string_view token, double& value)
{
    const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    return ec == std::errc() && end == token.data() + token.size() && std::isfinite(value);
}

std::vector<std::string_view> split_words(std::string_view line)
{
    std::vector<std::string_view> words;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
        std::size_t j = i;
        while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
        if (j > i) words.push_back(line.substr(i, j - i));
        i = j;
    }
    return words;
}

// The options after the source joint: [axes] [twist D] [rotate X Y Z] [exact] [by-spine].
std::optional<std::string> parse_joint_options(std::span<const std::string_view> words, JointMapEntry& entry)
{
    std::size_t i = 0;
    Eigen::Vector3d axis;
    if (!words.empty() && parse_axis(words[0], axis)) {
        if (words.size() < 3) return "expected three axes (X-AXIS Y-AXIS Z-AXIS), got fewer";
        for (int k = 0; k < 3; ++k) {
            if (!parse_axis(words[k], axis))
                return "axis \"" + std::string(words[k]) + "\" is not one of X Y Z -X -Y -Z";
            entry.axes.col(k) = axis;
        }
        if (std::abs(entry.axes.determinant() - 1.0) > 1e-9)
            return "axes " + std::string(words[0]) + " " + std::string(words[1]) + " " + std::string(words[2]) +
                   " do not form a rotation (repeated axis or a mirror)";
        i = 3;
    }
    while (i < words.size()) {
        const std::string_view option = words[i++];
        if (option == "twist") {
            if (i >= words.size() || !parse_number(words[i], entry.twist_deg))
                return "expected \"twist DEGREES\" (a finite number)";
            ++i;
        } else if (option == "rotate") {
            double angle[3];
            for (double& a : angle) {
                if (i >= words.size() || !parse_number(words[i], a))
                    return "expected \"rotate X-DEGREES Y-DEGREES Z-DEGREES\" (finite numbers)";
                ++i;
            }
            entry.rotate = (Eigen::AngleAxisd(angle[2] * kRadiansPerDegree, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(angle[1] * kRadiansPerDegree, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(angle[0] * kRadiansPerDegree, Eigen::Vector3d::UnitX()))
                               .toRotationMatrix();
        } else if (option == "exact") {
            entry.exact = true;
        } else if (option == "by-spine") {
            entry.pelvis_by_spine = true;
        } else if (parse_axis(option, axis)) {
            return "the axes come right after the source joint, before any option";
        } else {
            return "unknown option \"" + std::string(option) + "\" (expected axes, twist, rotate, exact or by-spine)";
        }
    }
    return std::nullopt;
}

}  // namespace

Result<JointMap> parse_joint_map(std::string_view text, std::string_view name)
{
    JointMap map;
    map.name = std::string(name);
    if (text.starts_with(kUtf8ByteOrderMark)) text.remove_prefix(kUtf8ByteOrderMark.size());
    int line_number = 0;
    while (!text.empty()) {
        ++line_number;
        const auto nl = text.find('\n');
        std::string_view line = text.substr(0, nl);
        text = nl == std::string_view::npos ? std::string_view() : text.substr(nl + 1);
        if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
        const auto words = split_words(line);
        if (words.empty()) continue;
        const auto bad = [&](const std::string& why) {
            return Error{std::string(name) + ":" + std::to_string(line_number) + ": " + why};
        };
        if (words[0] == "units") {
            if (words.size() != 2) return bad("expected \"units m|cm|mm|in|asf|METRES|auto\"");
            if (words[1] == "auto") {
                map.metres_per_unit.reset();
                continue;
            }
            double metres = 0.0;
            for (const NamedUnit& unit : kUnits)
                if (words[1] == unit.name) metres = unit.metres;
            if (metres == 0.0 && (!parse_number(words[1], metres) || metres <= 0.0))
                return bad("unknown units \"" + std::string(words[1]) +
                           "\" (m, cm, mm, in, asf, a number of metres per unit, or auto)");
            map.metres_per_unit = metres;
            continue;
        }
        if (words[0] == "root-offset") {
            if (words.size() != 2 || (words[1] != "add" && words[1] != "replace" && words[1] != "auto"))
                return bad("expected \"root-offset add|replace|auto\"");
            map.root_offset = words[1] == "add"       ? RootOffset::Add
                              : words[1] == "replace" ? RootOffset::Replace
                                                      : RootOffset::Auto;
            continue;
        }
        const auto joint = joint_index(words[0]);
        if (!joint)
            return bad("\"" + std::string(words[0]) + "\" is not an SMPL-22 joint name (e.g. pelvis, left_wrist)");
        if (map.joints[*joint])
            return bad("SMPL joint " + std::string(words[0]) + " is mapped twice (first on line " +
                       std::to_string(map.joints[*joint]->line) + ")");
        if (words.size() < 2) return bad("expected \"SMPL-JOINT SOURCE-JOINT [X-AXIS Y-AXIS Z-AXIS] [options]\"");
        JointMapEntry entry;
        entry.source = std::string(words[1]);
        entry.line = line_number;
        for (int other = 0; other < kJointCount; ++other)
            if (map.joints[other] && map.joints[other]->source == entry.source)
                return bad("source joint " + entry.source + " already drives " + std::string(kJointNames[other]) +
                           " (line " + std::to_string(map.joints[other]->line) +
                           "); one source joint can drive one SMPL joint (leave the other out)");
        if (auto why = parse_joint_options(std::span(words).subspan(2), entry)) return bad(*why);
        if (entry.pelvis_by_spine && *joint != joints::kPelvis) return bad("by-spine is for the pelvis only");
        map.joints[*joint] = std::move(entry);
    }
    for (int required : kRequiredJoints)
        if (!map.joints[required])
            return Error{std::string(name) + ": the joint map must map " + std::string(kJointNames[required]) +
                         (required == joints::kPelvis ? " (the root)" : " (a tracked joint: the animator's input)")};
    return map;
}

std::optional<std::string_view> builtin_joint_map_text(std::string_view rig)
{
    for (const BuiltinMap& map : kBuiltinMaps)
        if (map.rig == rig) return map.text;
    return std::nullopt;
}

std::string_view builtin_rig_names() { return kBuiltinRigNames; }

std::string_view bandai_joint_map_text() { return *builtin_joint_map_text("bandai"); }

}  // namespace relia::data
