// Writes a synthetic BVH file on the Bandai Namco skeleton (joint names and
// axes), for the command-line tests: write_fixture OUT.bvh
#include "synthetic_bvh.hpp"

#include <fstream>
#include <iostream>

int main(int argc, char** argv)
{
    if (argc != 2) {
        std::cerr << "usage: write_fixture OUT.bvh\n";
        return 2;
    }
    std::mt19937 rng(42);
    const auto rig = relia::testing::SyntheticRig::bandai();
    std::ofstream(argv[1]) << rig.bvh(relia::testing::random_poses(rig, 30, 0.6, rng), 1.0 / 30.0);
    return 0;
}
