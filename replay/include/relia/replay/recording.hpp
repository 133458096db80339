// SPDX-License-Identifier: Apache-2.0
// The Relia motion recording (.rrec): body motion at a fixed frame rate, as
// the 22 SMPL local joint rotations plus the pelvis position per frame.
// Tracker poses are derived from it by forward kinematics, never stored.
//
// Layout, version 1, all little-endian:
//   offset  size  field
//   0       8     magic "RELIAREC"
//   8       4     u32 format version (1)
//   12      4     u32 header size: bytes before the first frame
//   16      8     f64 frame rate, Hz (> 0)
//   24      4     u32 frame count
//   28      4     u32 joint count (22)
//   32      4     u32 frame size in bytes (joint count * 16 + 12)
//   36      4     u32 provenance length P, then P bytes of UTF-8 (where the motion came from)
//   40+P    4     u32 licence length L, then L bytes of UTF-8 (the source's licence)
//   header  ...   frames: per joint a unit quaternion w x y z (f32), then the
//                 pelvis position x y z (f32, metres, project world frame)
// A reader accepts any header size at least as large as the fields it knows
// (room for later minor additions) and rejects a newer format version.
#pragma once

#include "relia/core/result.hpp"
#include "relia/core/skeleton.hpp"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace relia::replay {

inline constexpr std::uint32_t kRecordingVersion = 1;
inline constexpr char kRecordingMagic[8] = {'R', 'E', 'L', 'I', 'A', 'R', 'E', 'C'};
inline constexpr double kModelFrameRate = 60.0;
// The frame rates any recording, importer, replay or daemon accepts: beyond
// them a period overflows, a resample explodes or collapses to one frame.
inline constexpr double kMinFrameRate = 1.0;
inline constexpr double kMaxFrameRate = 1000.0;
inline bool sane_frame_rate(double hz) { return hz >= kMinFrameRate && hz <= kMaxFrameRate; }  // false for NaN

struct Recording {
    double frame_rate = kModelFrameRate;
    std::string provenance;
    std::string licence;
    std::vector<LocalPose> frames;

    double duration_s() const { return frames.empty() ? 0.0 : (frames.size() - 1) / frame_rate; }
};

std::vector<std::byte> serialize_recording(const Recording& recording);
// `name` appears in error messages (usually the file path).
Result<Recording> parse_recording(std::span<const std::byte> bytes, std::string_view name);

Result<Recording> read_recording(const std::filesystem::path& path);
// Writes to a temporary file beside `path` and renames it into place, so a
// failed write never leaves a truncated recording behind.
Status write_recording(const Recording& recording, const std::filesystem::path& path);

// Every .rrec file under `dir` (recursively), sorted by path.
std::vector<std::filesystem::path> recording_files(const std::filesystem::path& dir);

// The bundled sample recording: installed, or else in this source tree.
std::filesystem::path default_recording_path();

// Resampled to `frame_rate`: slerp/lerp between neighbouring frames when
// upsampling; when downsampling, a triangle low-pass filter as wide as the
// rate ratio before sampling, so motion faster than the new Nyquist rate does
// not alias. Frame i of the result is at time i / frame_rate.
Recording resample(const Recording& recording, double frame_rate);

}  // namespace relia::replay
