// A tracker CSV of the default face performing known contractions (a smile and the jaw), written
// as `facecap track` writes one: head-frame positions with divergences, camera-frame positions, one
// marker lost once. Shared by the tests that run the same take through the command and the session.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "facecap/face/face_model.h"
#include "facecap/io/marker_csv.h"
#include "facecap/tracking/marker_layout.h"
#include "layout_vertices.h"

namespace facecap::testing {

// What the performed take holds: the head frame's pose from the mesh frame, the contractions at
// the take's peak (a sine over the frames after the neutral ones), noise, one lost marker.
struct PerformedTakeOptions {
  int neutral_frames = 4;
  double head_turn_rad = 0.15;
  Eigen::Vector3d head_turn_axis = Eigen::Vector3d(0.3, 1, 0);
  Eigen::Vector3d head_shift_mm = Eigen::Vector3d(2, -40, -70);
  std::vector<std::pair<std::string, double>> peak_dofs = {{"zygomatic_major_l", 0.7}, {"zygomatic_major_r", 0.6}};
  double jaw_peak_rad = 0.1;
  double noise_mm = 0;  // sigma of the Gaussian noise on every position (seed 5)
  int lost_frame = 7, lost_marker = 3;
  double reprojection_error_px = -1;  // written for every tracked marker (-1: the tracker's "none")
  // The left camera's pose from the head frame at each frame (null: 600 mm in front, still).
  std::function<Eigen::Isometry3d(int frame)> camera_from_head;
};

// The tracker's frames of the default face performing over `frames` frames (the default layout's
// markers), in a head frame turned and shifted from the mesh frame, the camera 600 mm away; the
// true contractions go to true_dofs.
inline std::vector<TrackedFrame> PerformedTakeFrames(const face::FaceModel& model, int frames,
                                                     std::vector<std::vector<double>>* true_dofs,
                                                     const PerformedTakeOptions& options = {}) {
  const MarkerLayout layout = LoadDefaultTrackingLayout();
  const std::vector<int> vertex = testing::NearestLayoutVertices(model.rest(), layout);
  Eigen::Isometry3d head_from_mesh = Eigen::Isometry3d::Identity();
  head_from_mesh.linear() =
      Eigen::AngleAxisd(options.head_turn_rad, options.head_turn_axis.normalized()).toRotationMatrix();
  head_from_mesh.translation() = options.head_shift_mm;
  std::vector<std::pair<int, double>> peaks;
  for (const auto& [name, value] : options.peak_dofs) {
    const int d = model.FindDof(name);
    if (d < 0) throw std::runtime_error("performed take: the face has no DOF '" + name + "'");
    peaks.emplace_back(d, value);
  }
  std::vector<TrackedFrame> out;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, options.noise_mm > 0 ? options.noise_mm : 1.0);
  auto jitter = [&] {
    if (options.noise_mm <= 0) return Eigen::Vector3d::Zero().eval();
    return Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  };
  std::vector<Eigen::Vector3d> neutral;
  for (int v : vertex) neutral.push_back(head_from_mesh * model.rest().positions_mm[v].cast<double>());
  const int moving = frames - options.neutral_frames;
  for (int f = 0; f < frames; ++f) {
    std::vector<double> dofs = model.RestDofs();
    const double w = f < options.neutral_frames ? 0.0 : std::sin(M_PI * (f - options.neutral_frames) / moving);
    for (const auto& [d, value] : peaks) dofs[d] = value * w;
    dofs[model.JawDof()] = options.jaw_peak_rad * w;
    true_dofs->push_back(dofs);
    std::vector<Eigen::Vector3f> pos;
    model.DeformVertices(dofs, vertex, &pos);
    Eigen::Isometry3d camera_from_head = Eigen::Isometry3d::Identity();
    camera_from_head.translation().z() = 600;
    if (options.camera_from_head) camera_from_head = options.camera_from_head(f);
    TrackedFrame tf;
    tf.index = f;
    tf.time_s = f / 30.0;
    for (size_t i = 0; i < vertex.size(); ++i) {
      TrackedMarker m;
      const bool lost = f == options.lost_frame && static_cast<int>(i) == options.lost_marker;
      m.status = lost ? MarkerStatus::kLost : MarkerStatus::kTracked;
      const Eigen::Vector3d head = head_from_mesh * pos[i].cast<double>() + jitter();
      m.point_in_head_mm = head;
      m.point_in_left_mm = camera_from_head * head;
      m.divergence_mm = head - neutral[i];
      m.reprojection_error_px = options.reprojection_error_px;
      tf.markers.push_back(m);
    }
    out.push_back(std::move(tf));
  }
  return out;
}

// The same take as the tracker's CSV in `dir`; returns its path.
inline std::string WritePerformedTake(const face::FaceModel& model, const std::string& dir, int frames,
                                      std::vector<std::vector<double>>* true_dofs,
                                      const PerformedTakeOptions& options = {}) {
  const std::string csv = dir + "/markers.csv";
  MarkerCsvWriter writer(csv, LoadDefaultTrackingLayout().Names());
  for (const TrackedFrame& f : PerformedTakeFrames(model, frames, true_dofs, options)) writer.Write(f);
  writer.Close();
  return csv;
}

}  // namespace facecap::testing
