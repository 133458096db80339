// Training clips for the trainer's tests: the bundled recording cut into clips of 400 frames.
#pragma once

#include "relia/replay/recording.hpp"
#include "relia/train/trainer.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace relia::testing {

inline std::vector<train::Clip> sample_clips()
{
    auto rec = replay::read_recording(RELIA_SAMPLE_RECORDING);
    EXPECT_TRUE(rec) << rec.error().message;
    std::vector<train::Clip> clips;
    for (std::size_t start = 0; start + 400 <= rec->frames.size(); start += 400)
        clips.push_back({"sample" + std::to_string(start),
                         std::vector<LocalPose>(rec->frames.begin() + start, rec->frames.begin() + start + 400)});
    return clips;
}

}  // namespace relia::testing
