// The viewport's orbit camera: turns around a target point, pans and zooms; gives the view and
// projection matrices and the picking ray through a pixel.
#pragma once

#include <Eigen/Core>

#include "facecap/core/mesh.h"

namespace facecap::app {

class OrbitCamera {
 public:
  // Frames a bounding box from the front (+Z looks at the face).
  void Frame(const Bounds& bounds_mm);
  void Reset() { Frame(framed_); }
  void Orbit(float dx_px, float dy_px);  // mouse drag, pixels
  void Pan(float dx_px, float dy_px, float viewport_height_px);
  void Zoom(float wheel_steps);

  Eigen::Matrix4f View() const;                    // camera_from_mesh
  Eigen::Matrix4f Projection(float aspect) const;  // clip_from_camera (OpenGL)
  Eigen::Vector3f Eye() const;                     // camera centre, mesh mm
  // Ray through a viewport pixel (origin top-left): origin at the eye, direction not normalised.
  void Ray(float x_px, float y_px, float width_px, float height_px, Eigen::Vector3f* origin,
           Eigen::Vector3f* direction) const;

 private:
  Bounds framed_;
  Eigen::Vector3f target_ = Eigen::Vector3f::Zero();
  float distance_mm_ = 600.f;
  float yaw_rad_ = 0.f, pitch_rad_ = 0.f;
  float fov_y_rad_ = 0.6f;
  float near_mm_ = 5.f, far_mm_ = 10000.f;
};

}  // namespace facecap::app
