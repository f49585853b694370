#include "facecap/core/camera.h"

#include <algorithm>
#include <cmath>

namespace facecap {

Eigen::Matrix3d CameraIntrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx_px, 0, cx_px, 0, fy_px, cy_px, 0, 0, 1;
  return k;
}

bool CameraIntrinsics::IsValid() const {
  return width_px > 0 && height_px > 0 && std::isfinite(fx_px) && std::isfinite(fy_px) && fx_px > 0 && fy_px > 0 &&
         std::isfinite(cx_px) && std::isfinite(cy_px);
}

Eigen::Vector2d CameraIntrinsics::Distort(const Eigen::Vector2d& n) const {
  const double k1 = dist[0], k2 = dist[1], p1 = dist[2], p2 = dist[3], k3 = dist[4];
  const double x = n.x(), y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x), y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

Eigen::Vector2d CameraIntrinsics::UndistortToNormalised(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d distorted((pixel.x() - cx_px) / fx_px, (pixel.y() - cy_px) / fy_px);
  // Gauss-Newton on Distort(n) = distorted, numerical Jacobian; converges in a few steps for the
  // distortions of real webcams.
  Eigen::Vector2d n = distorted;
  for (int it = 0; it < 20; ++it) {
    const Eigen::Vector2d r = Distort(n) - distorted;
    if (r.squaredNorm() < 1e-24) break;
    const double h = 1e-7;
    Eigen::Matrix2d J;
    J.col(0) = (Distort(n + Eigen::Vector2d(h, 0)) - Distort(n)) / h;
    J.col(1) = (Distort(n + Eigen::Vector2d(0, h)) - Distort(n)) / h;
    n -= J.inverse() * r;
  }
  return n;
}

Eigen::Vector2d CameraIntrinsics::UndistortPixel(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d n = UndistortToNormalised(pixel);
  return {fx_px * n.x() + cx_px, fy_px * n.y() + cy_px};
}

std::optional<Eigen::Vector2d> CameraIntrinsics::Project(const Eigen::Vector3d& p) const {
  if (!(p.z() > 1e-9)) return std::nullopt;
  const Eigen::Vector2d d = Distort(Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()));
  return Eigen::Vector2d(fx_px * d.x() + cx_px, fy_px * d.y() + cy_px);
}

Eigen::Matrix3d StereoRig::Fundamental() const {
  const Eigen::Vector3d& t = right_from_left.t_mm;
  Eigen::Matrix3d tx;
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  const Eigen::Matrix3d E = tx * right_from_left.R;
  return right.K().inverse().transpose() * E * left.K().inverse();
}

Eigen::Matrix3d RotationFromEulerXyz(double rx, double ry, double rz) {
  return (Eigen::AngleAxisd(rz, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rx, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d EulerXyzFromRotation(const Eigen::Matrix3d& R) {
  // R = Rz Ry Rx: R(2,0) = -sin(ry).
  const double ry = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double rx = std::atan2(R(2, 1), R(2, 2));
  const double rz = std::atan2(R(1, 0), R(0, 0));
  return {rx, ry, rz};
}

double RotationAngleBetween(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  const double c = ((R_a.transpose() * R_b).trace() - 1.0) / 2.0;
  return std::acos(std::clamp(c, -1.0, 1.0));
}

}  // namespace facecap
