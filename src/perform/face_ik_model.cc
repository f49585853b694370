#include "facecap/perform/face_ik_model.h"

#include <algorithm>

#include "facecap/perform/surface_prior.h"

namespace facecap::perform {

std::vector<double> ToStdVector(const Eigen::VectorXd& x) { return std::vector<double>(x.data(), x.data() + x.size()); }

Eigen::VectorXd ToEigen(const std::vector<double>& x) {
  return Eigen::Map<const Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
}

const Eigen::MatrixXd* FaceIkModel::SmoothnessGram() const {
  std::call_once(gram_once_, [this] { gram_ = SurfaceSmoothnessGram(face_); });
  return &gram_;
}

DofInfo FaceIkModel::Dof(int dof) const {
  DofInfo info;
  info.name = face_.DofName(dof);
  info.kind = dof == face_.JawDof() ? DofKind::kJaw : DofKind::kMuscle;
  info.lower = face_.DofMin(dof);
  info.upper = face_.DofMax(dof);
  return info;
}

void FaceIkModel::DeformVertices(const Eigen::VectorXd& dofs, const std::vector<int>& vertices,
                                 std::vector<Eigen::Vector3d>* positions_mm) const {
  std::vector<Eigen::Vector3f> out;
  face_.DeformVertices(ToStdVector(dofs), vertices, &out);
  positions_mm->resize(out.size());
  for (size_t i = 0; i < out.size(); ++i) (*positions_mm)[i] = out[i].cast<double>();
}

bool FaceIkModel::VertexJacobian(const Eigen::VectorXd& dofs, const std::vector<int>& vertices,
                                 Eigen::MatrixXd* jacobian) const {
  *jacobian = face_.Jacobian(ToStdVector(dofs), vertices);
  return true;
}

bool FaceIkModel::Influences(int dof, int vertex) const {
  const auto& v = face_.AffectedVertices(dof);
  return std::binary_search(v.begin(), v.end(), vertex);
}

PaperJoint FaceIkModel::Joint(int dof, const Eigen::VectorXd& dofs) const {
  PaperJoint j;
  if (dof == face_.JawDof()) {
    // The hinge slides as the jaw opens (face::Jaw): at angle phi it sits at hinge + phi slide.
    const face::Jaw& jaw = face_.rig().jaw;
    const double angle = dof < dofs.size() ? std::clamp(dofs(dof), Dof(dof).lower, Dof(dof).upper) : 0.0;
    j.kind = DofKind::kJaw;
    j.axis = jaw.axis.cast<double>().normalized();
    j.axis_velocity_mm_per_rad = jaw.slide_mm_per_rad.cast<double>();
    j.axis_point_mm = jaw.hinge_mm.cast<double>() + angle * j.axis_velocity_mm_per_rad;
    return j;
  }
  const face::Muscle& m = face_.rig().muscles.at(dof);
  j.kind = DofKind::kMuscle;
  // A glide has no origin; Algorithm 2's o - e then points along it from the marker (a far origin).
  // A jaw arc turns about the jaw's hinge.
  j.origin_mm = (m.type == face::MuscleType::kLinear      ? m.bone_mm
                 : m.type == face::MuscleType::kSphincter ? m.centre_mm
                 : m.type == face::MuscleType::kJawArc
                     ? face_.rig().jaw.hinge_mm
                     : Eigen::Vector3f(m.insertion_mm + 1e3f * (m.insertion_mm - m.bone_mm).normalized()))
                    .cast<double>();
  return j;
}

}  // namespace facecap::perform
