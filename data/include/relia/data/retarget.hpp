// SPDX-License-Identifier: Apache-2.0
// Retargeting BVH motion onto the SMPL-22 skeleton, driven by a joint map
// (relia/data/joint_map.hpp, docs/joint-maps.md).
//
// SMPL joints the map leaves out (e.g. spine2 on a two-joint spine) keep the
// identity local rotation. Each mapped joint's constant rest alignment is its
// map frame corrected by the smallest rotation that makes its SMPL bones
// point along the source bones (a least-squares fit where a joint has
// several), unless the map says `exact`; the pelvis is aligned by the hip
// line and the map's up axis, not by the lumbar bone, whose lean is body
// shape. The root follows the hips, scaled by the ratio of SMPL to source leg
// length.
//
// The report measures what a wrong map changes and the alignment cannot hide
// (RetargetReport::checks): the pelvis and head frames against the body's
// own frame (hip or shoulder line and spine), the hands against the forearm,
// the elbow and knee hinge axes against SMPL's, where the head sits over
// the hips and the body's up direction; plus each bone's direction and warnings for what
// converts but looks wrong (feet off the floor, an implausible scale,
// unmapped legs).
#pragma once

#include "relia/data/bvh.hpp"
#include "relia/data/joint_map.hpp"
#include "relia/replay/recording.hpp"

#include <string>
#include <vector>

namespace relia::data {

struct RetargetReport {
    struct Bone {
        int from = 0, to = 0;  // SMPL joints
        double mean_deg = 0.0, max_deg = 0.0;
        int frames = 0;  // frames where the source bone has a length to compare
        bool flagged() const { return frames == 0 || mean_deg > kBoneLimitDeg; }
    };
    // One angle (degrees) a correct map keeps small, over the frames where
    // it is defined (standing frames, bent elbows...): its 10th percentile,
    // which motion hardly moves and a wrong map cannot bring down.
    struct Check {
        std::string what;
        double value = 0.0, limit = 0.0;
        int frames = 0;
        // A NaN (from a skeleton too large to measure) fails too: it proves nothing.
        bool failed() const { return frames > 0 && !(value <= limit); }
    };
    static constexpr double kBoneLimitDeg = 10.0;

    std::vector<Bone> bones;  // angle between each SMPL bone and its source bone
    std::vector<Check> checks;
    std::vector<std::string> warnings;
    double units_to_metres = 1.0;
    double leg_scale = 1.0;
    double foot_height_m = 0.0;  // median over frames of the lowest foot joint's height
    bool positions_add_to_offset = false;
    int frames = 0;

    double mean_bone_error_deg() const;
    int failed_checks() const;
    // Anything a person should look at: a failed check, a flagged bone, a warning.
    bool suspicious() const;
};

struct Retargeted {
    replay::Recording recording;
    RetargetReport report;
};

// The recording is resampled to `frame_rate`; the report is measured at the
// source rate. `motion.positions_add_to_offset` is set from the map (or, for
// root-offset auto, from where the feet land).
Result<Retargeted> retarget(BvhMotion motion, const JointMap& map, double frame_rate = replay::kModelFrameRate);

// A table people read to spot a bad joint map: per bone, per check, warnings.
std::string format_report(const RetargetReport& report);

}  // namespace relia::data
