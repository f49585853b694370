// A marker tracker on the session's frame tap, as the studio's Track step runs one: each frame from
// the capture thread is tracked there and handed to the session's live feed at once; the newest
// result (with names, anchors and the neutral) is kept for the polling thread to publish. Used by
// tests/session/live_stream_test.cc and bench/live_link_bench.cc.
#pragma once

#include <memory>
#include <mutex>
#include <optional>

#include "facecap/session/session.h"
#include "facecap/tracking/marker_layout.h"
#include "facecap/tracking/marker_tracker.h"

namespace facecap::testing {

class TapTracker {
 public:
  // `feed_live`: false leaves the results to the polling thread (the path before issue 13's fix).
  TapTracker(session::Session& s, const StereoRig& rig, int neutral_frames = 8, bool feed_live = true)
      : session_(s), feed_(s.live_feed()), feed_live_(feed_live) {
    MarkerLayout layout = LoadDefaultTrackingLayout();
    for (const auto& m : layout.markers) anchors_.push_back(m.anchor);
    names_ = layout.Names();
    TrackerOptions options;
    options.neutral_frames = neutral_frames;
    tracker_ = std::make_unique<MarkerTracker>(rig, std::move(layout), s.ColourInUse(), options);
    token_ =
        s.frame_tap().Subscribe([this](const StereoFrame& frame, double captured_s) { OnFrame(frame, captured_s); });
  }
  ~TapTracker() { session_.frame_tap().Unsubscribe(token_); }

  // The newest tracked frame as the Track step publishes it (nullopt: none since the last call).
  std::optional<session::TrackedMarkers> TakeLatest() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::optional<session::TrackedMarkers> out;
    out.swap(latest_);
    return out;
  }

 private:
  void OnFrame(const StereoFrame& frame, double captured_s) {
    const TrackedFrame tracked = tracker_->Process(frame);
    session::TrackedMarkers m = session::LiveMarkers(tracked, captured_s);
    if (feed_live_) feed_->Push(m);
    m.names = names_;
    m.anchors = anchors_;
    if (tracker_->neutral().ready()) m.neutral_in_head_mm = tracker_->neutral().neutral_in_head();
    std::lock_guard<std::mutex> lock(mutex_);
    latest_ = std::move(m);
  }

  session::Session& session_;
  std::shared_ptr<session::LiveFeed> feed_;
  bool feed_live_;
  std::unique_ptr<MarkerTracker> tracker_;  // the capture thread's only
  std::vector<std::string> names_;
  std::vector<bool> anchors_;
  int token_ = 0;
  std::mutex mutex_;
  std::optional<session::TrackedMarkers> latest_;
};

}  // namespace facecap::testing
