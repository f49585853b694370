// A take of tracked markers the Map and Perform steps work on when no camera is live: read from a
// marker CSV written by `facecap track` / `facecap demo`, or made in-process from the virtual
// subject (the default face performing the six expressions, markers on their layout vertices).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "facecap/face/expressions.h"
#include "facecap/face/face_model.h"
#include "facecap/io/marker_csv.h"

namespace facecap::session {

struct MarkerTake {
  std::string source;              // the file, or "synthetic"
  std::vector<std::string> names;  // marker labels, file order
  std::vector<bool> anchors;       // from the default layout by name (false if absent)
  double rate_hz = 30.0;
  std::vector<int64_t> frame_numbers;
  std::vector<double> times_s;
  std::vector<std::vector<std::optional<Eigen::Vector3d>>> in_head_mm;  // frames x markers; nullopt = not tracked
  std::vector<Eigen::Vector3d> neutral_in_head_mm;                      // per marker; NaN when never known
  // A tracker CSV's every row, whatever its status (frames x markers; empty for a synthetic take):
  // the head-frame and camera-frame (left camera, mm) positions and the status ("tracked",
  // "carried", "lost"). The head's motion is measured from both frames' positions
  // (perform::CameraFromHeadFromMarkers); the stream carries the positions with their status.
  std::vector<std::vector<std::optional<Eigen::Vector3d>>> seen_in_head_mm, in_left_mm;
  std::vector<std::vector<std::string>> status;
  std::vector<std::vector<double>> true_dofs;  // synthetic takes only: the performance (frames x DOFs)

  int frame_count() const { return static_cast<int>(times_s.size()); }
  int marker_count() const { return static_cast<int>(names.size()); }
};

// Which of `names` the default marker layout has as anchors; none when the layout cannot be read
// (auto-suggest then says it needs anchors).
std::vector<bool> DefaultLayoutAnchorFlags(const std::vector<std::string>& names);

// Reads a tracker CSV (io/marker_csv.h). Head-frame positions of tracked markers become IK input
// (carried markers too with use_carried); the neutral is position - divergence averaged over the
// take, else the first head-frame position. Throws facecap::Error naming the file for no rows, no
// head-frame positions or frames out of order.
MarkerTake LoadMarkerTake(const std::string& path, bool use_carried = false);
// The same from a CSV's rows (`source` names them in messages), and from tracked frames kept in
// memory (`names`: the layout's labels, one per marker of every frame), exactly as their CSV reads
// back but without its rounding. Throws facecap::Error as LoadMarkerTake does, and for a frame
// whose marker count differs from the names'.
MarkerTake MarkerTakeFromRows(const std::vector<MarkerCsvRow>& rows, const std::string& source,
                              bool use_carried = false);
MarkerTake MarkerTakeFromTracked(const std::vector<TrackedFrame>& frames, const std::vector<std::string>& names,
                                 const std::string& source, bool use_carried = false);

// The virtual subject's take: `neutral_frames` at rest, then `frames` easing through each
// expression; markers at the default layout's vertices on `face`, in a head frame that differs
// from the mesh frame by a fixed rigid motion, with Gaussian noise (noise_mm, seeded).
MarkerTake MakeSyntheticTake(const face::FaceModel& face, const std::vector<face::Expression>& expressions,
                             int neutral_frames = 8, int frames = 120, double noise_mm = 0.05);

}  // namespace facecap::session
