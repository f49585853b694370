// ClockedSource: frames in memory delivered by a wall clock through the cameras' hand-over.
#include "facecap/capture/clocked_source.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "facecap/core/error.h"

namespace facecap {
namespace {

std::vector<StereoFrame> Frames(int count, int width = 32, int height = 24) {
  std::vector<StereoFrame> frames;
  for (int i = 0; i < count; ++i) {
    StereoFrame f;
    f.left = cv::Mat(height, width, CV_8UC3, cv::Scalar(i, 2 * i, 3 * i));
    f.right = cv::Mat(height, width, CV_8UC3, cv::Scalar(100 + i, 0, 0));
    frames.push_back(f);
  }
  return frames;
}

TEST(ClockedSource, DeliversEveryTickAtItsRateThenEnds) {
  ClockedSourceOptions o;
  o.rate_hz = 100;
  o.frame_limit = 25;
  ClockedSource source(Frames(3), o);
  ASSERT_TRUE(source.Open().ok());
  EXPECT_EQ(source.Info().frame_count, -1);  // live
  EXPECT_EQ(source.Info().width_px, 32);
  ASSERT_TRUE(source.Start().ok());
  std::vector<double> times;
  for (;;) {
    StereoFrame f;
    const SourceStatus s = source.Read(&f, 2.0);
    if (s.code == SourceStatus::Code::kEndOfStream) break;
    ASSERT_TRUE(s.ok()) << s.message;
    EXPECT_EQ(f.index, static_cast<int64_t>(times.size()));
    const int k = static_cast<int>(f.index % 3);  // frame k of the loop, bit for bit
    EXPECT_EQ(f.left.at<cv::Vec3b>(5, 5), cv::Vec3b(k, 2 * k, 3 * k));
    EXPECT_EQ(f.right.at<cv::Vec3b>(5, 5), cv::Vec3b(100 + k, 0, 0));
    EXPECT_EQ(f.SkewS(), 0.0);
    times.push_back(f.left_time_s);
  }
  ASSERT_EQ(times.size(), 25u);
  EXPECT_EQ(source.produced(), 25);
  EXPECT_EQ(source.Counters().frames_dropped, 0);
  // The clock's span: 24 periods of 10 ms (a late tick is delivered late, never skipped).
  EXPECT_GE(times.back() - times.front(), 0.24 - 1e-3);
  source.Stop();
}

TEST(ClockedSource, AReaderThatStallsLosesTheOldestPairsCounted) {
  ClockedSourceOptions o;
  o.rate_hz = 400;
  o.frame_limit = 40;
  o.max_waiting_pairs = 4;
  ClockedSource source(Frames(2), o);
  ASSERT_TRUE(source.Open().ok());
  ASSERT_TRUE(source.Start().ok());
  while (source.produced() < 40) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  int read = 0;
  StereoFrame f;
  SourceStatus s;
  while ((s = source.Read(&f, 2.0)).ok()) ++read;
  EXPECT_EQ(s.code, SourceStatus::Code::kEndOfStream) << s.message;
  EXPECT_EQ(read, 4);                                   // the newest four waited
  EXPECT_EQ(f.index, 39);                               // ... up to the last tick
  EXPECT_EQ(source.Counters().frames_dropped, 2 * 36);  // both sides of each lost pair
  EXPECT_EQ(source.Counters().frames_delivered, 4);
}

TEST(ClockedSource, BadInputIsRefused) {
  EXPECT_THROW(ClockedSource({}, {}), Error);
  std::vector<StereoFrame> mixed = Frames(2);
  mixed[1].left = cv::Mat(10, 10, CV_8UC3);
  mixed[1].right = cv::Mat(10, 10, CV_8UC3);
  EXPECT_THROW(ClockedSource(mixed, {}), Error);
  std::vector<StereoFrame> grey = Frames(1);
  grey[0].left = cv::Mat(24, 32, CV_8UC1);
  EXPECT_THROW(ClockedSource(grey, {}), Error);
  ClockedSourceOptions o;
  o.rate_hz = 0;
  EXPECT_THROW(ClockedSource(Frames(1), o), Error);
  o = {};
  o.frame_limit = 0;
  EXPECT_THROW(ClockedSource(Frames(1), o), Error);
  ClockedSource unopened(Frames(1), {});
  StereoFrame f;
  EXPECT_EQ(unopened.Start().code, SourceStatus::Code::kNotOpen);
  EXPECT_EQ(unopened.Read(&f, 0.01).code, SourceStatus::Code::kNotOpen);
}

}  // namespace
}  // namespace facecap
