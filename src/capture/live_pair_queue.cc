#include "facecap/capture/live_pair_queue.h"

#include <chrono>
#include <optional>

namespace facecap {

using Code = SourceStatus::Code;

void LivePairQueue::Reset(double max_skew_s, size_t max_pending) {
  FramePairer fresh(max_skew_s, max_pending);  // validates max_skew_s before anything is cleared
  std::lock_guard<std::mutex> lock(mutex_);
  pairer_ = std::move(fresh);
  gone_message_.clear();
  ended_message_.clear();
  counters_ = {};
}

void LivePairQueue::Push(int side, double time_s, cv::Mat image) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (side == 0)
      pairer_.PushLeft(time_s, std::move(image));
    else
      pairer_.PushRight(time_s, std::move(image));
  }
  ready_.notify_all();
}

void LivePairQueue::MarkGone(const std::string& message) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (gone_message_.empty()) gone_message_ = message;
  }
  ready_.notify_all();
}

void LivePairQueue::MarkEnded(const std::string& message) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pairer_.Flush();
    if (ended_message_.empty()) ended_message_ = message;
  }
  ready_.notify_all();
}

SourceStatus LivePairQueue::Read(StereoFrame* frame, double timeout_s, const std::string& source) {
  std::unique_lock<std::mutex> lock(mutex_);
  std::optional<StereoFrame> pair;
  ready_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] {
    pair = pairer_.Pop();
    return pair.has_value() || !gone_message_.empty() || !ended_message_.empty();
  });
  if (pair) {
    *frame = std::move(*pair);
    ++counters_.frames_delivered;
    counters_.last_skew_s = frame->SkewS();
    return SourceStatus::Ok();
  }
  if (!gone_message_.empty()) return SourceStatus::Make(Code::kCameraGone, gone_message_);
  if (!ended_message_.empty()) return SourceStatus::Make(Code::kEndOfStream, ended_message_);
  return SourceStatus::Make(Code::kTimeout, source + ": no stereo pair within " + std::to_string(timeout_s) + " s");
}

SourceCounters LivePairQueue::Counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  SourceCounters c = counters_;
  c.frames_dropped = pairer_.dropped_left() + pairer_.dropped_right();
  return c;
}

}  // namespace facecap
