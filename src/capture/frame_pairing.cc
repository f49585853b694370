#include "facecap/capture/frame_pairing.h"

#include <cmath>
#include <string>

#include "facecap/core/error.h"

namespace facecap {

namespace {
void CheckSorted(const std::vector<double>& t, const char* side) {
  for (size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i]))
      throw Error(std::string("PairByTimestamp: ") + side + " timestamp " + std::to_string(i) + " is not finite");
    if (i > 0 && t[i] < t[i - 1]) {
      throw Error(std::string("PairByTimestamp: ") + side + " timestamps go backwards at " + std::to_string(i));
    }
  }
}
}  // namespace

PairingResult PairByTimestamp(const std::vector<double>& l, const std::vector<double>& r, double max_skew_s,
                              bool flush) {
  if (!(max_skew_s > 0)) throw Error("PairByTimestamp: max_skew_s must be > 0");
  CheckSorted(l, "left");
  CheckSorted(r, "right");
  PairingResult out;
  size_t i = 0, j = 0;
  while (i < l.size() && j < r.size()) {
    const double d = l[i] - r[j];
    if (d < -max_skew_s) {  // l[i] is too early for r[j] and every later right frame
      out.dropped_left.push_back(i++);
      continue;
    }
    if (d > max_skew_s) {
      out.dropped_right.push_back(j++);
      continue;
    }
    // Within tolerance: pair unless the next frame on either side is nearer.
    if (i + 1 < l.size()) {
      if (std::abs(l[i + 1] - r[j]) < std::abs(d)) {
        out.dropped_left.push_back(i++);
        continue;
      }
    } else if (!flush && l[i] < r[j]) {
      break;  // a later left frame might be nearer to r[j]
    }
    if (j + 1 < r.size()) {
      if (std::abs(l[i] - r[j + 1]) < std::abs(d)) {
        out.dropped_right.push_back(j++);
        continue;
      }
    } else if (!flush && r[j] < l[i]) {
      break;  // a later right frame might be nearer to l[i]
    }
    out.pairs.emplace_back(i++, j++);
  }
  if (flush) {
    while (i < l.size()) out.dropped_left.push_back(i++);
    while (j < r.size()) out.dropped_right.push_back(j++);
  }
  out.consumed_left = i;
  out.consumed_right = j;
  return out;
}

FramePairer::FramePairer(double max_skew_s, size_t max_pending) : max_skew_s_(max_skew_s), max_pending_(max_pending) {
  if (!(max_skew_s > 0)) throw Error("FramePairer: max_skew_s must be > 0");
  if (max_pending < 1) throw Error("FramePairer: max_pending must be >= 1");
}

void FramePairer::PushLeft(double time_s, cv::Mat image) {
  left_.push_back({time_s, std::move(image)});
  Match(false);
}

void FramePairer::PushRight(double time_s, cv::Mat image) {
  right_.push_back({time_s, std::move(image)});
  Match(false);
}

void FramePairer::Flush() { Match(true); }

void FramePairer::Reset() {
  left_.clear();
  right_.clear();
  ready_.clear();
  next_index_ = 0;
  dropped_left_ = dropped_right_ = 0;
}

void FramePairer::Match(bool flush) {
  // A timestamp going backwards (a camera restarted) restarts that side's queue.
  if (left_.size() >= 2 && left_.back().time_s < left_[left_.size() - 2].time_s) {
    dropped_left_ += static_cast<int64_t>(left_.size() - 1);
    left_.erase(left_.begin(), left_.end() - 1);
  }
  if (right_.size() >= 2 && right_.back().time_s < right_[right_.size() - 2].time_s) {
    dropped_right_ += static_cast<int64_t>(right_.size() - 1);
    right_.erase(right_.begin(), right_.end() - 1);
  }
  std::vector<double> lt, rt;
  for (const Item& it : left_) lt.push_back(it.time_s);
  for (const Item& it : right_) rt.push_back(it.time_s);
  const PairingResult res = PairByTimestamp(lt, rt, max_skew_s_, flush);
  for (const auto& [a, b] : res.pairs) {
    StereoFrame f;
    f.left = left_[a].image;
    f.right = right_[b].image;
    f.left_time_s = left_[a].time_s;
    f.right_time_s = right_[b].time_s;
    f.index = next_index_++;
    ready_.push_back(std::move(f));
  }
  // Pairs nobody reads are bounded too (a stalled reader must not grow memory without limit):
  // the oldest waiting pair is dropped and counted on both sides, as a camera's driver would.
  while (ready_.size() > max_pending_) {
    ready_.pop_front();
    ++dropped_left_;
    ++dropped_right_;
  }
  dropped_left_ += static_cast<int64_t>(res.dropped_left.size());
  dropped_right_ += static_cast<int64_t>(res.dropped_right.size());
  left_.erase(left_.begin(), left_.begin() + static_cast<long>(res.consumed_left));
  right_.erase(right_.begin(), right_.begin() + static_cast<long>(res.consumed_right));
  while (left_.size() > max_pending_) {
    left_.pop_front();
    ++dropped_left_;
  }
  while (right_.size() > max_pending_) {
    right_.pop_front();
    ++dropped_right_;
  }
}

std::optional<StereoFrame> FramePairer::Pop() {
  if (ready_.empty()) return std::nullopt;
  StereoFrame f = std::move(ready_.front());
  ready_.pop_front();
  return f;
}

}  // namespace facecap
