// Fuzz target: BVH files, then retargeting with a map of the file's own root
// (so random hierarchies get past the joint names). Whatever the text, no
// crash, an error names the file, and a retargeted recording is one the
// recording reader accepts.
#include "fuzz_check.hpp"

#include "relia/data/bvh.hpp"
#include "relia/data/retarget.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace relia;
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    const Result<data::BvhMotion> motion = data::parse_bvh(text, "fuzz.bvh");
    if (fuzz::refused(motion, "fuzz.bvh")) return 0;
    fuzz::check(motion->frame_count > 0 && !motion->joints.empty());
    fuzz::check(replay::sane_frame_rate(motion->frame_rate()));
    const Result<data::JointMap> map = data::parse_joint_map("pelvis " + motion->joints[0].name + "\n", "root.map");
    if (!map) return 0;  // a root name the map format cannot spell (e.g. with '#')
    const Result<data::Retargeted> retargeted = data::retarget(*motion, *map);
    if (!retargeted) return 0;
    const auto bytes = replay::serialize_recording(retargeted->recording);
    const bool finite = replay::parse_recording(bytes, "retargeted").ok();
    // Huge but finite offsets can overflow to Inf in forward kinematics: the
    // reader must then refuse what write_recording would refuse too.
    fuzz::check(finite || !replay::write_recording(retargeted->recording, "/nonexistent/never-written.rrec"));
    return 0;
}
