#include "facecap/capture/capture_session.h"

#include <cmath>

#include "facecap/core/error.h"

namespace facecap {

using Code = SourceStatus::Code;
using Clock = std::chrono::steady_clock;

const char* SessionStateName(SessionState state) {
  switch (state) {
    case SessionState::kIdle: return "idle";
    case SessionState::kOpening: return "opening";
    case SessionState::kRunning: return "running";
    case SessionState::kEnded: return "ended";
    case SessionState::kStopped: return "stopped";
    case SessionState::kError: return "error";
  }
  return "unknown";
}

CaptureSession::CaptureSession(std::unique_ptr<StereoSource> source) : source_(std::move(source)) {
  if (!source_) throw Error("capture session: no source given");
}

CaptureSession::~CaptureSession() { Stop(); }

void CaptureSession::Start() {
  if (worker_.joinable()) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stats_.state == SessionState::kRunning || stats_.state == SessionState::kOpening) return;
  }
  if (worker_.joinable()) worker_.join();  // a worker that ended by itself
  stop_requested_ = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.state = SessionState::kOpening;
    stats_.message.clear();
    stats_.max_abs_skew_ms = 0;
    fps_window_start_ = Clock::now();
    fps_window_frames_ = 0;
  }
  worker_ = std::thread(&CaptureSession::Run, this);
}

void CaptureSession::Stop() {
  stop_requested_ = true;
  if (worker_.joinable()) worker_.join();
  StopRecording();
  std::lock_guard<std::mutex> lock(mutex_);
  if (stats_.state == SessionState::kRunning || stats_.state == SessionState::kOpening) {
    stats_.state = SessionState::kStopped;
  }
}

void CaptureSession::Run() {
  auto fail = [&](SessionState state, const SourceStatus& status) {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.state = state;
    stats_.message = status.message;
  };
  try {
    if (!opened_) {
      const SourceStatus s = source_->Open();
      if (!s.ok()) return fail(SessionState::kError, s);
      opened_ = true;
    }
    const SourceStatus s = source_->Start();
    if (!s.ok()) return fail(SessionState::kError, s);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stats_.info = source_->Info();
      stats_.state = SessionState::kRunning;
    }
    std::optional<std::pair<TakeWriterOptions, TakeMetadata>> pending;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      pending.swap(pending_recording_);
    }
    if (pending) StartRecording(pending->first, std::move(pending->second));  // throws -> kError
    StereoFrame frame;
    int damaged_in_a_row = 0;
    while (!stop_requested_) {
      const SourceStatus r = source_->Read(&frame, 0.25);
      if (r.code == Code::kTimeout) continue;
      if (r.code == Code::kEndOfStream) {
        source_->Stop();
        return fail(SessionState::kEnded, r);
      }
      if (!r.ok() && source_->CanSeek() && r.code != Code::kNotOpen && ++damaged_in_a_row <= 30) {
        // A damaged frame of a recorded take: skipped (the source goes on after it) and counted.
        std::lock_guard<std::mutex> lock(mutex_);
        stats_.message = r.message + ": skipped";
        stats_.source_dropped = source_->Counters().frames_dropped;
        continue;
      }
      if (!r.ok()) {
        source_->Stop();
        return fail(SessionState::kError, r);
      }
      damaged_in_a_row = 0;
      if (callback_) callback_(frame);
      nlohmann::json truth = nullptr;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (writer_ && truth_) truth = truth_(frame);
      }
      std::lock_guard<std::mutex> lock(mutex_);
      if (writer_) {
        writer_->Push(frame, truth);
        stats_.writer = writer_->Stats();
        stats_.recording_seconds = std::chrono::duration<double>(Clock::now() - recording_start_).count();
      }
      latest_ = frame.Clone();
      const SourceCounters c = source_->Counters();
      stats_.frames = c.frames_delivered;
      stats_.source_dropped = c.frames_dropped;
      stats_.skew_ms = frame.SkewS() * 1e3;
      stats_.max_abs_skew_ms = std::max(stats_.max_abs_skew_ms, std::abs(stats_.skew_ms));
      ++fps_window_frames_;
      const double window_s = std::chrono::duration<double>(Clock::now() - fps_window_start_).count();
      if (window_s >= 1.0) {
        stats_.fps = static_cast<double>(fps_window_frames_) / window_s;
        fps_window_frames_ = 0;
        fps_window_start_ = Clock::now();
      }
    }
    source_->Stop();
  } catch (const std::exception& e) {
    // A source or callback that throws ends the session with the message; nothing is lost.
    fail(SessionState::kError, SourceStatus::Make(Code::kIoError, e.what()));
  }
}

bool CaptureSession::LatestFrame(StereoFrame* frame, int64_t* last_index) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (latest_.left.empty() || latest_.index == *last_index) return false;
  *frame = latest_.Clone();
  *last_index = latest_.index;
  return true;
}

SessionStats CaptureSession::Stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  SessionStats s = stats_;
  s.recording = writer_ != nullptr;
  if (writer_) s.writer = writer_->Stats();
  return s;
}

void CaptureSession::StartRecording(const TakeWriterOptions& options, TakeMetadata metadata) {
  const SourceInfo info = [&] {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stats_.state != SessionState::kRunning) {
      throw Error("capture session: start the source before recording");
    }
    if (writer_) throw Error("capture session: already recording to " + writer_->directory());
    return stats_.info;
  }();
  metadata.source_kind = info.kind;
  metadata.source_description = info.description;
  metadata.width_px = info.width_px;
  metadata.height_px = info.height_px;
  metadata.rate_hz = info.rate_hz;
  auto writer = std::make_unique<TakeWriter>(options, std::move(metadata));
  writer->Open();
  std::lock_guard<std::mutex> lock(mutex_);
  writer_ = std::move(writer);
  recording_start_ = Clock::now();
}

void CaptureSession::RecordFromStart(const TakeWriterOptions& options, TakeMetadata metadata) {
  options.Check();
  std::lock_guard<std::mutex> lock(mutex_);
  pending_recording_.emplace(options, std::move(metadata));
}

TakeWriterStats CaptureSession::StopRecording() {
  std::unique_ptr<TakeWriter> writer;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    writer = std::move(writer_);
  }
  if (!writer) {
    std::lock_guard<std::mutex> lock(mutex_);
    return stats_.writer;
  }
  TakeWriterStats final_stats = writer->Close();
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.writer = final_stats;
  return final_stats;
}

}  // namespace facecap
