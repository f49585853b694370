#include "undistort_map.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace facecap::capture_internal {

UndistortMap::UndistortMap(const CameraIntrinsics& camera, double step_px) : camera_(camera), step_(step_px) {
  // The lattice spans one step beyond the image on every side (discs at the border).
  nu_ = static_cast<int>(std::ceil(camera.width_px / step_)) + 4;
  nv_ = static_cast<int>(std::ceil(camera.height_px / step_)) + 4;
  nodes_.resize(static_cast<size_t>(nu_) * nv_);
  for (int j = 0; j < nv_; ++j)
    for (int i = 0; i < nu_; ++i)
      nodes_[static_cast<size_t>(j) * nu_ + i] = camera.UndistortToNormalised({-step_ + i * step_, -step_ + j * step_});
}

Eigen::Vector2d UndistortMap::Approx(double u, double v) const {
  const double fu = (u + step_) / step_, fv = (v + step_) / step_;
  const int iu = std::clamp(static_cast<int>(std::floor(fu)), 0, nu_ - 2);
  const int iv = std::clamp(static_cast<int>(std::floor(fv)), 0, nv_ - 2);
  const double a = fu - iu, b = fv - iv;
  const size_t k = static_cast<size_t>(iv) * nu_ + iu;
  return (1 - b) * ((1 - a) * nodes_[k] + a * nodes_[k + 1]) +
         b * ((1 - a) * nodes_[k + nu_] + a * nodes_[k + nu_ + 1]);
}

Eigen::Vector2d UndistortMap::Exact(double u, double v) const {
  const Eigen::Vector2d target((u - camera_.cx_px) / camera_.fx_px, (v - camera_.cy_px) / camera_.fy_px);
  Eigen::Vector2d n = Approx(u, v);
  for (int it = 0; it < 2; ++it) {
    const Eigen::Vector2d f = camera_.Distort(n);
    const Eigen::Vector2d r = f - target;
    if (r.squaredNorm() < 1e-26) break;
    const double h = 1e-7;
    Eigen::Matrix2d J;
    J.col(0) = (camera_.Distort(n + Eigen::Vector2d(h, 0)) - f) / h;
    J.col(1) = (camera_.Distort(n + Eigen::Vector2d(0, h)) - f) / h;
    n -= J.inverse() * r;
  }
  return n;
}

}  // namespace facecap::capture_internal
