// Shared synthetic truth for the Tsai tests: the paper's Unibrain Fire-i (640x480, 4.3 mm lens,
// 5.6 um pixels) with a little radial distortion.
#pragma once

#include <random>
#include <vector>

#include "facecap/calib/tsai.h"
#include "facecap/core/camera.h"

namespace facecap::calib::testing {

inline TsaiSensor FireISensor() {
  TsaiSensor s;
  s.Ncx = 640, s.Nfx = 640, s.dx_mm = s.dy_mm = 0.0056;
  s.dpx_mm = s.dx_mm * s.Ncx / s.Nfx, s.dpy_mm = s.dy_mm;
  s.cx_px = 320, s.cy_px = 240, s.sx = 1.0;
  return s;
}

inline TsaiCamera TruthCamera(double sx) {
  TsaiCamera c;
  c.sensor = FireISensor();
  c.f_mm = 4.3;
  c.kappa1_per_mm2 = 8e-3;
  c.cx_px = 324.5, c.cy_px = 236.0;
  c.sx = sx;
  c.camera_from_world.R = RotationFromEulerXyz(0.6, -0.25, 0.15);  // 34 deg tilt about x
  c.camera_from_world.t_mm = Eigen::Vector3d(-90, -60, 620);
  return c;
}

// A grid of points on plane z = z_mm, projected by `c`, with Gaussian pixel noise.
inline std::vector<TsaiPoint> GridPoints(const TsaiCamera& c, int nx, int ny, double pitch, double z_mm,
                                         double noise_px, std::mt19937* rng) {
  std::normal_distribution<double> noise(0, noise_px);
  std::vector<TsaiPoint> pts;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const Eigen::Vector3d w(i * pitch, j * pitch, z_mm);
      auto q = c.Project(w);
      if (!q || q->x() < 0 || q->y() < 0 || q->x() > 639 || q->y() > 479) continue;
      if (noise_px > 0) *q += Eigen::Vector2d(noise(*rng), noise(*rng));
      pts.push_back({w, *q});
    }
  return pts;
}

}  // namespace facecap::calib::testing
