#include "facecap/tracking/triangulation.h"

#include <Eigen/Dense>
#include <cmath>

#include "facecap/core/error.h"

namespace facecap {
namespace {

Eigen::Matrix<double, 3, 4> ProjectionLeft(const StereoRig& rig) {
  Eigen::Matrix<double, 3, 4> P = Eigen::Matrix<double, 3, 4>::Zero();
  P.leftCols<3>() = rig.left.K();
  return P;
}

Eigen::Matrix<double, 3, 4> ProjectionRight(const StereoRig& rig) {
  Eigen::Matrix<double, 3, 4> Rt;
  Rt.leftCols<3>() = rig.right_from_left.R;
  Rt.col(3) = rig.right_from_left.t_mm;
  return rig.right.K() * Rt;
}

// Residuals (4) and Jacobian (4x3) of the undistorted-pixel reprojection of X in both views.
void Residuals(const Eigen::Matrix<double, 3, 4>* P, const Eigen::Vector2d* obs, const Eigen::Vector3d& X,
               Eigen::Vector4d* r, Eigen::Matrix<double, 4, 3>* J) {
  for (int v = 0; v < 2; ++v) {
    const Eigen::Vector3d h = P[v].leftCols<3>() * X + P[v].col(3);
    const double iz = 1.0 / h.z();
    (*r)(2 * v) = h.x() * iz - obs[v].x();
    (*r)(2 * v + 1) = h.y() * iz - obs[v].y();
    if (J) {
      J->row(2 * v) = (P[v].block<1, 3>(0, 0) - h.x() * iz * P[v].block<1, 3>(2, 0)) * iz;
      J->row(2 * v + 1) = (P[v].block<1, 3>(1, 0) - h.y() * iz * P[v].block<1, 3>(2, 0)) * iz;
    }
  }
}

}  // namespace

void TriangulationOptions::Check() const {
  if (!(min_ray_angle_rad >= 0 && min_ray_angle_rad < M_PI / 2))
    throw Error("triangulation: min_ray_angle_rad must be in [0, pi/2)");
  if (!(min_depth_mm >= 0)) throw Error("triangulation: min_depth_mm must be >= 0");
  if (max_iterations < 0 || max_iterations > 100) throw Error("triangulation: max_iterations must be 0..100");
}

std::optional<StereoPoint> TriangulateUndistorted(const StereoRig& rig, const Eigen::Vector2d& l,
                                                  const Eigen::Vector2d& r, const TriangulationOptions& options) {
  options.Check();
  if (!rig.left.IsValid() || !rig.right.IsValid())
    throw Error("triangulation: the rig's intrinsics are invalid (focal lengths or image size)");
  if (!l.allFinite() || !r.allFinite()) throw Error("triangulation: non-finite pixel coordinates");
  // Ray angle check.
  const Eigen::Vector3d ray_l = (rig.left.K().inverse() * l.homogeneous()).normalized();
  const Eigen::Vector3d ray_r_in_left =
      (rig.right_from_left.R.transpose() * (rig.right.K().inverse() * r.homogeneous())).normalized();
  const double angle = std::acos(std::clamp(ray_l.dot(ray_r_in_left), -1.0, 1.0));
  if (angle < options.min_ray_angle_rad) return std::nullopt;

  const Eigen::Matrix<double, 3, 4> P[2] = {ProjectionLeft(rig), ProjectionRight(rig)};
  const Eigen::Vector2d obs[2] = {l, r};
  // DLT: x cross (P X) = 0, two rows per view, rows normalised for conditioning.
  Eigen::Matrix4d A;
  for (int v = 0; v < 2; ++v) {
    A.row(2 * v) = obs[v].x() * P[v].row(2) - P[v].row(0);
    A.row(2 * v + 1) = obs[v].y() * P[v].row(2) - P[v].row(1);
  }
  for (int i = 0; i < 4; ++i) A.row(i).normalize();
  Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d Xh = svd.matrixV().col(3);
  if (std::abs(Xh(3)) < 1e-12) return std::nullopt;  // point at infinity
  Eigen::Vector3d X = Xh.head<3>() / Xh(3);

  StereoPoint out;
  Eigen::Vector4d res;
  Residuals(P, obs, X, &res, nullptr);
  double cost = 0.5 * res.squaredNorm();
  out.summary.initial_cost = cost;
  out.summary.converged = true;
  out.summary.message = "DLT only";
  if (options.refine) {
    out.summary.converged = false;
    out.summary.message = "reached max_iterations";
    for (int it = 0; it < options.max_iterations; ++it) {
      Eigen::Matrix<double, 4, 3> J;
      Residuals(P, obs, X, &res, &J);
      const Eigen::Matrix3d H = J.transpose() * J;
      const Eigen::Vector3d g = J.transpose() * res;
      const Eigen::Vector3d step = H.ldlt().solve(-g);
      if (!step.allFinite()) {
        out.summary.message = "singular normal equations";
        break;
      }
      const Eigen::Vector3d X_new = X + step;
      Eigen::Vector4d res_new;
      Residuals(P, obs, X_new, &res_new, nullptr);
      const double cost_new = 0.5 * res_new.squaredNorm();
      out.summary.iterations = it + 1;
      if (cost_new > cost) {  // the DLT start is already near the minimum; stop on no progress
        out.summary.converged = true;
        out.summary.message = "no further decrease";
        break;
      }
      X = X_new;
      const double decrease = cost - cost_new;
      cost = cost_new;
      if (step.norm() < 1e-9 * (1 + X.norm()) || decrease < 1e-14) {
        out.summary.converged = true;
        out.summary.message = "step below tolerance";
        break;
      }
    }
  }
  out.summary.final_cost = cost;
  Residuals(P, obs, X, &res, nullptr);
  out.reprojection_error_px = std::sqrt(res.squaredNorm() / 2.0);
  out.summary.rms_px = out.reprojection_error_px;
  const Eigen::Vector3d X_right = rig.right_from_left * X;
  if (X.z() < options.min_depth_mm || X_right.z() < options.min_depth_mm) return std::nullopt;
  out.point_in_left_mm = X;
  return out;
}

std::optional<StereoPoint> TriangulateStereo(const StereoRig& rig, const Eigen::Vector2d& left_px,
                                             const Eigen::Vector2d& right_px, const TriangulationOptions& options) {
  if (!left_px.allFinite() || !right_px.allFinite()) throw Error("triangulation: non-finite pixel coordinates");
  if (!rig.left.IsValid() || !rig.right.IsValid())
    throw Error("triangulation: the rig's intrinsics are invalid (focal lengths or image size)");
  return TriangulateUndistorted(rig, rig.left.UndistortPixel(left_px), rig.right.UndistortPixel(right_px), options);
}

}  // namespace facecap
