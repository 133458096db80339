// Whole-file reads refuse what is not a regular file, with a message, and
// never hang or size a buffer from a bogus length.
#include "relia/core/file_io.hpp"

#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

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
