#include "facecap/session/live_feed.h"

#include <cmath>

#include "facecap/perform/head_motion.h"

namespace facecap::session {

int FrameTap::Subscribe(Subscriber subscriber) {
  std::lock_guard<std::mutex> lock(mutex_);
  subscriber_ = std::move(subscriber);
  return ++token_;
}

void FrameTap::Unsubscribe(int token) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (token == token_) subscriber_ = nullptr;
}

bool FrameTap::subscribed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<bool>(subscriber_);
}

void FrameTap::Deliver(const StereoFrame& frame) {
  const double arrival_s = perform::SteadyClockNowS();
  std::lock_guard<std::mutex> lock(mutex_);  // held during the call: Unsubscribe waits for it
  clock_.Observe(frame.left_time_s, arrival_s);
  if (!subscriber_) return;
  // A camera stamping on the host's clock: its stamp. A source with a clock of its own (the synthetic
  // subject renders frame n at n / rate, however long rendering takes; a take's recorded times): its
  // delivery here, which a clock mapped by the soonest frame would drift from when it runs late.
  const double captured_s = clock_.SourceIsHostClock() ? clock_.ToHost(frame.left_time_s) : arrival_s;
  subscriber_(frame, std::isfinite(captured_s) ? captured_s : arrival_s);
}

void FrameTap::Reset() {
  std::lock_guard<std::mutex> lock(mutex_);
  clock_.Reset();
}

bool LiveFeed::Push(const TrackedMarkers& markers) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!worker_ || markers.frame_index < 0 || markers.in_head_mm.size() != marker_count_) return false;
  if (markers.frame_index == last_forwarded_) return false;
  worker_->Submit(LiveInput(markers));
  last_forwarded_ = markers.frame_index;
  ++forwarded_;
  return true;
}

void LiveFeed::Attach(PerformWorker* worker, size_t marker_count) {
  std::lock_guard<std::mutex> lock(mutex_);
  worker_ = worker;
  marker_count_ = marker_count;
  if (!worker) return;  // detached: the counts of the last run stay readable
  last_forwarded_ = -1;
  forwarded_ = 0;
}

int64_t LiveFeed::last_forwarded() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_forwarded_;
}

int64_t LiveFeed::forwarded() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return forwarded_;
}

TrackedMarkers LiveMarkers(const TrackedFrame& frame, double capture_time_s) {
  TrackedMarkers out;
  out.frame_index = frame.index;
  out.time_s = frame.time_s;
  out.capture_time_s = capture_time_s;
  out.in_camera_mm.assign(frame.markers.size(), std::nullopt);
  out.in_head_mm.assign(frame.markers.size(), std::nullopt);
  for (size_t i = 0; i < frame.markers.size(); ++i) {
    const TrackedMarker& m = frame.markers[i];
    if (m.status == MarkerStatus::kLost) continue;
    out.in_camera_mm[i] = m.point_in_left_mm;
    out.in_head_mm[i] = m.point_in_head_mm;
  }
  return out;
}

PerformInput LiveInput(const TrackedMarkers& tm) {
  PerformInput in;
  in.index = tm.frame_index;
  in.time_s = tm.time_s;
  in.markers_in_head_mm = tm.in_head_mm;
  // The camera frame's capture time (host clock); unknown (no source clock seen): now.
  in.capture_time_s = std::isfinite(tm.capture_time_s) ? tm.capture_time_s : perform::SteadyClockNowS();
  in.camera_from_head = perform::CameraFromHeadFromMarkers(tm.in_head_mm, tm.in_camera_mm);
  return in;
}

}  // namespace facecap::session
