#include "facecap/capture/clocked_source.h"

#include <chrono>
#include <cmath>

#include "facecap/core/error.h"

namespace facecap {

using Code = SourceStatus::Code;
using Clock = std::chrono::steady_clock;

void ClockedSourceOptions::Check() const {
  if (!(rate_hz > 0 && rate_hz <= 10000)) throw Error("clocked source: rate_hz must be in (0, 10000]");
  if (frame_limit < -1 || frame_limit == 0) throw Error("clocked source: frame_limit must be -1 or >= 1");
  if (max_waiting_pairs < 1) throw Error("clocked source: max_waiting_pairs must be >= 1");
}

ClockedSource::ClockedSource(std::vector<StereoFrame> frames, ClockedSourceOptions options)
    : frames_(std::move(frames)), options_(std::move(options)) {
  options_.Check();
  if (frames_.empty()) throw Error("clocked source: no frames");
  for (size_t i = 0; i < frames_.size(); ++i) {
    if (!frames_[i].IsValid()) throw Error("clocked source: frame " + std::to_string(i) + " is empty or not BGR");
    if (frames_[i].left.size() != frames_[0].left.size())
      throw Error("clocked source: frame " + std::to_string(i) + " differs in size from frame 0");
  }
  pairs_.Reset(0.5 / options_.rate_hz, options_.max_waiting_pairs);
}

ClockedSource::~ClockedSource() { ClockedSource::Stop(); }  // this class's own (no dispatch in a destructor)

SourceStatus ClockedSource::Open() {
  open_ = true;
  return SourceStatus::Ok();
}

SourceStatus ClockedSource::Start() {
  if (!open_) return SourceStatus::Make(Code::kNotOpen, "clocked source: Start before Open");
  if (running_) return SourceStatus::Ok();
  pairs_.Reset(0.5 / options_.rate_hz, options_.max_waiting_pairs);
  produced_ = 0;
  max_late_s_ = 0;
  running_ = true;
  clock_ = std::thread(&ClockedSource::Tick, this);
  return SourceStatus::Ok();
}

void ClockedSource::Tick() {
  const auto start = Clock::now();
  const auto period = std::chrono::duration<double>(1.0 / options_.rate_hz);
  for (int64_t k = 0; running_; ++k) {
    if (options_.frame_limit > 0 && k >= options_.frame_limit) {
      pairs_.MarkEnded("clocked source: " + std::to_string(k) + " frames sent");
      return;
    }
    const auto tick = start + std::chrono::duration_cast<Clock::duration>(k * period);
    std::this_thread::sleep_until(tick);
    if (!running_) return;
    const StereoFrame& f = frames_[static_cast<size_t>(k) % frames_.size()];
    // Stamped with the tick (the exposure), not the hand-over: a late clock's catch-up frames keep
    // their own times, as a V4L2 buffer's timestamp does, so pairing sees one period between them.
    const double t_s = std::chrono::duration<double>(tick.time_since_epoch()).count();
    const double late_s = std::chrono::duration<double>(Clock::now() - tick).count();
    if (late_s > max_late_s_) max_late_s_ = late_s;
    pairs_.Push(0, t_s, f.left.clone());
    pairs_.Push(1, t_s, f.right.clone());
    ++produced_;
  }
}

SourceStatus ClockedSource::Read(StereoFrame* frame, double timeout_s) {
  if (!open_) return SourceStatus::Make(Code::kNotOpen, "clocked source: Read before Open");
  return pairs_.Read(frame, timeout_s, "clocked source");
}

SourceStatus ClockedSource::Stop() {
  running_ = false;
  if (clock_.joinable()) clock_.join();
  return SourceStatus::Ok();
}

SourceInfo ClockedSource::Info() const {
  SourceInfo info;
  info.kind = SourceKind::kSynthetic;
  info.description = options_.description;
  info.width_px = frames_[0].left.cols;
  info.height_px = frames_[0].left.rows;
  info.rate_hz = options_.rate_hz;
  info.frame_count = -1;  // live: frames arrive with the clock
  return info;
}

SourceCounters ClockedSource::Counters() const { return pairs_.Counters(); }

}  // namespace facecap
