// SPDX-License-Identifier: Apache-2.0
#include "relia/data/bvh.hpp"

#include "relia/replay/recording.hpp"

#include "relia/core/file_io.hpp"
#include "relia/core/rotations.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace relia::data {
namespace {

// No skeleton's bone is a kilometre long in any unit (millimetres included),
// nor does a take move that far or turn a joint that many degrees: a larger
// OFFSET or channel value is a broken file, and squaring it in the checks overflows.
constexpr double kMaxOffset = 1e6;
constexpr double kMaxChannelValue = 1e6;

std::string compact(double value)
{
    char text[32];
    std::snprintf(text, sizeof text, "%g", value);
    return text;
}

// Splits the text into whitespace-separated tokens, tracking line numbers.
class Tokenizer {
public:
    Tokenizer(std::string_view text, std::string_view name) : text_(text), name_(name) {}

    bool next(std::string_view& token)
    {
        while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) {
            if (text_[pos_] == '\n') ++line_;
            ++pos_;
        }
        if (pos_ >= text_.size()) return false;
        const std::size_t start = pos_;
        while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
        token = text_.substr(start, pos_ - start);
        return true;
    }

    Error error(std::string_view what) const
    {
        return Error{std::string(name_) + ":" + std::to_string(line_) + ": " + std::string(what)};
    }

    bool number(double& value)
    {
        std::string_view token;
        if (!next(token)) return false;
        const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
        return ec == std::errc() && end == token.data() + token.size() && std::isfinite(value);
    }

    bool integer(int& value)
    {
        std::string_view token;
        if (!next(token)) return false;
        const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
        return ec == std::errc() && end == token.data() + token.size();
    }

    std::size_t remaining() const { return text_.size() - pos_; }
    // Nothing but white space is left.
    bool at_end() const
    {
        std::size_t at = pos_;
        while (at < text_.size() && std::isspace(static_cast<unsigned char>(text_[at]))) ++at;
        return at >= text_.size();
    }

private:
    std::string_view text_;
    std::string_view name_;
    std::size_t pos_ = 0;
    int line_ = 1;
};

bool channel_from_name(std::string_view s, BvhChannel& c)
{
    static constexpr std::string_view names[] = {"Xposition", "Yposition", "Zposition",
                                                 "Xrotation", "Yrotation", "Zrotation"};
    for (int i = 0; i < 6; ++i)
        if (s == names[i]) {
            c = static_cast<BvhChannel>(i);
            return true;
        }
    return false;
}

}  // namespace

int BvhMotion::find(std::string_view name) const
{
    for (std::size_t i = 0; i < joints.size(); ++i)
        if (joints[i].name == name) return static_cast<int>(i);
    return -1;
}

double BvhMotion::frame_rate() const
{
    const double rate = 1.0 / frame_time;
    const double whole = std::round(rate);
    return std::abs(rate - whole) < 1e-4 * rate ? whole : rate;
}

void BvhMotion::forward(int f, std::vector<Eigen::Quaterniond>& rotations,
                        std::vector<Eigen::Vector3d>& positions) const
{
    rotations.resize(joints.size());
    positions.resize(joints.size());
    const double* v = frame(f);
    for (std::size_t i = 0; i < joints.size(); ++i) {
        const BvhJoint& joint = joints[i];
        Eigen::Vector3d translation = joint.offset;
        const Eigen::Vector3d base = positions_add_to_offset ? joint.offset : Eigen::Vector3d::Zero();
        Eigen::Quaterniond local = Eigen::Quaterniond::Identity();
        for (std::size_t c = 0; c < joint.channels.size(); ++c) {
            const double x = v[joint.first_channel + c];
            switch (joint.channels[c]) {
                case BvhChannel::Xposition: translation.x() = base.x() + x; break;
                case BvhChannel::Yposition: translation.y() = base.y() + x; break;
                case BvhChannel::Zposition: translation.z() = base.z() + x; break;
                case BvhChannel::Xrotation:
                    local = local * Eigen::AngleAxisd(x * kRadiansPerDegree, Eigen::Vector3d::UnitX());
                    break;
                case BvhChannel::Yrotation:
                    local = local * Eigen::AngleAxisd(x * kRadiansPerDegree, Eigen::Vector3d::UnitY());
                    break;
                case BvhChannel::Zrotation:
                    local = local * Eigen::AngleAxisd(x * kRadiansPerDegree, Eigen::Vector3d::UnitZ());
                    break;
            }
        }
        if (joint.parent < 0) {
            rotations[i] = local;
            positions[i] = translation;
        } else {
            rotations[i] = rotations[joint.parent] * local;
            positions[i] = positions[joint.parent] + rotations[joint.parent] * translation;
        }
    }
}

