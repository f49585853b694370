// Drives one StereoSource on a worker thread, for the studio's Capture panel and `facecap record`:
// open + start on the worker, keep the latest frame for previews, measure fps / drops / skew,
// and optionally record every frame to a take through a TakeWriter. All methods are thread-safe
// and never block on the camera; errors become the session's state and message.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "facecap/capture/stereo_source.h"
#include "facecap/capture/take_writer.h"

namespace facecap {

enum class SessionState { kIdle, kOpening, kRunning, kEnded, kStopped, kError };
const char* SessionStateName(SessionState state);

// A snapshot of the session for the UI.
struct SessionStats {
  SessionState state = SessionState::kIdle;
  std::string message;         // last error or end-of-stream reason
  SourceInfo info;             // valid from kRunning on
  double fps = 0;              // delivered frames per second, smoothed over ~1 s
  int64_t frames = 0;          // frames delivered by the source
  int64_t source_dropped = 0;  // the source's own drops (unpaired frames)
  double skew_ms = 0;          // right - left timestamp of the latest frame
  double max_abs_skew_ms = 0;  // since Start
  bool recording = false;
  TakeWriterStats writer;  // of the current or last recording
  double recording_seconds = 0;
};

class CaptureSession {
 public:
  explicit CaptureSession(std::unique_ptr<StereoSource> source);
  ~CaptureSession();  // Stop()s
  CaptureSession(const CaptureSession&) = delete;
  CaptureSession& operator=(const CaptureSession&) = delete;

  // Launches the worker: Open (first time only), Start, then Read in a loop. Returns at once.
  // No effect while running.
  void Start();
  // Stops the worker (and any recording) and waits for it; the source is Stopped, not closed.
  void Stop();

  // Copies the latest frame into `frame` when it is newer than `*last_index` (pass -1 first);
  // returns false when there is nothing new. Cheap enough to call every UI frame.
  bool LatestFrame(StereoFrame* frame, int64_t* last_index) const;
  SessionStats Stats() const;

  // Starts recording every following frame to a new take (throws facecap::Error when the folder
  // cannot be used). `metadata` may carry the rig and extra settings; the size, rate and source
  // are filled from the source.
  void StartRecording(const TakeWriterOptions& options, TakeMetadata metadata = {});
  // Records from the very first frame of the next Start (finite sources, `facecap record`). Call
  // before Start; a folder that cannot be used puts the session in kError with the message.
  void RecordFromStart(const TakeWriterOptions& options, TakeMetadata metadata = {});
  // Finishes the take (drains the queue); returns the writer's final counts.
  TakeWriterStats StopRecording();

  // Called on the worker thread after each frame (e.g. `facecap record` stopping after S seconds,
  // or the synthetic subject pushing truth). Set before Start.
  using FrameCallback = std::function<void(const StereoFrame&)>;
  void set_frame_callback(FrameCallback callback) { callback_ = std::move(callback); }
  // Optional per-frame truth for recordings (synthetic sources); set before Start.
  using TruthProvider = std::function<nlohmann::json(const StereoFrame&)>;
  void set_truth_provider(TruthProvider provider) { truth_ = std::move(provider); }

 private:
  void Run();

  std::unique_ptr<StereoSource> source_;
  bool opened_ = false;
  std::thread worker_;
  std::atomic<bool> stop_requested_{false};
  FrameCallback callback_;
  TruthProvider truth_;

  mutable std::mutex mutex_;
  StereoFrame latest_;
  SessionStats stats_;
  std::unique_ptr<TakeWriter> writer_;
  std::optional<std::pair<TakeWriterOptions, TakeMetadata>> pending_recording_;
  std::chrono::steady_clock::time_point recording_start_;
  std::chrono::steady_clock::time_point fps_window_start_;
  int64_t fps_window_frames_ = 0;
};

}  // namespace facecap
