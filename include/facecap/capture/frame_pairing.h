// Pairing left and right frames of two free-running cameras by capture timestamp (UVC webcams,
// IIDC cameras). A pair is formed from mutually nearest frames at most max_skew_s apart (half a
// frame period: a frame whose partner is further away is dropped and counted).
#pragma once

#include <cstddef>
#include <deque>
#include <optional>
#include <utility>
#include <vector>

#include "facecap/capture/stereo_frame.h"

namespace facecap {

struct PairingResult {
  std::vector<std::pair<size_t, size_t>> pairs;  // (left index, right index), in time order
  std::vector<size_t> dropped_left, dropped_right;
  // Leading frames decided (paired or dropped); the rest wait for later frames unless flushed.
  size_t consumed_left = 0, consumed_right = 0;
};

// Pairs two non-decreasing timestamp sequences (seconds). A left frame l and right frame r pair
// when |l - r| <= max_skew_s and neither has a nearer candidate on the other side; everything else
// is dropped. With flush = false, frames whose decision depends on a frame not yet seen are left
// pending (consumed_* stop before them); flush = true decides everything (end of stream).
// Throws facecap::Error for unsorted or non-finite timestamps or max_skew_s <= 0.
PairingResult PairByTimestamp(const std::vector<double>& left_s, const std::vector<double>& right_s, double max_skew_s,
                              bool flush);

// Streaming use of PairByTimestamp: push frames from each camera's thread (under the caller's
// lock), pop completed stereo frames. At most max_pending frames wait per side (a camera that
// stops delivering cannot make the other side's queue grow without bound), and at most max_pending
// completed pairs wait to be popped (a reader that falls behind loses the oldest pair, counted as
// one dropped frame on each side).
class FramePairer {
 public:
  explicit FramePairer(double max_skew_s, size_t max_pending = 8);
  void PushLeft(double time_s, cv::Mat image);
  void PushRight(double time_s, cv::Mat image);
  // The next pair, if any; its index counts pairs from 0.
  std::optional<StereoFrame> Pop();
  // Decides all pending frames (end of stream).
  void Flush();
  int64_t dropped_left() const { return dropped_left_; }
  int64_t dropped_right() const { return dropped_right_; }
  void Reset();

 private:
  struct Item {
    double time_s;
    cv::Mat image;
  };
  void Match(bool flush);
  double max_skew_s_;
  size_t max_pending_;
  std::deque<Item> left_, right_;
  std::deque<StereoFrame> ready_;
  int64_t next_index_ = 0;
  int64_t dropped_left_ = 0, dropped_right_ = 0;
};

}  // namespace facecap
