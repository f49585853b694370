// Internal: per-camera map from distorted pixel positions to undistorted normalised rays, on a
// lattice (bilinear between nodes), with an optional Newton refinement to machine precision.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "facecap/core/camera.h"

namespace facecap::capture_internal {

class UndistortMap {
 public:
  explicit UndistortMap(const CameraIntrinsics& camera, double step_px = 2.0);
  // Normalised undistorted (x/z, y/z) of pixel position (u, v); bilinear on the lattice.
  Eigen::Vector2d Approx(double u, double v) const;
  // Same, refined by Newton steps on Distort(n) = distorted(u, v): exact to ~1e-12.
  Eigen::Vector2d Exact(double u, double v) const;
  const CameraIntrinsics& camera() const { return camera_; }

 private:
  CameraIntrinsics camera_;
  double step_;
  int nu_ = 0, nv_ = 0;
  std::vector<Eigen::Vector2d> nodes_;
};

}  // namespace facecap::capture_internal
