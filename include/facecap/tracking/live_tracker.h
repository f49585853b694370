// Tracks every frame of a live stream, in order, on a thread of its own (issue 15: a live recording
// with tracking must lose no frame): the capture thread hands each frame over and never waits; a
// bounded queue absorbs the tracker's slower frames (a loaded machine, a full-image search before
// the template exists), and only a full queue drops a frame, counted. Unlike the studio's Track
// view, which shows the newest frame, no frame is skipped while the tracker keeps up on average.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "facecap/capture/stereo_frame.h"
#include "facecap/tracking/marker_tracker.h"

namespace facecap {

struct LiveTrackerStats {
  int64_t submitted = 0;  // Submit calls
  int64_t tracked = 0;    // frames MarkerTracker::Process returned
  int64_t dropped = 0;    // refused: the queue was full (or the tracker had stopped)
  int64_t failed = 0;     // Process threw (the frame is counted here, the message kept)
  int max_queue_depth = 0;
  double mean_process_ms = 0, max_process_ms = 0;  // wall time of Process
  std::string last_error;
};

class LiveTracker {
 public:
  // Called on the tracker's thread after each frame, in frame order.
  using ResultCallback = std::function<void(const StereoFrame& frame, const TrackedFrame& result)>;
  // Takes the tracker and starts the thread. Throws facecap::Error for a null tracker or
  // queue_capacity < 1.
  LiveTracker(std::unique_ptr<MarkerTracker> tracker, int queue_capacity = 32, ResultCallback on_result = {});
  ~LiveTracker();  // Finish()es
  LiveTracker(const LiveTracker&) = delete;
  LiveTracker& operator=(const LiveTracker&) = delete;

  // Queues `frame` (its images must not be written to afterwards: pass a clone when the caller
  // reuses its buffers). Never blocks on tracking; false when the frame was dropped.
  bool Submit(StereoFrame frame);
  // Tracks everything queued, stops the thread and returns the final counts. Idempotent.
  LiveTrackerStats Finish();
  LiveTrackerStats Stats() const;
  // The tracker, for reading its state once Finish() has returned.
  const MarkerTracker& tracker() const { return *tracker_; }

 private:
  void Run();

  std::unique_ptr<MarkerTracker> tracker_;
  int capacity_;
  ResultCallback on_result_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<StereoFrame> queue_;
  LiveTrackerStats stats_;
  double total_process_ms_ = 0;
  bool finishing_ = false;
  std::thread thread_;
};

}  // namespace facecap
