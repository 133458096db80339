// SPDX-License-Identifier: Apache-2.0
#include "relia/replay/recording.hpp"

#include "relia/core/bytes.hpp"
#include "relia/core/file_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace relia::replay {
namespace {

constexpr std::uint32_t kFixedHeaderSize = 44;  // header without the two strings
constexpr std::uint32_t kFrameSize = kJointCount * 16 + 12;
constexpr float kUnitTolerance = 1e-3f;

void append_string(std::vector<std::byte>& out, const std::string& s)
{
    append(out, static_cast<std::uint32_t>(s.size()));
    append_bytes(out, s.data(), s.size());
}

}  // namespace

std::vector<std::byte> serialize_recording(const Recording& recording)
{
    std::vector<std::byte> out;
    const auto header_size =
        static_cast<std::uint32_t>(kFixedHeaderSize + recording.provenance.size() + recording.licence.size());
    out.reserve(header_size + recording.frames.size() * kFrameSize);
    append_bytes(out, kRecordingMagic, sizeof(kRecordingMagic));
    append(out, kRecordingVersion);
    append(out, header_size);
    append(out, recording.frame_rate);
    append(out, static_cast<std::uint32_t>(recording.frames.size()));
    append(out, static_cast<std::uint32_t>(kJointCount));
    append(out, kFrameSize);
    append_string(out, recording.provenance);
    append_string(out, recording.licence);
    for (const LocalPose& pose : recording.frames) {
        for (const Eigen::Quaternionf& q : pose.rotations) {
            const Eigen::Quaternionf n = q.normalized();
            append(out, n.w());
            append(out, n.x());
            append(out, n.y());
            append(out, n.z());
        }
        for (int k = 0; k < 3; ++k) append(out, pose.root_position[k]);
    }
    return out;
}

