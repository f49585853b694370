// Pairing of timestamped frames from two free-running cameras, drop counting; the UVC source's
// error paths without cameras.
#include <gtest/gtest.h>

#include <random>

#include "facecap/capture/frame_pairing.h"
#include "facecap/capture/uvc_source.h"
#include "facecap/core/error.h"

namespace facecap {
namespace {

using Pairs = std::vector<std::pair<size_t, size_t>>;

std::vector<double> Ticks(int n, double period, double offset, double jitter = 0, uint32_t seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  std::vector<double> t;
  for (int i = 0; i < n; ++i) t.push_back(offset + i * period + u(rng));
  return t;
}

TEST(FramePairingTest, SynchronisedStreamsPairOneToOne) {
  const double p = 1 / 30.0;
  const PairingResult r = PairByTimestamp(Ticks(10, p, 0), Ticks(10, p, 0.004), p / 2, true);
  ASSERT_EQ(r.pairs.size(), 10u);
  for (size_t k = 0; k < 10; ++k) EXPECT_EQ(r.pairs[k], std::make_pair(k, k));
  EXPECT_TRUE(r.dropped_left.empty());
  EXPECT_TRUE(r.dropped_right.empty());
  // With jitter of +-3 ms and a 10 ms offset everything still pairs.
  const PairingResult j = PairByTimestamp(Ticks(50, p, 0, 0.003, 1), Ticks(50, p, 0.010, 0.003, 2), p / 2, true);
  EXPECT_EQ(j.pairs.size(), 50u);
}

TEST(FramePairingTest, MissingFrameDropsItsPartner) {
  const double p = 1 / 30.0;
  std::vector<double> left = Ticks(10, p, 0);
  std::vector<double> right = Ticks(10, p, 0.002);
  right.erase(right.begin() + 4);  // the right camera lost frame 4
  const PairingResult r = PairByTimestamp(left, right, p / 2, true);
  EXPECT_EQ(r.pairs.size(), 9u);
  EXPECT_EQ(r.dropped_left, std::vector<size_t>{4});
  EXPECT_TRUE(r.dropped_right.empty());
  EXPECT_EQ(r.pairs[4], std::make_pair(size_t{5}, size_t{4}));
}

TEST(FramePairingTest, PartnerMoreThanHalfAPeriodAwayIsDropped) {
  const double p = 1 / 30.0;
  // Offsets of 0.6 periods: the nearest partner is 0.4 periods away in the other direction.
  const PairingResult r = PairByTimestamp({0.0, p, 2 * p}, {0.6 * p, 1.6 * p, 2.6 * p}, p / 2, true);
  EXPECT_EQ(r.pairs, (Pairs{{1, 0}, {2, 1}}));
  EXPECT_EQ(r.dropped_left, std::vector<size_t>{0});
  EXPECT_EQ(r.dropped_right, std::vector<size_t>{2});
  // A right camera running at half the rate: every other left frame is dropped.
  const PairingResult half = PairByTimestamp(Ticks(10, p, 0), Ticks(5, 2 * p, 0.001), p / 2, true);
  EXPECT_EQ(half.pairs.size(), 5u);
  EXPECT_EQ(half.dropped_left.size(), 5u);
  // Streams that never overlap: all dropped.
  const PairingResult apart = PairByTimestamp(Ticks(5, p, 0), Ticks(5, p, 10.0), p / 2, true);
  EXPECT_TRUE(apart.pairs.empty());
  EXPECT_EQ(apart.dropped_left.size() + apart.dropped_right.size(), 10u);
}

TEST(FramePairingTest, StreamingLeavesUndecidedFramesPending) {
  const double p = 1 / 30.0;
  // The last left frame precedes the last right one: a later left frame could still be nearer
  // to it, so the decision waits; the next left frame settles it.
  const PairingResult r = PairByTimestamp({0.0, p}, {0.001, p + 0.003}, p / 2, false);
  EXPECT_EQ(r.pairs, (Pairs{{0, 0}}));
  EXPECT_EQ(r.consumed_left, 1u);
  EXPECT_EQ(r.consumed_right, 1u);
  const PairingResult settled = PairByTimestamp({p, 2 * p}, {p + 0.003}, p / 2, false);
  EXPECT_EQ(settled.pairs, (Pairs{{0, 0}}));
  // A later right frame that is nearer wins; the earlier one is dropped.
  const PairingResult nearer = PairByTimestamp({0.02}, {0.0, 0.019, 0.052}, p / 2, false);
  EXPECT_EQ(nearer.pairs, (Pairs{{0, 1}}));
  EXPECT_EQ(nearer.dropped_right, std::vector<size_t>{0});
  const PairingResult pending = PairByTimestamp({0.0}, {}, p / 2, false);
  EXPECT_EQ(pending.consumed_left, 0u);
  const PairingResult flushed = PairByTimestamp({0.0}, {}, p / 2, true);
  EXPECT_EQ(flushed.dropped_left, std::vector<size_t>{0});
  EXPECT_TRUE(PairByTimestamp({}, {}, p / 2, true).pairs.empty());
}

TEST(FramePairingTest, StreamingEqualsBatch) {
  // Feeding frames one by one through FramePairer gives the same pairs as the batch function.
  const double p = 1 / 15.0;
  std::vector<double> left = Ticks(40, p, 0, 0.01, 3), right = Ticks(40, p, 0.02, 0.01, 4);
  right.erase(right.begin() + 7);
  right.erase(right.begin() + 20);
  left.erase(left.begin() + 30);
  const PairingResult batch = PairByTimestamp(left, right, p / 2, true);
  FramePairer pairer(p / 2, 64);
  size_t i = 0, j = 0;
  std::vector<std::pair<double, double>> streamed;
  while (i < left.size() || j < right.size()) {
    const bool take_left = j >= right.size() || (i < left.size() && left[i] <= right[j]);
    if (take_left)
      pairer.PushLeft(left[i++], cv::Mat());
    else
      pairer.PushRight(right[j++], cv::Mat());
    while (auto f = pairer.Pop()) streamed.emplace_back(f->left_time_s, f->right_time_s);
  }
  pairer.Flush();
  while (auto f = pairer.Pop()) streamed.emplace_back(f->left_time_s, f->right_time_s);
  ASSERT_EQ(streamed.size(), batch.pairs.size());
  for (size_t k = 0; k < streamed.size(); ++k) {
    EXPECT_EQ(streamed[k].first, left[batch.pairs[k].first]);
    EXPECT_EQ(streamed[k].second, right[batch.pairs[k].second]);
    EXPECT_LE(std::abs(streamed[k].first - streamed[k].second), p / 2);
  }
  EXPECT_EQ(pairer.dropped_left(), static_cast<int64_t>(batch.dropped_left.size()));
  EXPECT_EQ(pairer.dropped_right(), static_cast<int64_t>(batch.dropped_right.size()));
  EXPECT_GE(pairer.dropped_left() + pairer.dropped_right(), 3);
}

TEST(FramePairingTest, DeadCameraCannotGrowTheQueueAndBadInputThrows) {
  FramePairer pairer(0.01, 4);
  for (int i = 0; i < 20; ++i) pairer.PushLeft(i * 0.033, cv::Mat());
  EXPECT_FALSE(pairer.Pop().has_value());
  EXPECT_EQ(pairer.dropped_left(), 16);
  EXPECT_THROW(PairByTimestamp({1.0, 0.5}, {}, 0.01, true), Error);
  EXPECT_THROW(PairByTimestamp({}, {0.0, std::nan("")}, 0.01, true), Error);
  EXPECT_THROW(PairByTimestamp({}, {}, 0.0, true), Error);
  EXPECT_THROW(FramePairer(-1), Error);
}

TEST(FramePairingTest, AReaderThatFallsBehindLosesTheOldestPairsCounted) {
  // 20 pairs and nobody popping: 4 wait, the 16 oldest are dropped on both sides (issue 15: a slow
  // reader of a live source loses frames it is told about, and memory stays bounded).
  FramePairer pairer(0.01, 4);
  for (int i = 0; i < 20; ++i) {
    pairer.PushLeft(i * 0.033, cv::Mat());
    pairer.PushRight(i * 0.033 + 0.001, cv::Mat());
  }
  pairer.Flush();
  std::vector<double> times;
  while (auto f = pairer.Pop()) times.push_back(f->left_time_s);
  ASSERT_EQ(times.size(), 4u);
  EXPECT_DOUBLE_EQ(times.front(), 16 * 0.033);  // the newest four
  EXPECT_EQ(pairer.dropped_left(), 16);
  EXPECT_EQ(pairer.dropped_right(), 16);
}

TEST(UvcSourceTest, MissingDevicesGiveAClearStatus) {
  UvcOptions o;
  o.left_device = 90;
  o.right_device = 91;
  UvcStereoSource source(o);
  const SourceStatus s = source.Open();
  EXPECT_EQ(s.code, SourceStatus::Code::kUnavailable);
  EXPECT_NE(s.message.find("/dev/video90"), std::string::npos) << s.message;
  StereoFrame f;
  EXPECT_EQ(source.Start().code, SourceStatus::Code::kNotOpen);
  EXPECT_EQ(source.Read(&f).code, SourceStatus::Code::kNotOpen);
  UvcOptions same;
  same.right_device = same.left_device;
  EXPECT_THROW(UvcStereoSource{same}, Error);
  UvcOptions bad_fourcc;
  bad_fourcc.fourcc = "MJPEG";
  EXPECT_THROW(UvcStereoSource{bad_fourcc}, Error);
  for (const UvcDevice& d : ListUvcDevices()) EXPECT_GE(d.index, 0);  // whatever this machine has
}

}  // namespace
}  // namespace facecap
