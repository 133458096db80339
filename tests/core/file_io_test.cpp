// SPDX-License-Identifier: Apache-2.0
// Whole-file reads refuse what is not a regular file, with a message, and
// never hang or size a buffer from a bogus length.
#include "relia/core/file_io.hpp"

#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <span>

using namespace relia;
namespace fs = std::filesystem;

namespace {

class FileIo : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir_ = fs::path(::testing::TempDir()) / ("relia-file-io-" + std::to_string(getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path dir_;
};

TEST_F(FileIo, ReadsARegularFile)
{
    std::ofstream(dir_ / "a.bin") << "abc";
    const auto bytes = read_file(dir_ / "a.bin");
    ASSERT_TRUE(bytes) << bytes.error().message;
    EXPECT_EQ(bytes->size(), 3u);
    std::ofstream(dir_ / "empty.bin");
    EXPECT_TRUE(read_file(dir_ / "empty.bin"));
}

TEST_F(FileIo, RefusesADirectoryAFifoAndAMissingFile)
{
    const auto directory = read_file(dir_);
    ASSERT_FALSE(directory);
    EXPECT_EQ(directory.error().message, dir_.string() + ": is a directory, not a file");

    // A FIFO with no writer: opening it must not block, reading it must not hang.
    ASSERT_EQ(mkfifo((dir_ / "fifo").c_str(), 0600), 0);
    const auto fifo = read_file(dir_ / "fifo");
    ASSERT_FALSE(fifo);
    EXPECT_EQ(fifo.error().message, (dir_ / "fifo").string() + ": is not a regular file (a FIFO, socket or device)");

    const auto missing = read_file(dir_ / "missing");
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.error().message, (dir_ / "missing").string() + ": cannot open: No such file or directory");
}

TEST_F(FileIo, WritingOntoAFolderSaysWhyAndLeavesNoTemporaryFile)
{
    // It used to say "cannot move the written file into place: Success":
    // the clean-up's error code overwrote the rename's.
    fs::create_directories(dir_ / "out");
    const std::byte data[3]{};
    const Status written = write_file_atomically(dir_ / "out", data);
    ASSERT_FALSE(written);
    EXPECT_NE(written.error().message.find("cannot move the written file into place: Is a directory"),
              std::string::npos)
        << written.error().message;
    EXPECT_NE(written.error().message.find("(it is a folder: name a file)"), std::string::npos);
    EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);  // only out/
}

// A temporary name that another user can predict (it was "<file>.tmp.<pid>")
// lets them plant a link there, through which the writer rewrites a file of
// its own elsewhere, or a FIFO, on which the writer blocks for ever.
TEST_F(FileIo, WritingNeverFollowsALinkNorOpensAFifoPlantedBesideTheFile)
{
    const fs::path victim = dir_ / "victim";
    std::ofstream(victim) << "root's own";
    const fs::path file = dir_ / "calibration.toml";
    fs::create_symlink(victim, file.string() + ".tmp." + std::to_string(getpid()));
    ASSERT_EQ(mkfifo((file.string() + ".tmp.fifo").c_str(), 0600), 0);
    const std::string text = "height = 1.8\n";
    ASSERT_TRUE(write_file_atomically(file, std::as_bytes(std::span(text.data(), text.size()))));
    EXPECT_EQ(fs::file_size(victim), 10u);  // "root's own", untouched
    EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(file)));
    EXPECT_EQ(fs::file_size(file), text.size());

    // The file itself planted as a link: replaced by the new file, the link's target untouched.
    fs::remove(file);
    fs::create_symlink(victim, file);
    ASSERT_TRUE(write_file_atomically(file, std::as_bytes(std::span(text.data(), text.size()))));
    EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(file)));
    EXPECT_EQ(fs::file_size(victim), 10u);
    // No temporary left behind: the victim, the file and the two planted names.
    EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 4);
}

TEST_F(FileIo, AFileOverTheCallersLimitIsRefusedBeforeItIsRead)
{
    const fs::path big = dir_ / "big.toml";
    std::ofstream(big) << std::string((std::size_t{1} << 20) + 1, '#');
    const auto refused = read_file(big, kMaxTextFileBytes);
    ASSERT_FALSE(refused);
    EXPECT_EQ(refused.error().message,
              big.string() + ": 1048577 bytes, more than the 1 MiB a file of this kind may have");
    EXPECT_TRUE(read_file(big));  // the general limit is larger
}

TEST_F(FileIo, AFolderOthersMayWriteInIsNotOwn)
{
    EXPECT_TRUE(check_own_folder(dir_, 0700, false, "fix it"));
    EXPECT_TRUE(check_own_folder(dir_ / "missing", 0700, false, "fix it"));  // made later
    ASSERT_EQ(chmod(dir_.c_str(), 0777), 0);
    const Status shared = check_own_folder(dir_, 0700, false, "fix it");
    ASSERT_FALSE(shared);
    EXPECT_NE(shared.error().message.find("that no one else may write in (it is a folder of uid " +
                                          std::to_string(geteuid()) + ", mode 0777): fix it"),
              std::string::npos)
        << shared.error().message;
    fs::create_directories(dir_ / "real");
    fs::create_directory_symlink(dir_ / "real", dir_ / "link");
    EXPECT_FALSE(check_own_folder(dir_ / "link", 0700, false, "fix it"));  // a link, not a folder
    EXPECT_TRUE(check_own_folder(dir_ / "made", 0700, true, "fix it"));
    EXPECT_EQ(fs::status(dir_ / "made").permissions() & fs::perms::all, fs::perms::owner_all);
}

TEST_F(FileIo, InstalledOrSourceNeverThrows)
{
    // A path whose parent cannot be searched makes std::filesystem::exists throw.
    fs::create_directories(dir_ / "locked");
    std::ofstream(dir_ / "locked" / "x");
    fs::permissions(dir_ / "locked", fs::perms::none);
    EXPECT_EQ(installed_or_source(dir_ / "locked" / "x", dir_ / "source"),
              geteuid() == 0 ? dir_ / "locked" / "x" : dir_ / "source");
    fs::permissions(dir_ / "locked", fs::perms::owner_all);
}

}  // namespace
