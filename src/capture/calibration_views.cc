#include "facecap/capture/calibration_views.h"

#include <cmath>
#include <random>

#include "facecap/capture/rig_json.h"
#include "facecap/core/error.h"

namespace facecap {

void CalibrationViewOptions::Check() const {
  if (views < 1) throw Error("CalibrationViewOptions: views must be >= 1");
  if (!(min_distance_mm > 0) || !(max_distance_mm >= min_distance_mm)) {
    throw Error("CalibrationViewOptions: need 0 < min_distance_mm <= max_distance_mm");
  }
  if (!(max_tilt_rad >= 0 && max_tilt_rad < 1.4))
    throw Error("CalibrationViewOptions: max_tilt_rad must be in [0, 1.4)");
  if (!(margin_px >= 0)) throw Error("CalibrationViewOptions: margin_px must be >= 0");
  render.Check();
}

std::vector<CalibrationView> RenderCalibrationViews(const PlanarTarget& target, const StereoRig& rig,
                                                    const Rigid3d& left_from_centre,
                                                    const CalibrationViewOptions& options) {
  options.Check();
  if (target.points_mm.empty()) throw Error("RenderCalibrationViews: the target has no features");
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> depth(options.min_distance_mm, options.max_distance_mm);
  const Eigen::Vector3d sheet_centre(target.sheet_origin_mm.x() + target.width_mm / 2,
                                     target.sheet_origin_mm.y() + target.height_mm / 2, 0);
  auto inside = [&](const CameraIntrinsics& c, const Eigen::Vector2d& p) {
    return p.x() >= options.margin_px && p.y() >= options.margin_px && p.x() <= c.width_px - 1 - options.margin_px &&
           p.y() <= c.height_px - 1 - options.margin_px;
  };
  std::vector<CalibrationView> views;
  for (int v = 0; v < options.views; ++v) {
    bool found = false;
    for (int attempt = 0; attempt < 500 && !found; ++attempt) {
      const double z = depth(rng);
      // Lateral offsets grow with distance, so the target sweeps the whole field of view.
      const Eigen::Vector3d centre_in_centre(unit(rng) * 0.18 * z, unit(rng) * 0.12 * z, z);
      Rigid3d centre_from_target;
      centre_from_target.R = RotationFromEulerXyz(unit(rng) * options.max_tilt_rad, unit(rng) * options.max_tilt_rad,
                                                  unit(rng) * options.max_roll_rad);
      centre_from_target.t_mm = centre_in_centre - centre_from_target.R * sheet_centre;
      CalibrationView view;
      view.left_from_target = left_from_centre * centre_from_target;
      const Rigid3d right_from_target = rig.right_from_left * view.left_from_target;
      bool ok = true;
      for (const Eigen::Vector3d& p : target.points_mm) {
        const auto l = rig.left.Project(view.left_from_target * p);
        const auto r = rig.right.Project(right_from_target * p);
        if (!l || !r || !inside(rig.left, *l) || !inside(rig.right, *r)) {
          ok = false;
          break;
        }
        view.left_px.push_back(*l);
        view.right_px.push_back(*r);
      }
      // The printed side must face both cameras (target +z away from them).
      const Eigen::Vector3d normal_left = view.left_from_target.R.col(2);
      if (ok && (normal_left.dot(view.left_from_target.t_mm) <= 0 ||
                 (right_from_target.R.col(2)).dot(right_from_target.t_mm) <= 0)) {
        ok = false;
      }
      if (!ok) continue;
      capture::TargetRenderOptions render = options.render;
      render.colour = true;
      render.noise_seed = options.render.noise_seed * 1000003ull + static_cast<uint64_t>(v) * 2;
      view.frame.left = capture::RenderTarget(target, rig.left, view.left_from_target, render);
      render.noise_seed += 1;
      view.frame.right = capture::RenderTarget(target, rig.right, right_from_target, render);
      view.frame.index = v;
      view.frame.left_time_s = view.frame.right_time_s = v;
      views.push_back(std::move(view));
      found = true;
    }
    if (!found) {
      throw Error("RenderCalibrationViews: no pose keeps target '" + target.spec + "' inside both images at " +
                  std::to_string(options.min_distance_mm) + ".." + std::to_string(options.max_distance_mm) +
                  " mm (view " + std::to_string(v) + ")");
    }
  }
  return views;
}

nlohmann::json CalibrationViewTruthToJson(const PlanarTarget& target, const CalibrationView& view) {
  nlohmann::json left = nlohmann::json::array(), right = nlohmann::json::array();
  for (size_t i = 0; i < view.left_px.size(); ++i) {
    left.push_back({view.left_px[i].x(), view.left_px[i].y()});
    right.push_back({view.right_px[i].x(), view.right_px[i].y()});
  }
  return {{"view", view.frame.index},
          {"target", target.spec},
          {"left_from_target", RigidToJson(view.left_from_target)},
          {"left_px", left},
          {"right_px", right}};
}

}  // namespace facecap
