// A face mesh driven by a muscle rig: the DOFs are the muscles' contractions (rig order) then the
// jaw angle (rad). Geometric mode (paper sec. 5; Waters 1987): each muscle displaces the vertices
// of its precomputed zone by contraction * (its displacement per unit contraction, from the rest
// positions), summed over muscles; then the jaw moves its region by weight * angle (rotation about
// the hinge axis, with the hinge's slide: Jaw). Zero DOFs give the rest mesh exactly.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "facecap/core/mesh.h"
#include "facecap/face/muscle_rig.h"

namespace facecap::face {

class FaceModel {
 public:
  // Precomputes each muscle's affected vertices and the jaw weights. Throws facecap::Error for an
  // invalid rig or an empty mesh.
  FaceModel(Mesh rest, MuscleRig rig);

  int DofCount() const { return rig_.DofCount(); }
  int JawDof() const { return DofCount() - 1; }
  std::string DofName(int dof) const;  // throws for a DOF out of range
  double DofMin(int dof) const;
  double DofMax(int dof) const;
  int FindDof(const std::string& name) const { return rig_.FindMuscle(name); }  // -1 when absent
  std::vector<double> RestDofs() const { return std::vector<double>(DofCount(), 0.0); }
  // Each DOF clamped to its range. Throws facecap::Error when the size is not DofCount().
  std::vector<double> ClampDofs(const std::vector<double>& dofs) const;

  // All vertex positions (mm) for the given DOFs (clamped). `positions_mm` is resized.
  void DeformGeometric(const std::vector<double>& dofs, std::vector<Eigen::Vector3f>* positions_mm) const;
  // Only the chosen vertices (for IK over marker vertices): out[i] = position of vertex_ids[i].
  // Throws facecap::Error for a vertex id out of range.
  void DeformVertices(const std::vector<double>& dofs, const std::vector<int>& vertex_ids,
                      std::vector<Eigen::Vector3f>* out) const;
  // Analytic Jacobian at the (clamped) DOFs: rows 3i..3i+2 = d position(vertex_ids[i]) / d dof (mm per
  // unit contraction; mm per rad for the jaw: w * axis x (p - hinge), paper eq. 3).
  Eigen::MatrixXd Jacobian(const std::vector<double>& dofs, const std::vector<int>& vertex_ids) const;

  // Vertices a DOF moves (sorted), for hover highlighting and IK (paper sec. 6.2).
  const std::vector<int>& AffectedVertices(int dof) const;
  // DOFs that move a vertex (sorted).
  std::vector<int> DofsAffectingVertex(int vertex) const;
  // Displacement (mm) per unit contraction of muscle `dof` at each of its AffectedVertices().
  const std::vector<Eigen::Vector3f>& UnitDisplacements(int dof) const;
  const std::vector<float>& JawWeights() const { return jaw_weight_; }  // one per vertex
  // p carried by the jaw at parameter phi_rad (= weight * angle): hinge + phi slide + R(phi)(p - hinge).
  Eigen::Vector3f JawMove(const Eigen::Vector3f& p, double phi_rad) const;

  const Mesh& rest() const { return rest_; }
  const MuscleRig& rig() const { return rig_; }

 private:
  void CheckDofs(const std::vector<double>& dofs) const;
  Mesh rest_;
  MuscleRig rig_;
  std::vector<std::vector<int>> affected_;                       // per DOF
  std::vector<std::vector<Eigen::Vector3f>> unit_displacement_;  // per muscle, parallel to affected_
  std::vector<float> jaw_weight_;                                // per vertex
  // By vertex: the muscles that move it and their unit displacements (CSR).
  std::vector<int> vertex_begin_;
  std::vector<int> vertex_muscle_;
  std::vector<Eigen::Vector3f> vertex_displacement_;
};

}  // namespace facecap::face
