// Writes a range-of-motion take as the tracker's marker CSV (io/marker_csv.h), for the actor-fit
// tests of the session and the command line: an "actor" (the face with its linear muscles'
// insertions a few mm off) holds a neutral for 10 frames, then each of the six expressions at 0.8:
// eased in over 8 frames, held 16, eased out over 8, then 6 frames of neutral. The markers are the
// default layout's nearest vertices, in a head frame turned and shifted from the mesh frame, with
// tracking noise. An expression that moves no marker by 1.6 mm or more is left out (DetectHolds
// reads a hold within 1 mm of the neutral as the neutral). Returns the number of holds.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "facecap/face/expressions.h"
#include "facecap/face/face_model.h"
#include "facecap/io/marker_csv.h"
#include "facecap/tracking/marker_layout.h"
#include "layout_vertices.h"

namespace facecap::testing {

inline int WriteRomTakeCsv(const face::FaceModel& face, const std::string& path, unsigned seed = 1,
                           double noise_mm = 0.05) {
  const MarkerLayout layout = LoadDefaultTrackingLayout();
  const std::vector<int> vertex = testing::NearestLayoutVertices(face.rest(), layout);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-2.5f, 2.5f);
  std::normal_distribution<double> noise(0.0, noise_mm);
  face::MuscleRig actor_rig = face.rig();
  for (auto& m : actor_rig.muscles)
    if (m.type == face::MuscleType::kLinear) m.insertion_mm += Eigen::Vector3f(u(rng), u(rng), 0.3f * u(rng));
  const face::FaceModel actor(face.rest(), actor_rig);
  const auto expressions =
      face::LoadExpressions(std::string(FACECAP_SOURCE_DIR) + "/assets/expressions/universal.json");
  const Eigen::Isometry3d head_from_mesh =
      Eigen::Translation3d(3, -40, -80) * Eigen::AngleAxisd(0.1, Eigen::Vector3d(1, 0.4, 0).normalized());
  std::vector<Eigen::Vector3d> neutral;
  for (int v : vertex) neutral.push_back(head_from_mesh * face.rest().positions_mm[v].cast<double>());
  MarkerCsvWriter writer(path, layout.Names());
  int64_t frame = 0;
  auto add = [&](const std::vector<double>& dofs) {
    std::vector<Eigen::Vector3f> p;
    actor.DeformVertices(dofs, vertex, &p);
    TrackedFrame tf;
    tf.index = frame;
    tf.time_s = frame / 30.0;
    ++frame;
    for (size_t i = 0; i < p.size(); ++i) {
      TrackedMarker m;
      m.status = MarkerStatus::kTracked;
      const Eigen::Vector3d head =
          head_from_mesh * p[i].cast<double>() + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      m.point_in_left_mm = head + Eigen::Vector3d(0, 0, 600);
      m.point_in_head_mm = head;
      m.divergence_mm = head - neutral[i];
      m.reprojection_error_px = 0.2;
      tf.markers.push_back(m);
    }
    writer.Write(tf);
  };
  for (int i = 0; i < 10; ++i) add(actor.RestDofs());
  int visible = 0;
  for (const auto& e : expressions) {
    std::vector<Eigen::Vector3f> held;
    actor.DeformVertices(face::ExpressionDofs(actor_rig, e, 0.8), vertex, &held);
    double move = 0;
    for (size_t i = 0; i < held.size(); ++i)
      move = std::max(move, static_cast<double>((held[i] - face.rest().positions_mm[vertex[i]]).norm()));
    if (move < 1.6) continue;  // no marker moves clearly (at the detector's 1 mm neutral band): left out
    ++visible;
    for (int i = 0; i < 32; ++i) {
      const double w = i < 8    ? 0.5 - 0.5 * std::cos(M_PI * i / 8)
                       : i < 24 ? 1.0
                                : 0.5 + 0.5 * std::cos(M_PI * (i - 24) / 8);
      add(face::ExpressionDofs(actor_rig, e, 0.8 * w));
    }
    for (int i = 0; i < 6; ++i) add(actor.RestDofs());
  }
  writer.Close();
  return visible;
}

}  // namespace facecap::testing