Result<BvhMotion> parse_bvh(std::string_view text, std::string_view name)
{
    if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);  // a UTF-8 byte-order mark
    Tokenizer in(text, name);
    BvhMotion motion;
    std::string_view token;
    if (!in.next(token) || token != "HIERARCHY") return in.error("expected HIERARCHY at the start of a BVH file");

    std::vector<int> stack;  // open joints
    bool expect_joint = true;
    while (in.next(token)) {
        if (token == "ROOT" || token == "JOINT" || token == "End") {
            const bool end_site = token == "End";
            if (token == "ROOT" ? !stack.empty() : stack.empty())
                return in.error(token == "ROOT" ? "a second ROOT inside the hierarchy" : "JOINT outside any ROOT");
            if (token == "ROOT" && !motion.joints.empty())
                return in.error("more than one ROOT hierarchy; only one skeleton per file is supported");
            std::string_view joint_name;
            if (!in.next(joint_name)) return in.error("missing joint name");
            BvhJoint joint;
            joint.parent = stack.empty() ? -1 : stack.back();
            joint.end_site = end_site;
            joint.name = end_site ? motion.joints[joint.parent].name + "/End Site" : std::string(joint_name);
            if (!end_site && motion.find(joint.name) >= 0) return in.error("duplicate joint name " + joint.name);
            if (!in.next(token) || token != "{") return in.error("expected { after " + joint.name);
            if (!in.next(token) || token != "OFFSET") return in.error("expected OFFSET in " + joint.name);
            for (int k = 0; k < 3; ++k) {
                if (!in.number(joint.offset[k])) return in.error("bad OFFSET value in " + joint.name);
                if (std::abs(joint.offset[k]) > kMaxOffset)
                    return in.error("OFFSET value " + compact(joint.offset[k]) + " in " + joint.name +
                                    " is no bone length (more than 1e6, a kilometre even in millimetres)");
            }
            if (!end_site) {
                int n = 0;
                if (!in.next(token) || token != "CHANNELS" || !in.integer(n) || n < 0 || n > 6)
                    return in.error("expected CHANNELS <0-6> in " + joint.name);
                joint.first_channel = motion.channel_count;
                for (int k = 0; k < n; ++k) {
                    BvhChannel c;
                    if (!in.next(token) || !channel_from_name(token, c))
                        return in.error("unknown channel \"" + std::string(token) + "\" in " + joint.name);
                    joint.channels.push_back(c);
                }
                motion.channel_count += n;
            }
            motion.joints.push_back(std::move(joint));
            stack.push_back(static_cast<int>(motion.joints.size()) - 1);
            expect_joint = false;
        } else if (token == "}") {
            if (stack.empty()) return in.error("unbalanced }");
            stack.pop_back();
        } else if (token == "MOTION") {
            break;
        } else {
            return in.error("unexpected \"" + std::string(token) + "\" in the hierarchy");
        }
    }
    if (expect_joint || token != "MOTION") return in.error("missing MOTION section");
    if (!stack.empty()) return in.error("hierarchy not closed before MOTION");

    if (!in.next(token) || token != "Frames:" || !in.integer(motion.frame_count) || motion.frame_count < 0)
        return in.error("expected \"Frames: N\"");
    if (motion.frame_count == 0) return in.error("no frames");
    // Every value takes at least two characters ("0 "): a count the rest of
    // the text cannot hold is refused before anything is allocated for it.
    const std::uint64_t value_count = static_cast<std::uint64_t>(motion.frame_count) * motion.channel_count;
    if (value_count > in.remaining() / 2 + 1)
        return in.error("Frames: " + std::to_string(motion.frame_count) + " x " + std::to_string(motion.channel_count) +
                        " channels is more values than the file holds");
    if (!in.next(token) || token != "Frame" || !in.next(token) || token != "Time:" || !in.number(motion.frame_time) ||
        !replay::sane_frame_rate(1.0 / motion.frame_time))
        return in.error("expected \"Frame Time: SECONDS\" for 1 to 1000 frames per second");
    motion.values.resize(static_cast<std::size_t>(value_count));
    for (std::size_t i = 0; i < motion.values.size(); ++i) {
        // A file that ends early (it declares more frames than it holds, as
        // exporters that count the rest pose write) keeps the whole frames it
        // has, with a warning; a value that is not a number is an error.
        const int frame = static_cast<int>(i / static_cast<std::size_t>(motion.channel_count));
        if (frame > 0 && in.at_end()) {
            motion.warnings.push_back("declares " + std::to_string(motion.frame_count) +
                                      " frames (Frames:) but holds " + std::to_string(frame) +
                                      (i % motion.channel_count ? " and part of another" : "") + ": read the " +
                                      std::to_string(frame) + " whole frames");
            motion.frame_count = frame;
            motion.values.resize(static_cast<std::size_t>(frame) * motion.channel_count);
            return motion;
        }
        const std::string where =
            "frame " + std::to_string(frame) + ", channel " + std::to_string(i % motion.channel_count);
        if (!in.number(motion.values[i]))
            return in.error(where + ": missing or non-numeric value (" + std::to_string(motion.channel_count) +
                            " channels per frame)");
        if (std::abs(motion.values[i]) > kMaxChannelValue)
            return in.error(where + ": " + compact(motion.values[i]) +
                            " is no position or angle of a take (more than 1e6)");
    }
    if (in.next(token)) return in.error("more values than Frames x channels");
    return motion;
}

Result<BvhMotion> read_bvh(const std::filesystem::path& path)
{
    auto bytes = read_file(path);
    if (!bytes) return bytes.error();
    return parse_bvh(std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()), path.string());
}

}  // namespace relia::data
