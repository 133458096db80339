// SPDX-License-Identifier: Apache-2.0
// Building the Bandai Namco train and test sets: unpack the archive into a
// cache once, convert every BVH file with the built-in joint map, and sort the
// recordings by the fixed test split.
#pragma once

#include "relia/replay/recording.hpp"

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace relia::data {

struct DatasetOptions {
    std::filesystem::path archive;  // bandai-namco-motion.tar.xz
    std::filesystem::path split;    // bandai-test-split.txt: test files, paths inside the archive
    std::filesystem::path output;   // gets train/ and test/
    std::filesystem::path cache;    // where the archive is unpacked (kept for the next run)
    double frame_rate = replay::kModelFrameRate;
    unsigned threads = 2;
    std::function<void(std::size_t done, std::size_t total)> progress;  // called from worker threads, serialised
};

// One retargeting check (RetargetReport::Check) over the files that measured it.
struct CheckSummary {
    std::string what;
    double median = 0.0, worst = 0.0, limit = 0.0;  // of the per-file medians
    int files_failed = 0;
};

struct DatasetSummary {
    std::size_t train_files = 0, test_files = 0;
    std::size_t train_frames = 0, test_frames = 0;  // at the output frame rate
    double mean_bone_error_deg = 0.0;               // mean over files of the per-file mean
    std::vector<CheckSummary> checks;               // each retargeting check over the files
    std::vector<std::string> suspicious_files;      // a failed check, a flagged bone or a warning
};

Result<DatasetSummary> build_bandai_dataset(const DatasetOptions& options);

// Unpacks a .tar.xz into `cache` unless a previous run completed there.
Status unpack_archive(const std::filesystem::path& archive, const std::filesystem::path& cache);

}  // namespace relia::data
