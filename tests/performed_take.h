// A tracker CSV of the default face performing known contractions (a smile and the jaw), written
// as `facecap track` writes one: head-frame positions with divergences, camera-frame positions, one
// marker lost once. Shared by the tests that run the same take through the command and the session.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <string>
#include <vector>

#include "facecap/face/face_model.h"
#include "facecap/io/marker_csv.h"
#include "facecap/tracking/marker_layout.h"
#include "layout_vertices.h"

namespace facecap::testing {

// The tracker's CSV of the default face smiling and opening the jaw over `frames` frames (the
// first 4 neutral), in a head frame turned and shifted from the mesh frame, the camera 600 mm away.
inline std::string WritePerformedTake(const face::FaceModel& model, const std::string& dir, int frames,
                                      std::vector<std::vector<double>>* true_dofs) {
  const MarkerLayout layout = LoadDefaultTrackingLayout();
  const std::vector<int> vertex = testing::NearestLayoutVertices(model.rest(), layout);
  Eigen::Isometry3d head_from_mesh = Eigen::Isometry3d::Identity();
  head_from_mesh.linear() = Eigen::AngleAxisd(0.15, Eigen::Vector3d(0.3, 1, 0).normalized()).toRotationMatrix();
  head_from_mesh.translation() = Eigen::Vector3d(2, -40, -70);
  const std::string csv = dir + "/markers.csv";
  MarkerCsvWriter writer(csv, layout.Names());
  std::vector<Eigen::Vector3d> neutral;
  for (int v : vertex) neutral.push_back(head_from_mesh * model.rest().positions_mm[v].cast<double>());
  for (int f = 0; f < frames; ++f) {
    std::vector<double> dofs = model.RestDofs();
    const double w = f < 4 ? 0.0 : std::sin(M_PI * (f - 4) / (frames - 4));
    dofs[model.FindDof("zygomatic_major_l")] = 0.7 * w;
    dofs[model.FindDof("zygomatic_major_r")] = 0.6 * w;
    dofs[model.JawDof()] = 0.1 * w;
    true_dofs->push_back(dofs);
    std::vector<Eigen::Vector3f> pos;
    model.DeformVertices(dofs, vertex, &pos);
    TrackedFrame tf;
    tf.index = f;
    tf.time_s = f / 30.0;
    for (size_t i = 0; i < vertex.size(); ++i) {
      TrackedMarker m;
      m.status = (f == 7 && i == 3) ? MarkerStatus::kLost : MarkerStatus::kTracked;
      const Eigen::Vector3d head = head_from_mesh * pos[i].cast<double>();
      m.point_in_head_mm = head;
      m.point_in_left_mm = head + Eigen::Vector3d(0, 0, 600);
      m.divergence_mm = head - neutral[i];
      tf.markers.push_back(m);
    }
    writer.Write(tf);
  }
  writer.Close();
  return csv;
}

}  // namespace facecap::testing
