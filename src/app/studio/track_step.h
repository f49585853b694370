// The Track step of the studio's workflow: its panel (left column) and its per-frame work.
// The tracker belongs to the session (Session::tracking(): layout, options, the worker thread and
// its results); this state holds only what the view edits before it becomes an operation (colour
// samples, labelling clicks, display choices) and what the view keeps of the results (per-marker
// history for the plots, textures of the tracked frame and its masks).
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
#include "facecap/session/tracking.h"
#include "facecap/tracking/colour_predicate.h"
#include "facecap/tracking/marker_layout.h"
#include "facecap/tracking/marker_tracker.h"

namespace facecap::app {

struct Studio;
using session::TrackSnapshot;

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
  // The session's latest tracking result, read at each tick: what this UI frame draws.
  std::shared_ptr<const session::TrackSnapshot> snapshot;
  int worker_revision = -1;  // the session's tracker the history below belongs to

  std::string layout_path_field;  // typed, not loaded yet

  // Colour predicate: a preset or trained from brushed samples.
  StickerColour colour = StickerColour::kBlue;
  int colour_revision = -1;  // the session's predicate this view followed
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
