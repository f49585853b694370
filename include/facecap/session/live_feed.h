// The live path off the UI thread (issue 13): capture thread -> tracker -> Perform worker, so a
// camera frame is solved and streamed without waiting for the UI's poll (at 15 UI fps each such
// wait costs up to 66 ms; the live-link goal is 5 ms from capture to the packet leaving).
//  - FrameTap: the open source's frames as they arrive, on the capture thread, each with its
//    capture time on the host's steady clock (a camera's own stamp when it stamps on that clock,
//    perform::CaptureClock; else the frame's arrival on the capture thread);
//    a tracker subscribes to it instead of taking the UI's preview frame.
//  - LiveFeed: the tracker's results, from its own thread, straight into the worker of a live run.
// Both are thread-safe; the Session owns them (frame_tap(), live_feed()) and keeps them across sources.
#pragma once

#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <vector>

#include "facecap/capture/stereo_frame.h"
#include "facecap/perform/frame_latency.h"
#include "facecap/session/perform_worker.h"
#include "facecap/session/tracked_markers.h"
#include "facecap/tracking/marker_tracker.h"

namespace facecap::session {

class FrameTap {
 public:
  // Called on the capture thread with each frame and its capture time (host steady clock, s).
  // Must not block for long (the source waits for it); a tracker hands the frame to its own thread.
  using Subscriber = std::function<void(const StereoFrame& frame, double capture_time_s)>;
  // Replaces the subscriber (null: none); returns a token for Unsubscribe.
  int Subscribe(Subscriber subscriber);
  // Removes the subscriber if it is still `token`'s; it is not called after this returns.
  void Unsubscribe(int token);
  bool subscribed() const;
  // The capture thread's call (CaptureSession's frame callback).
  void Deliver(const StereoFrame& frame);
  void Reset();  // a new source: its clock is learnt afresh

 private:
  mutable std::mutex mutex_;
  Subscriber subscriber_;
  int token_ = 0;
  perform::CaptureClock clock_;
};

class LiveFeed {
 public:
  // Any thread (the tracker's): a tracked frame goes straight to the attached worker when its
  // marker count is the run's (else it is ignored: the run polls the session's markers instead).
  // Returns true when the worker got it.
  bool Push(const TrackedMarkers& markers);
  // The live run (polling thread): frames go to `worker` from now on; null detaches (before the
  // worker goes). The worker must stay alive while attached.
  void Attach(PerformWorker* worker, size_t marker_count);
  int64_t last_forwarded() const;  // the last frame index the worker got through the feed; -1 none
  int64_t forwarded() const;       // frames forwarded since the last Attach of a worker

 private:
  mutable std::mutex mutex_;
  PerformWorker* worker_ = nullptr;
  size_t marker_count_ = 0;
  int64_t last_forwarded_ = -1, forwarded_ = 0;
};

// A tracker's frame as the session's markers (no names, anchors or neutral: what the live feed
// needs): camera- and head-frame positions of the markers not lost, the capture time (host clock).
TrackedMarkers LiveMarkers(const TrackedFrame& frame, double capture_time_s);

// The perform worker's input from a live tracked frame: head-frame markers, the capture time (NaN:
// now) and the head pose from the markers seen in both frames.
PerformInput LiveInput(const TrackedMarkers& markers);

}  // namespace facecap::session
