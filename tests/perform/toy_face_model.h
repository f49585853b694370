// A small analytic face for IK tests: a dome of vertices, linear muscles that draw vertices inside
// a cosine falloff towards their origin (Waters-like), and a jaw that rotates the lower vertices
// about an x axis. Exact derivatives, so solvers can be checked against known truth.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "facecap/perform/ik_model.h"

namespace facecap::perform::testing {

class ToyFaceModel : public IkModel {
 public:
  struct Muscle {
    Eigen::Vector3d origin, insertion;
    double radius;  // falloff radius around the insertion, mm
  };

  explicit ToyFaceModel(bool analytic = true) : analytic_(analytic) {
    for (int j = -20; j <= 20; ++j)
      for (int i = -16; i <= 16; ++i) {
        const double x = 4.0 * i, y = 4.0 * j;
        rest_.emplace_back(x, y, 80.0 - 0.006 * (x * x + y * y));
      }
    auto on = [&](double x, double y) { return Eigen::Vector3d(x, y, 80.0 - 0.006 * (x * x + y * y)); };
    // Pairs on the two sides, like the real rig: zygomatics, brows, depressors, a mentalis.
    muscles_ = {{on(55, 30) + Eigen::Vector3d(0, 0, -15), on(22, -22), 28},
                {on(-55, 30) + Eigen::Vector3d(0, 0, -15), on(-22, -22), 28},
                {on(20, 75) + Eigen::Vector3d(0, 0, -10), on(18, 42), 22},
                {on(-20, 75) + Eigen::Vector3d(0, 0, -10), on(-18, 42), 22},
                {on(30, -70) + Eigen::Vector3d(0, 0, -10), on(20, -35), 20},
                {on(-30, -70) + Eigen::Vector3d(0, 0, -10), on(-20, -35), 20},
                {on(0, -78) + Eigen::Vector3d(0, 0, -12), on(0, -50), 18}};
    jaw_point_ = Eigen::Vector3d(0, 10, -20);
  }

  int DofCount() const override { return static_cast<int>(muscles_.size()) + 1; }
  DofInfo Dof(int d) const override {
    if (d < static_cast<int>(muscles_.size())) return {"muscle_" + std::to_string(d), DofKind::kMuscle, 0.0, 1.0};
    return {"jaw", DofKind::kJaw, -0.05, 0.35};
  }
  const std::vector<Eigen::Vector3d>& rest() const { return rest_; }
  int VertexNear(double x, double y) const {
    int best = 0;
    for (size_t i = 0; i < rest_.size(); ++i)
      if (std::hypot(rest_[i].x() - x, rest_[i].y() - y) < std::hypot(rest_[best].x() - x, rest_[best].y() - y))
        best = static_cast<int>(i);
    return best;
  }

  double Falloff(int k, const Eigen::Vector3d& v) const {
    const double d = (v - muscles_[k].insertion).norm() / muscles_[k].radius;
    return d < 1 ? 0.5 * (1 + std::cos(M_PI * d)) : 0.0;
  }
  double JawWeight(const Eigen::Vector3d& v) const {
    const double t = (-v.y() - 5.0) / 25.0;  // 0 above y = -5, 1 below y = -30
    return std::clamp(t, 0.0, 1.0);
  }

  Eigen::Vector3d Deform(const Eigen::VectorXd& x, int vertex,
                         Eigen::Matrix<double, 3, Eigen::Dynamic>* J = nullptr) const {
    const Eigen::Vector3d v = rest_[vertex];
    const int nm = static_cast<int>(muscles_.size());
    Eigen::Vector3d u = v;
    if (J) J->setZero(3, DofCount());
    for (int k = 0; k < nm; ++k) {
      const double f = Falloff(k, v);
      u += 0.35 * x(k) * f * (muscles_[k].origin - v);
      if (J) J->col(k) = 0.35 * f * (muscles_[k].origin - v);
    }
    const double a = JawWeight(v) * x(nm);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Eigen::Vector3d out = R * (u - jaw_point_) + jaw_point_;
    if (J) {
      for (int k = 0; k < nm; ++k) J->col(k) = R * J->col(k);
      J->col(nm) = JawWeight(v) * Eigen::Vector3d::UnitX().cross(out - jaw_point_);
    }
    return out;
  }

  void DeformVertices(const Eigen::VectorXd& x, const std::vector<int>& vertices,
                      std::vector<Eigen::Vector3d>* out) const override {
    out->resize(vertices.size());
    for (size_t j = 0; j < vertices.size(); ++j) (*out)[j] = Deform(x, vertices[j]);
  }
  bool VertexJacobian(const Eigen::VectorXd& x, const std::vector<int>& vertices, Eigen::MatrixXd* J) const override {
    if (!analytic_) return false;
    J->resize(3 * vertices.size(), DofCount());
    Eigen::Matrix<double, 3, Eigen::Dynamic> Jv;
    for (size_t j = 0; j < vertices.size(); ++j) {
      Deform(x, vertices[j], &Jv);
      J->middleRows<3>(3 * j) = Jv;
    }
    return true;
  }
  bool Influences(int d, int vertex) const override {
    if (d < static_cast<int>(muscles_.size())) return Falloff(d, rest_[vertex]) > 0;
    return JawWeight(rest_[vertex]) > 0;
  }
  PaperJoint Joint(int d, const Eigen::VectorXd&) const override {
    PaperJoint j;
    if (d < static_cast<int>(muscles_.size())) {
      j.kind = DofKind::kMuscle;
      j.origin_mm = muscles_[d].origin;
    } else {
      j.kind = DofKind::kJaw;
      j.axis = Eigen::Vector3d::UnitX();
      j.axis_point_mm = jaw_point_;
    }
    return j;
  }

 private:
  bool analytic_;
  std::vector<Eigen::Vector3d> rest_;
  std::vector<Muscle> muscles_;
  Eigen::Vector3d jaw_point_;
};

}  // namespace facecap::perform::testing
