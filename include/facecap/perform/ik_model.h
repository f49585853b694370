// What the muscle IK (paper sec. 6.2) needs from a face animation system, as an interface: the
// degrees of freedom (muscle contractions and the jaw rotation, each 1-DOF with bounds), the
// forward map of a few vertices (the marker vertices only, so a solve never deforms the whole
// mesh), the paper's per-joint data for Algorithm 2 (eq. 2: a muscle draws a vertex towards its
// origin; eq. 3: the jaw rotates it about its axis), and which DOFs influence which vertex.
// face_ik_model.h adapts facecap::face's FaceModel; tests use small analytic models.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace facecap::perform {

enum class DofKind { kMuscle, kJaw };

// One degree of freedom of the face.
struct DofInfo {
  std::string name;
  DofKind kind = DofKind::kMuscle;
  double lower = 0.0;  // contraction range (muscle) or jaw angle range (rad)
  double upper = 1.0;
};

// The joint of one DOF as Algorithm 2 sees it, in mesh coordinates (mm).
struct PaperJoint {
  DofKind kind = DofKind::kMuscle;
  Eigen::Vector3d origin_mm = Eigen::Vector3d::Zero();      // muscle: the origin o of eq. 2
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();          // jaw: unit axis a' of eq. 3
  Eigen::Vector3d axis_point_mm = Eigen::Vector3d::Zero();  // jaw: a point r' on the axis (now)
  // jaw: how fast the axis itself moves (mm/rad; the condyle's forward slide, 0 for a pure hinge).
  Eigen::Vector3d axis_velocity_mm_per_rad = Eigen::Vector3d::Zero();

  // The paper's Jacobian entry for a point e (mm): eq. 2, o - e, for a muscle; eq. 3,
  // a' x (e - r'), for the jaw, plus the axis's own motion when it slides.
  Eigen::Vector3d Entry(const Eigen::Vector3d& e_mm) const {
    return kind == DofKind::kMuscle ? Eigen::Vector3d(origin_mm - e_mm)
                                    : Eigen::Vector3d(axis_velocity_mm_per_rad + axis.cross(e_mm - axis_point_mm));
  }
};

class IkModel {
 public:
  virtual ~IkModel() = default;

  virtual int DofCount() const = 0;
  virtual DofInfo Dof(int dof) const = 0;
  // Positions (mm, mesh frame) of `vertices` when the DOFs take `dofs`. Must be deterministic and
  // thread-compatible (const, no shared mutable state) so solves may run on worker threads.
  virtual void DeformVertices(const Eigen::VectorXd& dofs, const std::vector<int>& vertices,
                              std::vector<Eigen::Vector3d>* positions_mm) const = 0;
  // d position / d dof for `vertices` (3 rows per vertex, one column per DOF). Returns false when
  // the model has no analytic derivative; the solver then uses finite differences.
  virtual bool VertexJacobian(const Eigen::VectorXd& dofs, const std::vector<int>& vertices,
                              Eigen::MatrixXd* jacobian) const {
    (void)dofs;
    (void)vertices;
    (void)jacobian;
    return false;
  }
  // The DOFs' surface smoothness Gram matrix G (surface_prior.h: the thin-plate energy of the
  // surface displacement is c^T G c), for the DLS prior; nullptr when the model has none.
  virtual const Eigen::MatrixXd* SmoothnessGram() const { return nullptr; }
  // Whether DOF `dof` can move vertex `vertex` at all (its zone of influence, at rest).
  virtual bool Influences(int dof, int vertex) const = 0;
  // The paper's joint description (eqs. 2 and 3) of DOF `dof` at the current DOF values.
  virtual PaperJoint Joint(int dof, const Eigen::VectorXd& dofs) const = 0;

  // The rest DOF values (all zero contraction, jaw closed), clamped into the bounds.
  Eigen::VectorXd RestDofs() const;
  Eigen::VectorXd LowerBounds() const;
  Eigen::VectorXd UpperBounds() const;
  std::vector<std::string> DofNames() const;
};

}  // namespace facecap::perform
