#include "facecap/capture/playback_source.h"

#include <thread>

namespace facecap {

using Code = SourceStatus::Code;

SourceStatus PlaybackSource::Start() {
  if (!open_) return SourceStatus::Make(Code::kNotOpen, "Start before a successful Open");
  started_ = true;
  pace_valid_ = false;
  return SourceStatus::Ok();
}

SourceStatus PlaybackSource::Stop() {
  started_ = false;
  return SourceStatus::Ok();
}

SourceStatus PlaybackSource::Seek(int64_t index) {
  if (!open_) return SourceStatus::Make(Code::kNotOpen, "Seek before a successful Open");
  if (index < 0 || index >= FrameCount()) {
    return SourceStatus::Make(Code::kInvalidInput, "seek to frame " + std::to_string(index) + " outside 0.." +
                                                       std::to_string(FrameCount() - 1));
  }
  next_index_ = index;
  pace_valid_ = false;
  return SourceStatus::Ok();
}

SourceStatus PlaybackSource::Read(StereoFrame* frame, double /*timeout_s*/) {
  if (!open_) return SourceStatus::Make(Code::kNotOpen, "Read before a successful Open");
  if (!started_) return SourceStatus::Make(Code::kNotOpen, "Read before Start");
  const int64_t count = FrameCount();
  if (count <= 0) return SourceStatus::Make(Code::kEndOfStream, "the source holds no frames");
  if (next_index_ >= count) {
    if (!options_.loop) return SourceStatus::Make(Code::kEndOfStream, "end of the recording");
    next_index_ = 0;
    ++pass_;
  }
  SourceStatus status = LoadFrame(next_index_, frame);
  if (!status.ok()) {
    // A damaged frame is skipped: the next Read goes on with the following one (the caller decides
    // whether to go on), so one bad file does not end the take.
    ++next_index_;
    counters_.frames_dropped += 2;  // both cameras' images of the pair
    return status;
  }
  double offset_s = 0;
  if (pass_ > 0) {
    const double duration_s = FrameTimeS(count - 1) - FrameTimeS(0);
    const double period_s = count > 1 ? duration_s / static_cast<double>(count - 1) : 0.0;
    offset_s = static_cast<double>(pass_) * (duration_s + period_s);
  }
  frame->left_time_s += offset_s;
  frame->right_time_s += offset_s;
  if (options_.rate == PlaybackRate::kRecorded) {
    const auto now = std::chrono::steady_clock::now();
    if (!pace_valid_) {
      pace_valid_ = true;
      pace_wall_t0_ = now;
      pace_source_t0_s_ = frame->left_time_s;
    } else {
      const double due_s = frame->left_time_s - pace_source_t0_s_;
      const auto due = pace_wall_t0_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                           std::chrono::duration<double>(due_s));
      if (due > now) std::this_thread::sleep_until(due);
    }
  }
  ++next_index_;
  ++counters_.frames_delivered;
  counters_.last_skew_s = frame->SkewS();
  return SourceStatus::Ok();
}

}  // namespace facecap
