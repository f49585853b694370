#include "facecap/core/frame_spool.h"

#include <gtest/gtest.h>

#include <sys/resource.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <thread>
#include <vector>

#include "facecap/core/error.h"

namespace facecap {
namespace {

std::vector<float> FrameValues(int64_t f, size_t n) {
  std::vector<float> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<float>(f) * 1000.0f + static_cast<float>(i) * 0.25f;
  return v;
}

TEST(FrameSpool, ReadsBackEveryFrameAsWritten) {
  FrameSpool spool(3 * 1000);
  for (int64_t f = 0; f < 40; ++f) {
    const std::vector<float> v = FrameValues(f, spool.floats_per_frame());
    EXPECT_EQ(spool.Append(v.data(), v.size()), f);
  }
  EXPECT_EQ(spool.frame_count(), 40);
  EXPECT_EQ(spool.bytes(), 40u * 3000 * sizeof(float));
  // In any order, from several threads at once.
  std::vector<std::thread> readers;
  std::vector<int> wrong(4, 0);
  for (int t = 0; t < 4; ++t)
    readers.emplace_back([&, t] {
      std::vector<float> back(spool.floats_per_frame());
      for (int64_t f = 39 - t; f >= 0; f -= 4) {
        spool.Read(f, back.data());
        if (back != FrameValues(f, back.size())) ++wrong[t];
      }
    });
  for (auto& r : readers) r.join();
  EXPECT_EQ(wrong, std::vector<int>(4, 0));
}

TEST(FrameSpool, LeavesNoFileBehind) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/frame_spool";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  setenv("TMPDIR", dir.c_str(), 1);
  {
    FrameSpool spool(8);
    const std::vector<float> v(8, 1.0f);
    spool.Append(v.data(), v.size());
    EXPECT_TRUE(std::filesystem::is_empty(dir));  // unnamed from the start
  }
  unsetenv("TMPDIR");
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

TEST(FrameSpool, EmptySpoolHasNoFrames) {
  FrameSpool spool(1);
  EXPECT_EQ(spool.frame_count(), 0);
  EXPECT_EQ(spool.bytes(), 0u);
  float x = 0;
  EXPECT_THROW(spool.Read(0, &x), Error);
}

TEST(FrameSpool, RefusesBadInputWithAReason) {
  EXPECT_THROW(FrameSpool(0), Error);
  FrameSpool spool(4);
  const std::vector<float> v(5, 0.0f);
  try {
    spool.Append(v.data(), v.size());
    FAIL() << "a frame of the wrong size was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a frame of 5 values, expected 4"), std::string::npos) << e.what();
  }
  float out[4];
  EXPECT_THROW(spool.Read(-1, out), Error);
  EXPECT_THROW(spool.Read(1, out), Error);
  setenv("TMPDIR", "/nonexistent/folder", 1);
  EXPECT_THROW(FrameSpool(4), Error);
  unsetenv("TMPDIR");
}

TEST(FrameSpool, AFullDiskIsAnErrorAndKeepsTheFramesBefore) {
  // A file-size limit stands in for a full disk: writes past it fail with EFBIG.
  rlimit old{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  FrameSpool spool(1024);  // 4 kB a frame
  rlimit small = old;
  small.rlim_cur = 10 * 4096 + 100;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string message;
  int64_t written = 0;
  for (int64_t f = 0; f < 20 && message.empty(); ++f) {
    const std::vector<float> v = FrameValues(f, 1024);
    try {
      written = spool.Append(v.data(), v.size()) + 1;
    } catch (const Error& e) {
      message = e.what();
    }
  }
  setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_NE(message.find("cannot write frame 10"), std::string::npos) << message;
  EXPECT_EQ(written, 10);
  std::vector<float> back(1024);
  spool.Read(9, back.data());
  EXPECT_EQ(back, FrameValues(9, 1024));
}

}  // namespace
}  // namespace facecap
