#include "facecap/core/file_io.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <sys/wait.h>
#include <unistd.h>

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

// Runs `body` with writes limited to `bytes` per file (EFBIG, as a full disk gives ENOSPC).
template <typename Body>
void WithFileSizeLimit(rlim_t bytes, Body body) {
  std::signal(SIGXFSZ, SIG_IGN);
  rlimit old_limit{};
  getrlimit(RLIMIT_FSIZE, &old_limit);
  rlimit small = old_limit;
  small.rlim_cur = bytes;
  setrlimit(RLIMIT_FSIZE, &small);
  body();
  setrlimit(RLIMIT_FSIZE, &old_limit);
}

size_t FilesIn(const std::string& dir) {
  return static_cast<size_t>(std::distance(std::filesystem::directory_iterator(dir), {}));
}

TEST(AtomicFileWriter, StreamsAndAppearsOnlyAtCommit) {
  const std::string dir = ScratchDir("atomic_stream");
  WriteFileAtomically(dir + "/a.csv", "old\n");
  AtomicFileWriter out(dir + "/a.csv");
  EXPECT_NE(out.temporary_path().find(".facecap-partial-"), std::string::npos) << out.temporary_path();
  std::string expected;
  for (int i = 0; i < 20000; ++i) {  // ~200 kB through the 64 kB buffer, in small and one large piece
    const std::string line = "row " + std::to_string(i) + "\n";
    out.Write(line);
    expected += line;
  }
  const std::string big(100000, 'z');
  out.Write(big);
  expected += big;
  EXPECT_EQ(ReadFileText(dir + "/a.csv"), "old\n");  // still the old file until the commit
  EXPECT_EQ(out.bytes_written(), expected.size());
  out.Commit();
  EXPECT_EQ(ReadFileText(dir + "/a.csv"), expected);
  EXPECT_EQ(FilesIn(dir), 1u);
  EXPECT_THROW(out.Write("more"), Error);  // committed: no more writes
  EXPECT_THROW(out.Commit(), Error);
}

TEST(AtomicFileWriter, AWriterDroppedBeforeCommitLeavesTheOldFile) {
  const std::string dir = ScratchDir("atomic_drop");
  WriteFileAtomically(dir + "/m.csv", "good\n");
  try {
    AtomicFileWriter out(dir + "/m.csv");
    out.Write("partial rows of a run that fails at frame 10\n");
    throw Error("frame 10: truncated PNG");
  } catch (const Error&) {
  }
  EXPECT_EQ(ReadFileText(dir + "/m.csv"), "good\n");
  EXPECT_EQ(FilesIn(dir), 1u);
  AtomicFileWriter moved;
  {
    AtomicFileWriter out(dir + "/m.csv");
    out.Write("x");
    moved = std::move(out);
  }
  EXPECT_TRUE(moved.is_open());
  moved.Abandon();
  EXPECT_EQ(FilesIn(dir), 1u);
  EXPECT_EQ(ReadFileText(dir + "/m.csv"), "good\n");
}

TEST(AtomicFileWriter, AFullDiskMidStreamKeepsTheOldFileAndSaysWhy) {
  const std::string dir = ScratchDir("atomic_full");
  WriteFileAtomically(dir + "/m.trc", "previous\n");
  std::string message;
  WithFileSizeLimit(4096, [&] {
    try {
      AtomicFileWriter out(dir + "/m.trc");
      for (int i = 0; i < 10000; ++i) out.Write("a line of marker data\n");
      out.Commit();
    } catch (const Error& e) {
      message = e.what();
    }
  });
  EXPECT_NE(message.find("m.trc: write failed"), std::string::npos) << message;
  EXPECT_NE(message.find("File too large"), std::string::npos) << message;
  EXPECT_NE(message.find("m.trc is unchanged"), std::string::npos) << message;
  EXPECT_EQ(ReadFileText(dir + "/m.trc"), "previous\n");
  EXPECT_EQ(FilesIn(dir), 1u);
}

TEST(AtomicFileWriter, StaleTemporariesOfEndedProcessesAreRemoved) {
  const std::string dir = ScratchDir("atomic_stale");
  const pid_t child = fork();
  if (child == 0) _exit(0);
  ASSERT_GT(child, 0);
  waitpid(child, nullptr, 0);  // a pid that has ended: its temporaries are stale
  const std::string stale = dir + "/rig.yml" + kPartialFileMarker + std::to_string(child) + "-0";
  const std::string live = dir + "/rig.yml" + kPartialFileMarker + std::to_string(getpid()) + "-99";
  const std::string other = dir + "/other.yml" + kPartialFileMarker + std::to_string(child) + "-0";
  for (const auto& p : {stale, live, other}) testing::WriteText(p, "half");
  WriteFileAtomically(dir + "/rig.yml", "new rig\n");
  EXPECT_FALSE(std::filesystem::exists(stale));
  EXPECT_TRUE(std::filesystem::exists(live));   // this process still runs: maybe another writer
  EXPECT_TRUE(std::filesystem::exists(other));  // another target's: cleaned when that one is written
  EXPECT_EQ(ReadFileText(dir + "/rig.yml"), "new rig\n");
  EXPECT_EQ(RemoveStalePartialFiles(dir + "/other.yml"), 1);
  EXPECT_EQ(RemoveStalePartialFiles(dir + "/missing/x.yml"), 0);  // never throws
}

TEST(AtomicFileWriter, DegenerateTargetsAreRefusedWithTheirName) {
  const std::string dir = ScratchDir("atomic_bad");
  EXPECT_THROW(AtomicFileWriter(""), Error);
  std::filesystem::create_directories(dir + "/sub");
  try {
    AtomicFileWriter out(dir + "/sub");  // a folder: the rename over it fails at Commit
    out.Write("x");
    out.Commit();
    ADD_FAILURE() << "renaming a file over a folder must fail";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("sub: cannot replace the file"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(std::filesystem::is_directory(dir + "/sub"));
  EXPECT_EQ(FilesIn(dir), 1u);
}

}  // namespace
}  // namespace facecap