Result<Recording> parse_recording(std::span<const std::byte> bytes, std::string_view name)
{
    ByteReader in(bytes, name);
    Error error;
    char magic[8];
    if (!in.read(magic, "magic", error)) return error;
    if (!std::equal(magic, magic + 8, kRecordingMagic))
        return in.error_at(0, "not a Relia recording (wrong magic; expected \"RELIAREC\")");

    std::uint32_t version = 0, header_size = 0, frame_count = 0, joint_count = 0, frame_size = 0;
    std::uint32_t provenance_len = 0, licence_len = 0;
    Recording rec;
    if (!in.read(version, "version", error)) return error;
    if (version > kRecordingVersion)
        return in.error_at(8, "format version " + std::to_string(version) + " is newer than this build reads (" +
                                  std::to_string(kRecordingVersion) + "); update Relia");
    if (version == 0) return in.error_at(8, "format version 0 is invalid");
    if (!in.read(header_size, "header size", error) || !in.read(rec.frame_rate, "frame rate", error) ||
        !in.read(frame_count, "frame count", error) || !in.read(joint_count, "joint count", error) ||
        !in.read(frame_size, "frame size", error))
        return error;
    if (!sane_frame_rate(rec.frame_rate))
        return in.error_at(16, "frame rate " + std::to_string(rec.frame_rate) + " Hz is not a plausible rate (" +
                                   std::to_string(static_cast<int>(kMinFrameRate)) + "-" +
                                   std::to_string(static_cast<int>(kMaxFrameRate)) + " Hz)");
    if (joint_count != kJointCount)
        return in.error_at(28, "joint count " + std::to_string(joint_count) + ", expected " +
                                   std::to_string(kJointCount) + " (SMPL-22)");
    if (frame_size != kFrameSize)
        return in.error_at(32, "frame size " + std::to_string(frame_size) + " does not add up: " +
                                   std::to_string(joint_count) + " joints need " + std::to_string(kFrameSize));
    if (!in.read(provenance_len, "provenance length", error) ||
        !in.read_string(rec.provenance, provenance_len, "provenance", error))
        return error;
    if (!in.read(licence_len, "licence length", error) || !in.read_string(rec.licence, licence_len, "licence", error))
        return error;
    if (header_size < in.offset() || header_size > bytes.size())
        return in.error_at(12, "header size " + std::to_string(header_size) + " does not add up (fields end at " +
                                   std::to_string(in.offset()) + ", file is " + std::to_string(bytes.size()) +
                                   " bytes)");
    const std::uint64_t expected = header_size + std::uint64_t(frame_count) * frame_size;
    if (bytes.size() < expected)
        return in.error_at(bytes.size(), "truncated: header promises " + std::to_string(frame_count) + " frames (" +
                                             std::to_string(expected) + " bytes), file ends after " +
                                             std::to_string((bytes.size() - header_size) / frame_size) +
                                             " whole frames");
    if (bytes.size() > expected)
        return in.error_at(expected, std::to_string(bytes.size() - expected) + " bytes after the last of " +
                                         std::to_string(frame_count) + " frames");

    in.seek(header_size);
    rec.frames.resize(frame_count);
    for (std::uint32_t f = 0; f < frame_count; ++f) {
        LocalPose& pose = rec.frames[f];
        for (int j = 0; j < kJointCount; ++j) {
            const std::size_t at = in.offset();
            float wxyz[4];
            if (!in.read(wxyz, "rotation", error)) return error;
            const Eigen::Quaternionf q(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
            if (!q.coeffs().allFinite())
                return in.error_at(at, "frame " + std::to_string(f) + ", joint " + std::string(kJointNames[j]) +
                                           ": rotation is NaN or Inf");
            if (std::abs(q.norm() - 1.0f) > kUnitTolerance)
                return in.error_at(at, "frame " + std::to_string(f) + ", joint " + std::string(kJointNames[j]) +
                                           ": rotation is not a unit quaternion (norm " + std::to_string(q.norm()) +
                                           ")");
            pose.rotations[j] = q.normalized();
        }
        const std::size_t at = in.offset();
        float xyz[3];
        if (!in.read(xyz, "root position", error)) return error;
        pose.root_position = Eigen::Vector3f(xyz[0], xyz[1], xyz[2]);
        if (!pose.root_position.allFinite())
            return in.error_at(at, "frame " + std::to_string(f) + ": root position is NaN or Inf");
    }
    return rec;
}

Result<Recording> read_recording(const std::filesystem::path& path)
{
    auto bytes = read_file(path);
    if (!bytes) return bytes.error();
    return parse_recording(*bytes, path.string());
}

Status write_recording(const Recording& recording, const std::filesystem::path& path)
{
    // The reader's checks are the one definition of a valid recording: what
    // it would refuse is never written.
    const std::vector<std::byte> bytes = serialize_recording(recording);
    if (Result<Recording> check = parse_recording(bytes, "the recording"); !check)
        return Error{path.string() + ": not written: " + check.error().message};
    return write_file_atomically(path, bytes);
}

namespace {

LocalPose interpolate(const LocalPose& a, const LocalPose& b, float t)
{
    LocalPose out;
    for (int j = 0; j < kJointCount; ++j) out.rotations[j] = a.rotations[j].slerp(t, b.rotations[j]);
    out.root_position = (1.0f - t) * a.root_position + t * b.root_position;
    return out;
}

// Source frame `s` (fractional) by linear interpolation, clamped to the ends.
LocalPose sample_at(const std::vector<LocalPose>& frames, double s)
{
    const double last = static_cast<double>(frames.size() - 1);
    s = std::clamp(s, 0.0, last);
    const auto i = static_cast<std::size_t>(std::floor(s));
    if (i + 1 >= frames.size()) return frames.back();
    return interpolate(frames[i], frames[i + 1], static_cast<float>(s - i));
}

// Triangle-filtered pose around source frame `s` with half-width `radius`
// frames. Quaternions are averaged after aligning their signs with the
// centre sample, which is accurate for the small spread within one window.
LocalPose filtered_at(const std::vector<LocalPose>& frames, double s, double radius)
{
    const LocalPose centre = sample_at(frames, s);
    LocalPose out;
    Eigen::Vector4f sums[kJointCount];
    for (auto& v : sums) v.setZero();
    Eigen::Vector3f position_sum = Eigen::Vector3f::Zero();
    double weight_sum = 0.0;
    const auto last = static_cast<long>(frames.size()) - 1;
    for (long k = static_cast<long>(std::ceil(s - radius)); k <= static_cast<long>(std::floor(s + radius)); ++k) {
        const double w = 1.0 - std::abs(k - s) / radius;
        if (w <= 0.0) continue;
        const LocalPose& f = frames[std::clamp(k, 0L, last)];
        for (int j = 0; j < kJointCount; ++j) {
            Eigen::Vector4f q = f.rotations[j].coeffs();
            if (q.dot(centre.rotations[j].coeffs()) < 0.0f) q = -q;
            sums[j] += static_cast<float>(w) * q;
        }
        position_sum += static_cast<float>(w) * f.root_position;
        weight_sum += w;
    }
    for (int j = 0; j < kJointCount; ++j) out.rotations[j].coeffs() = sums[j].normalized();
    out.root_position = position_sum / static_cast<float>(weight_sum);
    return out;
}

}  // namespace

Recording resample(const Recording& recording, double frame_rate)
{
    Recording out{frame_rate, recording.provenance, recording.licence, {}};
    if (recording.frames.empty()) return out;
    const double ratio = recording.frame_rate / frame_rate;  // source frames per output frame
    const auto count = static_cast<std::size_t>(std::floor((recording.frames.size() - 1) / ratio + 1e-9)) + 1;
    out.frames.reserve(count);
    for (std::size_t i = 0; i < count; ++i) {
        const double s = i * ratio;
        out.frames.push_back(ratio > 1.0 + 1e-9 ? filtered_at(recording.frames, s, ratio)
                                                : sample_at(recording.frames, s));
    }
    return out;
}

std::vector<std::filesystem::path> recording_files(const std::filesystem::path& dir)
{
    std::vector<std::filesystem::path> files;
    for (const auto& entry : std::filesystem::recursive_directory_iterator(dir))
        if (entry.is_regular_file() && entry.path().extension() == ".rrec") files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    return files;
}

std::filesystem::path default_recording_path()
{
    return installed_or_source(RELIA_INSTALLED_RECORDING, RELIA_SOURCE_RECORDING);
}

}  // namespace relia::replay
