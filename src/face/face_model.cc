#include "facecap/face/face_model.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>

#include "facecap/core/error.h"
#include "facecap/face/muscle_models.h"

namespace facecap::face {
namespace {

double Smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Surface distance (mm, along mesh edges: Dijkstra, an upper bound on the geodesic) from the
// seed vertices; infinity where no seed is reachable.
std::vector<double> EdgeDistances(const Mesh& mesh, const std::vector<char>& seed) {
  const int n = mesh.VertexCount();
  std::vector<std::vector<std::pair<int, float>>> next(n);
  for (const auto& [a, b] : UniqueEdges(mesh.triangles)) {
    const float len = (mesh.positions_mm[a] - mesh.positions_mm[b]).norm();
    next[a].push_back({b, len});
    next[b].push_back({a, len});
  }
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (int v = 0; v < n; ++v)
    if (seed[v]) queue.push({dist[v] = 0.0, v});
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > dist[v]) continue;
    for (const auto& [w, len] : next[v])
      if (d + len < dist[w]) queue.push({dist[w] = d + len, w});
  }
  return dist;
}

}  // namespace

Eigen::Vector3f FaceModel::JawMove(const Eigen::Vector3f& p, double phi_rad) const {
  // Rodrigues about the hinge, then the hinge's slide (the condyle gliding forward).
  const Jaw& jaw = rig_.jaw;
  const Eigen::Vector3f r = p - jaw.hinge_mm;
  const float c = static_cast<float>(std::cos(phi_rad)), s = static_cast<float>(std::sin(phi_rad));
  return jaw.hinge_mm + static_cast<float>(phi_rad) * jaw.slide_mm_per_rad + c * r + s * jaw.axis.cross(r) +
         (1.0f - c) * jaw.axis.dot(r) * jaw.axis;
}

FaceModel::FaceModel(Mesh rest, MuscleRig rig) : rest_(std::move(rest)), rig_(std::move(rig)) {
  if (rest_.VertexCount() == 0) throw Error("face model: the rest mesh has no vertices");
  rig_.Validate("face model rig '" + rig_.name + "'");
  const int n = rest_.VertexCount(), muscles = static_cast<int>(rig_.muscles.size());
  std::vector<char> fixed(n);
  for (int v = 0; v < n; ++v) fixed[v] = IsStatic(rig_, rest_.positions_mm[v]);
  affected_.assign(DofCount(), {});
  unit_displacement_.assign(muscles, {});
  // The jaw's weights first: the masks of the muscles use them (MuscleMask).
  jaw_weight_.assign(n, 0.0f);
  std::vector<float> mouth_weight(n, 0.0f);
  const Jaw& jaw = rig_.jaw;
  std::vector<double> neck_distance;
  if (jaw.neck_fade_mm > 0) {  // geodesic fade from the vertices beyond the neck plane
    std::vector<char> seed(n, 0);
    for (int v = 0; v < n; ++v)
      seed[v] = !fixed[v] && jaw.neck_normal.dot(rest_.positions_mm[v] - jaw.neck_point_mm) >= 0;
    neck_distance = EdgeDistances(rest_, seed);
  }
  for (int v = 0; v < n; ++v) {
    if (fixed[v]) continue;
    mouth_weight[v] = JawMouthWeight(jaw, rest_.positions_mm[v]);
    jaw_weight_[v] = jaw.neck_fade_mm > 0
                         ? static_cast<float>(mouth_weight[v] * Smoothstep(0.0, jaw.neck_fade_mm, neck_distance[v]))
                         : JawWeight(jaw, rest_.positions_mm[v]);
  }
  std::vector<int> count(n, 0);
  for (int k = 0; k < muscles; ++k) {
    const MuscleMask mask = rig_.muscles[k].mask;
    for (int v = 0; v < n; ++v) {
      if (fixed[v]) continue;
      const float gain = mask == MuscleMask::kUpperLip   ? 1.0f - mouth_weight[v]
                         : mask == MuscleMask::kLowerLip ? mouth_weight[v]
                         : mask == MuscleMask::kJaw      ? jaw_weight_[v]
                                                         : 1.0f;
      if (gain <= 0.0f) continue;
      const Muscle& m = rig_.muscles[k];
      const Eigen::Vector3f d =
          gain * (m.type == MuscleType::kJawArc ? JawArcDisplacement(m, jaw, rest_.positions_mm[v])
                                                : MuscleDisplacement(m, rest_.positions_mm[v]));
      if (d.squaredNorm() == 0.0f) continue;
      affected_[k].push_back(v);
      unit_displacement_[k].push_back(d);
      ++count[v];
    }
  }
  for (int v = 0; v < n; ++v)
    if (jaw_weight_[v] > 0.0f) affected_[JawDof()].push_back(v);
  vertex_begin_.assign(n + 1, 0);
  for (int v = 0; v < n; ++v) vertex_begin_[v + 1] = vertex_begin_[v] + count[v];
  vertex_muscle_.resize(vertex_begin_[n]);
  vertex_displacement_.resize(vertex_begin_[n]);
  std::vector<int> fill(vertex_begin_.begin(), vertex_begin_.end() - 1);
  for (int k = 0; k < muscles; ++k)
    for (size_t i = 0; i < affected_[k].size(); ++i) {
      const int v = affected_[k][i];
      vertex_muscle_[fill[v]] = k;
      vertex_displacement_[fill[v]++] = unit_displacement_[k][i];
    }
}

