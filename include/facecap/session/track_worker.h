// The Track step's tracker thread: the UI submits each new stereo frame and never waits; the
// worker runs MarkerTracker::Process on the newest one (older pending frames are dropped when it
// is busy), then publishes an immutable snapshot that the UI reads under a mutex.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "facecap/capture/stereo_frame.h"
#include "facecap/tracking/marker_tracker.h"

namespace facecap::session {

// One processed frame and the tracker's state after it (read-only once published).
struct TrackSnapshot {
  int64_t serial = 0;  // increases with every publication
  bool has_frame = false;
  StereoFrame frame;  // the images `result` belongs to
  TrackedFrame result;
  std::vector<MarkerStats> stats;  // per marker, since the template was (re-)initialised
  bool initialised = false;
  int neutral_collected = 0, neutral_needed = 0;
  bool neutral_ready = false;
  std::vector<Eigen::Vector3d> neutral_in_head;  // per marker, head frame, mm (NaN: never seen)
  cv::Mat mask_left, mask_right;                 // BGRA predicate masks (alpha = score) when requested
  FilterSettings filter;
  std::string predicate_name;
  double process_ms = 0;                                             // the last Process call
  double capture_time_s = std::numeric_limits<double>::quiet_NaN();  // the frame's, host clock (NaN unknown)
  int64_t processed = 0, dropped = 0;                                // frames since the worker started
  bool frozen = false;
};

// A message from the worker for the studio log.
struct TrackMessage {
  bool error = false;
  std::string text;
};

class TrackWorker {
 public:
  // Takes ownership of the tracker and starts the thread.
  explicit TrackWorker(std::unique_ptr<MarkerTracker> tracker);
  ~TrackWorker();  // stops and joins
  TrackWorker(const TrackWorker&) = delete;
  TrackWorker& operator=(const TrackWorker&) = delete;

  // Queues a frame for tracking; replaces (drops) a frame still waiting. Never blocks on tracking.
  // `capture_time_s`: the frame's capture time on the host's steady clock (session::FrameTap), NaN unknown.
  void SubmitFrame(StereoFrame frame, double capture_time_s = std::numeric_limits<double>::quiet_NaN());
  // Called on the worker thread with each tracked frame and its capture time, right after Process
  // (the live path: session::LiveFeed hands it to the Perform worker without the UI's poll).
  using OnTracked = std::function<void(const TrackedFrame& frame, double capture_time_s)>;
  void set_on_tracked(OnTracked on_tracked);
  // Runs `command` on the worker thread between frames; a non-empty return is logged as info.
  // An exception thrown by it is logged as an error.
  using Command = std::function<std::string(MarkerTracker&)>;
  void Post(Command command);
  // Frozen: frames are dropped and the last result stays (labelling by clicks).
  void SetFrozen(bool frozen);
  // Masks are computed for each frame (and for the frozen frame) while requested.
  void SetMaskRequested(bool requested);

  std::shared_ptr<const TrackSnapshot> Snapshot() const;
  std::vector<TrackMessage> TakeMessages();

 private:
  void Run();
  void Publish(std::shared_ptr<TrackSnapshot> snapshot);
  void Message(bool error, const std::string& text);

  std::unique_ptr<MarkerTracker> tracker_;  // used by the worker thread only
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<StereoFrame> pending_;
  double pending_capture_s_ = std::numeric_limits<double>::quiet_NaN();
  OnTracked on_tracked_;
  std::deque<Command> commands_;
  bool stop_ = false, frozen_ = false, mask_requested_ = false;
  int64_t dropped_ = 0;
  std::shared_ptr<const TrackSnapshot> snapshot_;
  std::vector<TrackMessage> messages_;
  std::string last_error_;
  std::thread thread_;
};

// Colours a predicate score image (CV_8UC1) as a BGRA overlay: accepted pixels magenta with
// alpha rising with the score, rejected pixels transparent.
cv::Mat MaskOverlayBgra(const cv::Mat& score);

}  // namespace facecap::session
