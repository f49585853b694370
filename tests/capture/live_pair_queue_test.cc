// The live cameras' hand-over (UVC and IIDC sources): pairs from two grabber threads, timeouts,
// a camera that goes away, counters.
#include "facecap/capture/live_pair_queue.h"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "facecap/core/error.h"

namespace facecap {
namespace {

using Code = SourceStatus::Code;

cv::Mat Image(int value) { return cv::Mat(4, 6, CV_8UC3, cv::Scalar::all(value)); }

TEST(LivePairQueueTest, TwoGrabberThreadsDeliverMatchingPairsInOrder) {
  const double period_s = 1 / 30.0;
  LivePairQueue queue;
  queue.Reset(period_s / 2);
  constexpr int kFrames = 40;
  auto grab = [&](int side, double offset_s) {
    for (int i = 0; i < kFrames; ++i) {
      queue.Push(side, i * period_s + offset_s, Image(i));
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  };
  std::thread left(grab, 0, 0.0), right(grab, 1, 0.003);
  std::vector<int> delivered;
  StereoFrame frame;
  // Read until the grabbers have finished and nothing more comes (the last pair stays pending:
  // a live stream is never flushed). Under load one side may run ahead and lose frames (at most
  // 8 wait per side); whatever is delivered must be a true pair, in order.
  while (queue.Read(&frame, 0.5, "test").ok()) {
    EXPECT_EQ(frame.index, static_cast<int64_t>(delivered.size()));
    EXPECT_NEAR(frame.SkewS(), 0.003, 1e-9);
    const int value = frame.left.at<cv::Vec3b>(0, 0)[0];
    EXPECT_EQ(frame.right.at<cv::Vec3b>(0, 0)[0], value);
    if (!delivered.empty()) {
      EXPECT_GT(value, delivered.back());
    }
    delivered.push_back(value);
  }
  left.join();
  right.join();
  EXPECT_GE(delivered.size(), 10u);
  const SourceCounters c = queue.Counters();
  EXPECT_EQ(c.frames_delivered, static_cast<int64_t>(delivered.size()));
  // Every frame is delivered, dropped, or among the few left pending.
  EXPECT_LE(2 * c.frames_delivered + c.frames_dropped, 2 * kFrames);
  EXPECT_GE(2 * c.frames_delivered + c.frames_dropped, 2 * kFrames - 2 * 9);
  EXPECT_NEAR(c.last_skew_s, 0.003, 1e-9);
}

TEST(LivePairQueueTest, NoFramesTimesOutNamingTheSource) {
  LivePairQueue queue;
  queue.Reset(0.01);
  StereoFrame frame;
  const SourceStatus s = queue.Read(&frame, 0.02, "uvc");
  EXPECT_EQ(s.code, Code::kTimeout);
  EXPECT_NE(s.message.find("uvc: no stereo pair within"), std::string::npos) << s.message;
}

TEST(LivePairQueueTest, GoneCameraWakesAWaitingReaderAfterTheLastPairs) {
  const double p = 1 / 30.0;
  LivePairQueue queue;
  queue.Reset(p / 2);
  for (int i = 0; i < 3; ++i) {
    queue.Push(0, i * p, Image(i));
    queue.Push(1, i * p, Image(i));
  }
  StereoFrame frame;
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(queue.Read(&frame, 0.1, "t").ok());
  // The reader waits (10 s allowed); the right camera goes away meanwhile.
  std::thread gone([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    queue.MarkGone("right camera (/dev/video2) stopped delivering frames");
    queue.MarkGone("a later message is not kept");
  });
  const auto start = std::chrono::steady_clock::now();
  const SourceStatus s = queue.Read(&frame, 10.0, "t");
  gone.join();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0);
  EXPECT_EQ(s.code, Code::kCameraGone);
  EXPECT_EQ(s.message, "right camera (/dev/video2) stopped delivering frames");
  EXPECT_EQ(queue.Read(&frame, 0.0, "t").code, Code::kCameraGone);
  // Reset (a new Start) clears the gone state and the counters.
  queue.Reset(p / 2);
  EXPECT_EQ(queue.Read(&frame, 0.0, "t").code, Code::kTimeout);
  EXPECT_EQ(queue.Counters().frames_delivered, 0);
}

TEST(LivePairQueueTest, LonelyLeftCameraFramesAreDroppedNotHoarded) {
  const double p = 1 / 30.0;
  LivePairQueue queue;
  queue.Reset(p / 2);
  for (int i = 0; i < 50; ++i) queue.Push(0, i * p, Image(1));
  StereoFrame frame;
  EXPECT_EQ(queue.Read(&frame, 0.0, "t").code, Code::kTimeout);
  EXPECT_GE(queue.Counters().frames_dropped, 40);  // at most max_pending wait
}

TEST(LivePairQueueTest, BadSkewIsRejectedAndKeepsTheQueue) {
  LivePairQueue queue;
  queue.Reset(0.01);
  queue.Push(0, 0.0, Image(7));
  queue.Push(1, 0.0, Image(7));  // simultaneous: nothing later can be nearer, the pair is decided
  EXPECT_THROW(queue.Reset(0.0), Error);
  EXPECT_THROW(queue.Reset(-1.0), Error);
  StereoFrame frame;
  EXPECT_TRUE(queue.Read(&frame, 0.0, "t").ok());
}

}  // namespace
}  // namespace facecap