std::string FaceModel::DofName(int dof) const {
  if (dof < 0 || dof >= DofCount()) throw Error("face model: DOF " + std::to_string(dof) + " out of range");
  return dof == JawDof() ? rig_.jaw.name : rig_.muscles[dof].name;
}
double FaceModel::DofMin(int dof) const {
  DofName(dof);
  return dof == JawDof() ? rig_.jaw.min_angle_rad : rig_.muscles[dof].min_contraction;
}
double FaceModel::DofMax(int dof) const {
  DofName(dof);
  return dof == JawDof() ? rig_.jaw.max_angle_rad : rig_.muscles[dof].max_contraction;
}

void FaceModel::CheckDofs(const std::vector<double>& dofs) const {
  if (static_cast<int>(dofs.size()) != DofCount())
    throw Error("face model: got " + std::to_string(dofs.size()) + " DOFs, the rig has " + std::to_string(DofCount()) +
                " (muscles then jaw)");
}

std::vector<double> FaceModel::ClampDofs(const std::vector<double>& dofs) const {
  CheckDofs(dofs);
  std::vector<double> out(dofs.size());
  for (int k = 0; k < DofCount(); ++k) {
    const double v = std::isfinite(dofs[k]) ? dofs[k] : 0.0;  // a NaN DOF acts as rest
    out[k] = std::clamp(v, DofMin(k), DofMax(k));
  }
  return out;
}

void FaceModel::DeformGeometric(const std::vector<double>& dofs, std::vector<Eigen::Vector3f>* positions) const {
  const std::vector<double> c = ClampDofs(dofs);
  *positions = rest_.positions_mm;
  for (int k = 0; k < JawDof(); ++k) {
    if (c[k] == 0.0) continue;
    const float ck = static_cast<float>(c[k]);
    const auto& ids = affected_[k];
    const auto& d = unit_displacement_[k];
    for (size_t i = 0; i < ids.size(); ++i) (*positions)[ids[i]] += ck * d[i];
  }
  const double angle = c[JawDof()];
  if (angle == 0.0) return;
  for (int v : affected_[JawDof()]) (*positions)[v] = JawMove((*positions)[v], jaw_weight_[v] * angle);
}

void FaceModel::DeformVertices(const std::vector<double>& dofs, const std::vector<int>& vertex_ids,
                               std::vector<Eigen::Vector3f>* out) const {
  const std::vector<double> c = ClampDofs(dofs);
  out->resize(vertex_ids.size());
  for (size_t i = 0; i < vertex_ids.size(); ++i) {
    const int v = vertex_ids[i];
    if (v < 0 || v >= rest_.VertexCount())
      throw Error("face model: vertex " + std::to_string(v) + " out of range (mesh has " +
                  std::to_string(rest_.VertexCount()) + ")");
    Eigen::Vector3f p = rest_.positions_mm[v];
    for (int e = vertex_begin_[v]; e < vertex_begin_[v + 1]; ++e)
      if (c[vertex_muscle_[e]] != 0.0) p += static_cast<float>(c[vertex_muscle_[e]]) * vertex_displacement_[e];
    const double angle = c[JawDof()] * jaw_weight_[v];
    (*out)[i] = angle == 0.0 ? p : JawMove(p, angle);
  }
}

Eigen::MatrixXd FaceModel::Jacobian(const std::vector<double>& dofs, const std::vector<int>& vertex_ids) const {
  std::vector<Eigen::Vector3f> deformed;
  DeformVertices(dofs, vertex_ids, &deformed);
  const std::vector<double> c = ClampDofs(dofs);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(3 * vertex_ids.size(), DofCount());
  const Eigen::Vector3d axis = rig_.jaw.axis.cast<double>();
  for (size_t i = 0; i < vertex_ids.size(); ++i) {
    const int v = vertex_ids[i];
    const double w = jaw_weight_[v], angle = c[JawDof()] * w;
    const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    for (int e = vertex_begin_[v]; e < vertex_begin_[v + 1]; ++e)
      J.block<3, 1>(3 * i, vertex_muscle_[e]) = R * vertex_displacement_[e].cast<double>();
    // Paper eq. 3: a rotational joint moves the vertex along axis x (e - r), scaled by its weight;
    // here the joint centre r = hinge + phi slide also moves, adding the slide: w (slide + axis x (e - r)).
    const Eigen::Vector3d slide = rig_.jaw.slide_mm_per_rad.cast<double>();
    const Eigen::Vector3d centre = rig_.jaw.hinge_mm.cast<double>() + angle * slide;
    J.block<3, 1>(3 * i, JawDof()) = w * (slide + axis.cross(deformed[i].cast<double>() - centre));
  }
  return J;
}

const std::vector<int>& FaceModel::AffectedVertices(int dof) const {
  DofName(dof);
  return affected_[dof];
}

const std::vector<Eigen::Vector3f>& FaceModel::UnitDisplacements(int dof) const {
  if (dof < 0 || dof >= JawDof()) throw Error("face model: DOF " + std::to_string(dof) + " is not a muscle");
  return unit_displacement_[dof];
}

std::vector<int> FaceModel::DofsAffectingVertex(int vertex) const {
  if (vertex < 0 || vertex >= rest_.VertexCount())
    throw Error("face model: vertex " + std::to_string(vertex) + " out of range");
  std::vector<int> out;
  for (int e = vertex_begin_[vertex]; e < vertex_begin_[vertex + 1]; ++e) out.push_back(vertex_muscle_[e]);
  if (jaw_weight_[vertex] > 0.0f) out.push_back(JawDof());
  return out;
}

}  // namespace facecap::face
