// The marker tracker as a part of the Session (paper sec. 4, Algorithm 1): its layout and options,
// the worker thread it runs on over the open source's frames, and its latest result. The studio's
// Track view reads it and issues the tracking operations; `facecap track` runs the same tracker,
// built by the same code (TrackerInputs) from the same parts (rig, colour predicate, layout,
// options), over every frame of a recorded take (Session::TrackTake).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "facecap/core/camera.h"
#include "facecap/perform/frame_latency.h"
#include "facecap/session/track_worker.h"
#include "facecap/tracking/colour_predicate.h"
#include "facecap/tracking/marker_layout.h"
#include "facecap/tracking/marker_tracker.h"

namespace facecap::session {

struct TrackingPart {
  bool enabled = true;      // track the live source's frames
  MarkerLayout layout;      // loaded at the first use when empty (the default layout)
  std::string layout_path;  // empty: assets/markers/default_12.json
  // The tracker's options (the live studio: the defaults with the Track view's filter and neutral
  // frames; `facecap track`: the command's options).
  TrackerOptions options;
  // The live worker: made at the first frame of an open source; null before, after a failure
  // (`error` says why) or when the source, the layout or the options changed.
  std::shared_ptr<TrackWorker> worker;
  const void* worker_source = nullptr;  // the CaptureSession the worker was made for
  std::string error;
  std::shared_ptr<const TrackSnapshot> snapshot;  // the worker's latest result
  int64_t last_submitted_index = -1;
  // The frame tap feeds the worker from the capture thread (live_feed.h; 0: not subscribed, the
  // UI's TrackFrame submits instead).
  int tap_token = 0;
  bool from_capture = true;      // subscribe the worker to the frame tap (Session::SetTrackingFromCapture)
  bool frozen = false;           // frames are dropped; the last result stays
  std::optional<StereoRig> rig;  // what the worker uses (epipolar overlays)
  std::string rig_description;   // which rig that is, for the panel
  bool rig_is_fallback = false;  // calib's reference rig, not this source's calibration
  perform::CaptureClock clock;   // the source's timestamps on the host's steady clock
  int colour_revision = -1;      // the colour predicate the worker has
  int worker_revision = 0;       // grows with every new (or dropped) worker: views reset their history
  int revision = 0;              // grows with every new snapshot and every change above
};

// What a tracker is built from: the rig, the layout, the colour predicate and the options in use.
struct TrackerInputs {
  StereoRig rig;
  MarkerLayout layout;
  ColourPredicate predicate;
  TrackerOptions options;
  std::unique_ptr<MarkerTracker> Build() const;  // throws facecap::Error for bad options
};

// A recorded take tracked frame by frame (none dropped), as `facecap track` writes it.
struct TrackedTake {
  bool keep_candidates = false;                     // set before TrackTake: keep each frame's detections (diagnostics)
  std::vector<std::string> names;                   // the layout's labels, one per marker of every frame
  std::vector<TrackedFrame> frames;                 // the candidates are dropped (memory) unless keep_candidates
  std::vector<MarkerStats> stats;                   // per marker, since the template was initialised
  int64_t first_initialised = -1;                   // the frame the template was initialised at; -1: never
  double rate_hz = 0;                               // the source's rate, else the fallback asked for
  std::vector<Eigen::Vector3d> neutral_in_head_mm;  // the tracker's neutral reference; empty: never completed
  // The tracker's first 20 warnings, with their frames (also when the take failed part way).
  std::vector<std::pair<int64_t, std::string>> warnings;
  // Frames whose images could not be read: kept in `frames` with every marker lost (and warned of).
  int64_t unreadable_frames = 0;
};

}  // namespace facecap::session
