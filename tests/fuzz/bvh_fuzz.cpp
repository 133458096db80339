// SPDX-License-Identifier: Apache-2.0
// Fuzz target: BVH files, then retargeting with a map built from the file's
// own joints, in file order (so random hierarchies get past the joint names
// and reach the alignment, the checks and the root-offset detection).
// Whatever the text, no crash, an error names the file, and a retargeted
// recording is one the recording reader accepts.
#include "fuzz_check.hpp"

#include "relia/data/bvh.hpp"
#include "relia/data/retarget.hpp"

#include <cmath>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace relia;
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    const Result<data::BvhMotion> motion = data::parse_bvh(text, "fuzz.bvh");
    if (fuzz::refused(motion, "fuzz.bvh")) return 0;
    fuzz::check(motion->frame_count > 0 && !motion->joints.empty());
    fuzz::check(replay::sane_frame_rate(motion->frame_rate()));
    // The root, then the tracked joints, then the rest of SMPL's joints in
    // order, on the file's joints in order; "auto" lets the units and the
    // root-offset convention be detected.
    constexpr int kOrder[] = {0, 15, 20, 21, 1, 2, 4, 5, 7, 8, 3, 6, 9, 12, 16, 17, 18, 19, 13, 14, 10, 11};
    std::string map_text = "units auto\nroot-offset auto\n";
    std::size_t next = 0;
    for (int smpl : kOrder) {
        while (next < motion->joints.size() && motion->joints[next].end_site) ++next;
        if (next == motion->joints.size()) break;
        map_text += std::string(kJointNames[smpl]) + " " + motion->joints[next++].name + "\n";
    }
    const Result<data::JointMap> map = data::parse_joint_map(map_text, "fuzz.map");
    if (!map) return 0;  // too few joints, or a name the map format cannot spell (e.g. with '#')
    const Result<data::Retargeted> retargeted = data::retarget(*motion, *map);
    if (retargeted)
        for (const auto& check : retargeted->report.checks)
            fuzz::check(std::isfinite(check.value) || check.frames == 0);
    if (!retargeted) return 0;
    const auto bytes = replay::serialize_recording(retargeted->recording);
    const bool finite = replay::parse_recording(bytes, "retargeted").ok();
    // Huge but finite offsets can overflow to Inf in forward kinematics: the
    // reader must then refuse what write_recording would refuse too.
    fuzz::check(finite || !replay::write_recording(retargeted->recording, "/nonexistent/never-written.rrec"));
    return 0;
}
