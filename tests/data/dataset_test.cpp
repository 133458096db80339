// SPDX-License-Identifier: Apache-2.0
#include "relia/data/dataset.hpp"

#include "synthetic_bvh.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>

using namespace relia;
using namespace relia::replay;
using namespace relia::data;
namespace fs = std::filesystem;

namespace {

// A miniature of the Bandai archive: a dataset/.../data folder of BVH files
// on the Bandai rig, packed as .tar.xz with the real tar.
fs::path make_archive(const fs::path& root, const std::vector<std::string>& names)
{
    const fs::path data = root / "src" / "dataset" / "Bandai-Namco-Research-Motiondataset-2" / "data";
    fs::create_directories(data);
    std::mt19937 rng(8);
    const auto rig = relia::testing::SyntheticRig::bandai();
    for (const auto& name : names)
        std::ofstream(data / name) << rig.bvh(relia::testing::random_poses(rig, 16, 0.4, rng), 1.0 / 30.0);
    const fs::path archive = root / "mini.tar.xz";
    const std::string command = "tar -cJf " + archive.string() + " -C " + (root / "src").string() + " dataset";
    EXPECT_EQ(std::system(command.c_str()), 0);
    return archive;
}

}  // namespace

TEST(Dataset, SplitsByTheTestListAndConvertsEveryFile)
{
    const fs::path root = fs::path(::testing::TempDir()) / "relia-dataset-test";
    fs::remove_all(root);
    const std::vector<std::string> names = {"dataset-2_walk_normal_001.bvh", "dataset-2_walk_normal_010.bvh",
                                            "dataset-2_run_normal_002.bvh"};
    DatasetOptions options;
    options.archive = make_archive(root, names);
    options.split = root / "split.txt";
    std::ofstream(options.split)
        << "dataset/Bandai-Namco-Research-Motiondataset-2/data/dataset-2_walk_normal_010.bvh\n";
    options.output = root / "out";
    options.cache = root / "cache";
    std::size_t calls = 0;
    options.progress = [&](std::size_t done, std::size_t total) {
        ++calls;
        EXPECT_LE(done, total);
    };
    auto summary = build_bandai_dataset(options);
    ASSERT_TRUE(summary) << summary.error().message;
    EXPECT_EQ(summary->train_files, 2u);
    EXPECT_EQ(summary->test_files, 1u);
    EXPECT_EQ(summary->test_frames, 31u);  // 16 frames at 30 Hz -> 31 at 60 Hz
    EXPECT_EQ(calls, 3u);
    EXPECT_LT(summary->mean_bone_error_deg, 0.01);
    EXPECT_TRUE(fs::exists(options.output / "test" / "dataset-2_walk_normal_010.rrec"));
    EXPECT_TRUE(fs::exists(options.output / "train" / "dataset-2_run_normal_002.rrec"));
    auto rec = read_recording(options.output / "train" / "dataset-2_walk_normal_001.rrec");
    ASSERT_TRUE(rec) << rec.error().message;
    EXPECT_NE(rec->licence.find("CC BY-NC 4.0"), std::string::npos);
    EXPECT_NE(rec->provenance.find("dataset-2_walk_normal_001.bvh"), std::string::npos);

    // A second run reuses the unpacked cache, even with the archive gone.
    fs::remove(options.archive);
    EXPECT_TRUE(build_bandai_dataset(options));
}

TEST(Dataset, ASplitNamingFilesNotInTheArchiveIsAnError)
{
    const fs::path root = fs::path(::testing::TempDir()) / "relia-dataset-test-2";
    fs::remove_all(root);
    DatasetOptions options;
    options.archive = make_archive(root, {"dataset-2_walk_normal_001.bvh"});
    options.split = root / "split.txt";
    std::ofstream(options.split) << "dataset/elsewhere/nothing.bvh\n";
    options.output = root / "out";
    options.cache = root / "cache";
    auto summary = build_bandai_dataset(options);
    ASSERT_FALSE(summary);
    EXPECT_NE(summary.error().message.find("1 test files are not in the archive"), std::string::npos)
        << summary.error().message;
}

// --cache naming a folder of the user's: refused, and nothing in it touched.
// Only a folder this tool made and marked is ever replaced.
TEST(Dataset, NeverDeletesAFolderItDidNotMake)
{
    const fs::path root = fs::path(::testing::TempDir()) / "relia-dataset-cache-test";
    fs::remove_all(root);
    const fs::path archive = make_archive(root, {"dataset-2_walk_normal_001.bvh"});
    const fs::path mine = root / "my-thesis";
    fs::create_directories(mine);
    std::ofstream(mine / "chapter1.tex") << "months of work";
    const Status status = unpack_archive(archive, mine);
    ASSERT_FALSE(status);
    EXPECT_NE(status.error().message.find(mine.string() + ": exists and was not made by relia dataset build"),
              std::string::npos)
        << status.error().message;
    EXPECT_TRUE(fs::exists(mine / "chapter1.tex"));
    // Nor a folder that happens to be called like the tool's work folder.
    fs::create_directories(root / "cache.partial");
    std::ofstream(root / "cache.partial" / "notes.txt") << "mine too";
    EXPECT_FALSE(unpack_archive(archive, root / "cache"));
    EXPECT_TRUE(fs::exists(root / "cache.partial" / "notes.txt"));
    // An empty folder is fine to use.
    fs::create_directories(root / "empty");
    EXPECT_TRUE(unpack_archive(archive, root / "empty"));
}
