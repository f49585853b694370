#include "app/studio/orbit_camera.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace facecap::app {

void OrbitCamera::Frame(const Bounds& b) {
  framed_ = b;
  target_ = b.Centre();
  const float radius = std::max(1.f, 0.5f * b.Size().norm());
  distance_mm_ = radius / std::tan(0.5f * fov_y_rad_) * 1.05f;
  yaw_rad_ = 0.f;
  pitch_rad_ = 0.f;
  near_mm_ = std::max(0.5f, distance_mm_ * 0.01f);
  far_mm_ = distance_mm_ * 20.f;
}

void OrbitCamera::Orbit(float dx, float dy) {
  yaw_rad_ -= dx * 0.008f;
  pitch_rad_ = std::clamp(pitch_rad_ - dy * 0.008f, -1.5f, 1.5f);
}

void OrbitCamera::Pan(float dx, float dy, float viewport_height_px) {
  const float mm_per_px = 2.f * distance_mm_ * std::tan(0.5f * fov_y_rad_) / std::max(1.f, viewport_height_px);
  const Eigen::Matrix3f R = View().topLeftCorner<3, 3>().transpose();  // mesh_from_camera
  target_ += R * Eigen::Vector3f(-dx * mm_per_px, dy * mm_per_px, 0.f);
}

void OrbitCamera::Zoom(float steps) {
  distance_mm_ = std::clamp(distance_mm_ * std::pow(0.88f, steps), near_mm_ * 2.f, far_mm_ * 0.5f);
}

Eigen::Vector3f OrbitCamera::Eye() const {
  const Eigen::Vector3f offset(std::sin(yaw_rad_) * std::cos(pitch_rad_), std::sin(pitch_rad_),
                               std::cos(yaw_rad_) * std::cos(pitch_rad_));
  return target_ + distance_mm_ * offset;
}

Eigen::Matrix4f OrbitCamera::View() const {
  const Eigen::Vector3f eye = Eye();
  const Eigen::Vector3f f = (target_ - eye).normalized();
  const Eigen::Vector3f s = f.cross(Eigen::Vector3f::UnitY()).normalized();
  const Eigen::Vector3f u = s.cross(f);
  Eigen::Matrix4f view = Eigen::Matrix4f::Identity();
  view.block<1, 3>(0, 0) = s.transpose();
  view.block<1, 3>(1, 0) = u.transpose();
  view.block<1, 3>(2, 0) = -f.transpose();
  view(0, 3) = -s.dot(eye);
  view(1, 3) = -u.dot(eye);
  view(2, 3) = f.dot(eye);
  return view;
}

Eigen::Matrix4f OrbitCamera::Projection(float aspect) const {
  const float t = 1.f / std::tan(0.5f * fov_y_rad_);
  Eigen::Matrix4f p = Eigen::Matrix4f::Zero();
  p(0, 0) = t / aspect;
  p(1, 1) = t;
  p(2, 2) = (far_mm_ + near_mm_) / (near_mm_ - far_mm_);
  p(2, 3) = 2.f * far_mm_ * near_mm_ / (near_mm_ - far_mm_);
  p(3, 2) = -1.f;
  return p;
}

void OrbitCamera::Ray(float x, float y, float w, float h, Eigen::Vector3f* origin, Eigen::Vector3f* direction) const {
  const float t = std::tan(0.5f * fov_y_rad_);
  const float ndc_x = 2.f * x / w - 1.f, ndc_y = 1.f - 2.f * y / h;
  const Eigen::Vector3f dir_in_camera(ndc_x * t * w / h, ndc_y * t, -1.f);
  const Eigen::Matrix3f mesh_from_camera = View().topLeftCorner<3, 3>().transpose();
  *origin = Eye();
  *direction = mesh_from_camera * dir_in_camera;
}

}  // namespace facecap::app
