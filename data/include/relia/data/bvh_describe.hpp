// SPDX-License-Identifier: Apache-2.0
// `relia convert bvh --describe`: what writing a joint map needs, read off a
// frame where the actor stands with arms hanging.
#pragma once

#include "relia/data/bvh.hpp"
#include "relia/data/joint_map.hpp"

#include <string>

namespace relia::data {

// The hierarchy, and per joint where its local axes and its bone point in
// body directions (left, up, forward from the hip line and the file's +Y)
// at `frame`. With a map, each mapped joint also gets the map line its
// axes suggest (a signed axis triple, and `rotate` where they sit more than
// 10 degrees off every axis).
Result<std::string> describe_bvh(const BvhMotion& motion, int frame, const JointMap* map);

}  // namespace relia::data
