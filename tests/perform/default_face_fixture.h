// The default face (assets/faces/default_face.obj), its default muscle rig and the default 12
// markers snapped to their nearest vertices, built once per test program; and helpers.
#pragma once

#include <Eigen/Core>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "facecap/core/mesh_io.h"
#include "facecap/face/default_rig.h"
#include "facecap/face/face_model.h"
#include "facecap/face/landmarks.h"
#include "facecap/perform/face_ik_model.h"

namespace facecap::perform::testing {

struct DefaultFace {
  std::unique_ptr<face::FaceModel> model;
  std::vector<int> marker_vertices;
  std::vector<std::string> marker_names;
  std::vector<int> anchors;                   // layout indices of the anchor markers
  std::vector<Eigen::Vector3d> canonical_mm;  // the layout's position_mm
};

inline const DefaultFace& Face() {
  static DefaultFace f = [] {
    DefaultFace d;
    const std::string assets = std::string(FACECAP_SOURCE_DIR) + "/assets";
    Mesh mesh = LoadMesh(assets + "/faces/default_face.obj", {MeshUnits::kMillimetres});
    const auto landmarks = face::LoadLandmarks(assets + "/faces/default_face_landmarks.json");
    face::MuscleRig rig = face::MakePaperRig(mesh, landmarks);  // the IK tests recover the paper's 17 + jaw
    std::ifstream in(assets + "/markers/default_12.json");
    const auto j = nlohmann::json::parse(in);
    for (const auto& m : j["markers"]) {
      const Eigen::Vector3f p(m["position_mm"][0].get<float>(), m["position_mm"][1].get<float>(),
                              m["position_mm"][2].get<float>());
      int best = 0;
      for (int v = 0; v < mesh.VertexCount(); ++v)
        if ((mesh.positions_mm[v] - p).squaredNorm() < (mesh.positions_mm[best] - p).squaredNorm()) best = v;
      d.marker_vertices.push_back(best);
      d.marker_names.push_back(m["name"].get<std::string>());
      if (m.value("anchor", false)) d.anchors.push_back(static_cast<int>(d.marker_names.size()) - 1);
      d.canonical_mm.push_back(p.cast<double>());
    }
    d.model = std::make_unique<face::FaceModel>(std::move(mesh), std::move(rig));
    return d;
  }();
  return f;
}

// A plausible expression: a few muscles engaged, the jaw a little open, symmetric-ish.
inline Eigen::VectorXd TrueDofs(const face::FaceModel& m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(m.DofCount());
  for (int d = 0; d < m.DofCount() - 1; ++d)
    if (u(rng) < 0.4) x(d) = m.DofMin(d) + 0.6 * u(rng) * (m.DofMax(d) - m.DofMin(d));
  x(m.JawDof()) = 0.12 * u(rng);
  return x;
}

inline double VertexRms(const face::FaceModel& m, const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  std::vector<Eigen::Vector3f> pa, pb;
  m.DeformGeometric(ToStdVector(a), &pa);
  m.DeformGeometric(ToStdVector(b), &pb);
  double sum = 0;
  for (size_t i = 0; i < pa.size(); ++i) sum += (pa[i] - pb[i]).squaredNorm();
  return std::sqrt(sum / pa.size());
}

}  // namespace facecap::perform::testing
