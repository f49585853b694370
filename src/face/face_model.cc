#include "facecap/face/face_model.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "facecap/core/error.h"
#include "facecap/face/muscle_models.h"

namespace facecap::face {
namespace {

// p rotated by angle_rad about the line through `hinge` along unit `axis` (Rodrigues).
Eigen::Vector3f RotateAbout(const Eigen::Vector3f& p, const Eigen::Vector3f& hinge, const Eigen::Vector3f& axis,
                            double angle_rad) {
  const Eigen::Vector3f r = p - hinge;
  const float c = static_cast<float>(std::cos(angle_rad)), s = static_cast<float>(std::sin(angle_rad));
  return hinge + c * r + s * axis.cross(r) + (1.0f - c) * axis.dot(r) * axis;
}

}  // namespace

FaceModel::FaceModel(Mesh rest, MuscleRig rig) : rest_(std::move(rest)), rig_(std::move(rig)) {
  if (rest_.VertexCount() == 0) throw Error("face model: the rest mesh has no vertices");
  rig_.Validate("face model rig '" + rig_.name + "'");
  const int n = rest_.VertexCount(), muscles = static_cast<int>(rig_.muscles.size());
  std::vector<char> fixed(n);
  for (int v = 0; v < n; ++v) fixed[v] = IsStatic(rig_, rest_.positions_mm[v]);
  affected_.assign(DofCount(), {});
  unit_displacement_.assign(muscles, {});
  std::vector<int> count(n, 0);
  for (int k = 0; k < muscles; ++k)
    for (int v = 0; v < n; ++v) {
      if (fixed[v]) continue;
      const Eigen::Vector3f d = MuscleDisplacement(rig_.muscles[k], rest_.positions_mm[v]);
      if (d.squaredNorm() == 0.0f) continue;
      affected_[k].push_back(v);
      unit_displacement_[k].push_back(d);
      ++count[v];
    }
  jaw_weight_.assign(n, 0.0f);
  for (int v = 0; v < n; ++v) {
    if (fixed[v]) continue;
    jaw_weight_[v] = JawWeight(rig_.jaw, rest_.positions_mm[v]);
    if (jaw_weight_[v] > 0.0f) affected_[JawDof()].push_back(v);
  }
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
    throw Error("face model: got " + std::to_string(dofs.size()) + " DOFs, the rig has " +
                std::to_string(DofCount()) + " (muscles then jaw)");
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
  for (int v : affected_[JawDof()])
    (*positions)[v] = RotateAbout((*positions)[v], rig_.jaw.hinge_mm, rig_.jaw.axis, jaw_weight_[v] * angle);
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
    (*out)[i] = angle == 0.0 ? p : RotateAbout(p, rig_.jaw.hinge_mm, rig_.jaw.axis, angle);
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
    // Paper eq. 3: a rotational joint moves the vertex along axis x (e - r), scaled by its weight.
    J.block<3, 1>(3 * i, JawDof()) = w * axis.cross((deformed[i] - rig_.jaw.hinge_mm).cast<double>());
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
