// SPDX-License-Identifier: Apache-2.0
// Fuzz target: .rrec recordings, then resampling to the model's rate and
// writing them back. An accepted recording has a sane rate, finite poses and
// unit quaternions, and survives resampling and a write/read round trip.
#include "fuzz_check.hpp"

#include "relia/replay/recording.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace relia;
    const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
    const Result<replay::Recording> recording = replay::parse_recording(bytes, "fuzz.rrec");
    if (fuzz::refused(recording, "fuzz.rrec")) return 0;
    fuzz::check(replay::sane_frame_rate(recording->frame_rate));
    for (const LocalPose& pose : recording->frames) {
        fuzz::check(pose.root_position.allFinite());
        for (const Eigen::Quaternionf& q : pose.rotations) fuzz::check(std::abs(q.norm() - 1.0f) < 1e-2f);
    }
    const replay::Recording resampled = replay::resample(*recording, replay::kModelFrameRate);
    fuzz::check(recording->frames.empty() == resampled.frames.empty());
    const auto again = replay::parse_recording(replay::serialize_recording(resampled), "resampled");
    fuzz::check(again.ok());
    return 0;
}
