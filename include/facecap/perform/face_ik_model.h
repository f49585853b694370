// facecap::face::FaceModel as an IkModel: its DOFs (muscles, then the jaw), its vertex-subset
// deformation and analytic Jacobian, its zones of influence, and the paper's joints: a linear
// muscle's origin is its bone point (eq. 2), a sphincter's its centre, the jaw its hinge axis (eq. 3).
#pragma once

#include <mutex>

#include "facecap/face/face_model.h"
#include "facecap/perform/ik_model.h"

namespace facecap::perform {

class FaceIkModel : public IkModel {
 public:
  // Keeps a reference. The smoothness Gram matrix of the face's DOFs (surface_prior.h) is computed
  // at its first use (0.1-0.2 s; only the IK's smoothness prior needs it, off by default).
  explicit FaceIkModel(const face::FaceModel& face) : face_(face) {}

  int DofCount() const override { return face_.DofCount(); }
  DofInfo Dof(int dof) const override;
  void DeformVertices(const Eigen::VectorXd& dofs, const std::vector<int>& vertices,
                      std::vector<Eigen::Vector3d>* positions_mm) const override;
  bool VertexJacobian(const Eigen::VectorXd& dofs, const std::vector<int>& vertices,
                      Eigen::MatrixXd* jacobian) const override;
  bool Influences(int dof, int vertex) const override;
  PaperJoint Joint(int dof, const Eigen::VectorXd& dofs) const override;
  const Eigen::MatrixXd* SmoothnessGram() const override;  // thread-safe

  const face::FaceModel& face() const { return face_; }

 private:
  const face::FaceModel& face_;
  mutable std::once_flag gram_once_;
  mutable Eigen::MatrixXd gram_;
};

// std::vector <-> Eigen for DOF vectors.
std::vector<double> ToStdVector(const Eigen::VectorXd& x);
Eigen::VectorXd ToEigen(const std::vector<double>& x);

}  // namespace facecap::perform
