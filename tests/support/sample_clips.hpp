// SPDX-License-Identifier: Apache-2.0
// Training clips for the trainer's tests: the bundled recording cut into clips of 400 frames.
#pragma once

#include "relia/replay/recording.hpp"
#include "relia/train/trainer.hpp"

#include <gtest/gtest.h>

#include <filesystem>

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

// A short run of the tiny config on those clips, for the trainer's tests.
inline train::TrainOptions tiny_options(const std::filesystem::path& dir, int iterations)
{
    train::TrainOptions o;
    o.config = *model::find_config("tiny");
    o.run_dir = dir;
    o.iterations = iterations;
    o.batch = 8;
    o.length = 16;
    o.learning_rate = 3e-3;
    o.log_every = 10;
    o.validate_every = 1000;
    o.checkpoint_every = 10;
    o.validation_share = 4;
    o.validation_clips = 1;
    return o;
}

}  // namespace relia::testing
