// SPDX-License-Identifier: Apache-2.0
// Writes a synthetic BVH file on a built-in rig's skeleton (joint names and
// axes; Bandai Namco's by default), for the command-line tests:
// write_fixture OUT.bvh [bandai|cmu|mixamo]
#include "synthetic_bvh.hpp"

#include "relia/data/joint_map.hpp"

#include <fstream>
#include <iostream>
#include <string>

int main(int argc, char** argv)
{
    const std::string rig_name = argc == 3 ? argv[2] : "bandai";
    const auto map = relia::data::builtin_joint_map_text(rig_name);
    if ((argc != 2 && argc != 3) || !map) {
        std::cerr << "usage: write_fixture OUT.bvh [bandai|cmu|mixamo]\n";
        return 2;
    }
    std::mt19937 rng(42);
    const auto rig =
        rig_name == "bandai" ? relia::testing::SyntheticRig::bandai() : relia::testing::SyntheticRig::from_map(*map);
    std::ofstream(argv[1]) << rig.bvh(relia::testing::anatomical_poses(rig, 30, rng), 1.0 / 30.0);
    return 0;
}
