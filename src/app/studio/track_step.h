// The Track step of the studio's workflow: its panel (left column) and its per-frame work.
// The tracker runs on its own thread (track_worker.h); this state holds what the user edits
// (colour samples, labelling clicks, filter, display choices) and what the UI keeps of the
// results (per-marker history for the plots, textures of the tracked frame and its masks).
#pragma once

#include <Eigen/Core>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/studio/gl_renderer.h"
#include "app/studio/stereo_view.h"
#include "facecap/core/camera.h"
#include "facecap/tracking/colour_predicate.h"
#include "facecap/tracking/marker_layout.h"
#include "facecap/tracking/marker_tracker.h"

namespace facecap::app {

struct Studio;
class TrackWorker;
struct TrackSnapshot;

// What a click or drag on the camera images does.
enum class TrackTool { kSelect, kBrush, kLabel };
// How the colour predicate's mask is shown over the images.
enum class TrackMaskMode { kOff, kOverlay, kMaskOnly };
// The frame the viewport shows the 3D markers in.
enum class TrackViewportFrame { kHead, kCamera };
// The colour predicate in use: a preset sticker colour, or one trained from brushed samples.
enum class StickerColour { kBlue, kGreen, kRed, kYellow, kTrained };
// What the marker plot shows.
enum class PlotQuantity { kHead, kDivergence, kCamera };

// One dab of the colour brush, in image pixels of one view.
struct TrackBrushDab {
  View view = View::kLeft;
  Eigen::Vector2d px{0, 0};
  float radius_px = 4;
  bool positive = true;
};

// One marker in one tracked frame, kept for the trajectory and jitter plots.
struct TrackHistorySample {
  double time_s = 0;
  MarkerStatus status = MarkerStatus::kLost;
  std::optional<Eigen::Vector3d> in_camera_mm, in_head_mm, divergence_mm;
};

// What the Track step keeps between frames.
struct TrackStepState {
  bool enabled = true;                            // track the live source's frames
  std::shared_ptr<TrackWorker> worker;            // null until a source runs (or after a failure)
  const void* worker_source = nullptr;            // the CaptureSession the worker was made for
  std::string worker_error;                       // why no worker could be made
  std::shared_ptr<const TrackSnapshot> snapshot;  // the latest result (read each UI frame)
  int64_t last_submitted_index = -1;
  int tap_token = 0;  // the session's frame tap feeds the worker from the capture thread (0: not subscribed)

  std::optional<StereoRig> rig;  // what the running tracker uses (epipolar overlays)
  std::string rig_description;   // what the running tracker uses
  bool rig_is_fallback = false;  // the reference rig, not this source's calibration

  // Marker layout.
  MarkerLayout layout;
  std::string layout_path;  // empty: assets/markers/default_12.json
  std::string layout_path_field;

  // Colour predicate: a preset or trained from brushed samples.
  StickerColour colour = StickerColour::kBlue;
  int colour_revision = -1;  // the session's predicate the worker has
  std::optional<ColourSeparability> separability;
  std::vector<cv::Vec3b> positive_samples, negative_samples;
  std::vector<TrackBrushDab> dabs;
  float brush_radius_px = 3;
  bool brush_negative = false;  // left drag paints negative samples
  std::string predicate_save_path;

  // Tools and display.
  TrackTool tool = TrackTool::kSelect;
  TrackMaskMode mask = TrackMaskMode::kOff;
  bool show_candidates = true, show_labels = true, show_epipolar = true;
  int selected = 0;  // layout index of the selected marker
  TrackViewportFrame viewport_frame = TrackViewportFrame::kHead;
  bool show_divergence = true;

  // Labelling by clicks (the tracker is frozen meanwhile).
  bool labelling = false;
  bool freeze = false;           // the user froze the frame (to brush samples on it)
  bool label_right_too = false;  // also click the right view (else epipolar matching)
  std::vector<Eigen::Vector2d> label_left, label_right;

  // Filter and neutral.
  FilterSettings filter;
  bool filter_dirty = false;
  int neutral_frames = 30;

  // History for the plots (per marker, newest last) and the plot's choices.
  std::vector<std::deque<TrackHistorySample>> history;
  int64_t history_serial = -1;
  int history_length = 300;  // frames
  PlotQuantity plot_quantity = PlotQuantity::kHead;

  // The camera pose of the head when the viewport's camera-frame view was anchored.
  std::optional<Rigid3d> camera_from_head_ref;

  // Textures of the tracked frame (the overlays belong to it) and its masks.
  ImageTexture frame_left, frame_right, mask_left, mask_right;
  int64_t uploaded_serial = -1;
};

// Draws the step's panel in the workflow column; called only while the step is shown.
void DrawTrackStep(Studio& studio);
// Called every UI frame whatever step is shown (finishes background work, feeds live data).
void TickTrackStep(Studio& studio);

// Internals shared by the Track step's files.
void SetTrackStereoHooks(Studio& studio);    // track_overlay.cc
void SetTrackViewportHooks(Studio& studio);  // track_viewport.cc

}  // namespace facecap::app
