#include "facecap/core/file_io.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>
#include <filesystem>

#include "facecap/core/error.h"
#include "test_util.h"

namespace facecap {
namespace {

using testing::ScratchDir;

TEST(WriteFileAtomically, WritesAndReplaces) {
  const std::string dir = ScratchDir("file_io_write");
  WriteFileAtomically(dir + "/a.txt", "first");
  EXPECT_EQ(ReadFileText(dir + "/a.txt"), "first");
  WriteFileAtomically(dir + "/a.txt", std::string("second\0bytes", 12));
  EXPECT_EQ(ReadFileText(dir + "/a.txt"), std::string("second\0bytes", 12));
  WriteFileAtomically(dir + "/empty.txt", "");
  EXPECT_EQ(ReadFileText(dir + "/empty.txt"), "");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 2);  // no temporaries left
}

TEST(WriteFileAtomically, AFullDiskKeepsTheOldFileAndSaysWhy) {
  const std::string dir = ScratchDir("file_io_full");
  WriteFileAtomically(dir + "/a.txt", "old");
  // A file size limit fails writes as a full disk does (EFBIG instead of ENOSPC).
  std::signal(SIGXFSZ, SIG_IGN);
  rlimit old_limit{};
  getrlimit(RLIMIT_FSIZE, &old_limit);
  rlimit small = old_limit;
  small.rlim_cur = 1024;
  setrlimit(RLIMIT_FSIZE, &small);
  std::string message;
  try {
    WriteFileAtomically(dir + "/a.txt", std::string(100000, 'x'));
  } catch (const Error& e) {
    message = e.what();
  }
  setrlimit(RLIMIT_FSIZE, &old_limit);
  EXPECT_NE(message.find("write failed"), std::string::npos) << message;
  EXPECT_NE(message.find("a.txt is unchanged"), std::string::npos) << message;
  EXPECT_EQ(ReadFileText(dir + "/a.txt"), "old");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 1);
}

TEST(WriteFileAtomically, BadPathsAreNamed) {
  const std::string dir = ScratchDir("file_io_bad");
  try {
    WriteFileAtomically(dir + "/missing/a.txt", "x");
    ADD_FAILURE() << "a missing folder must fail";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing/a.txt"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadFileText(dir + "/nope.txt"), Error);
  EXPECT_THROW(RenameFile(dir + "/nope.txt", dir + "/b.txt"), Error);
}

}  // namespace
}  // namespace facecap
