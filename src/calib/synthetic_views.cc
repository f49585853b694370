#include "facecap/calib/synthetic_views.h"

#include <cmath>
#include <random>

#include "facecap/core/error.h"

namespace facecap::calib {

StereoRig ReferenceStereoRig() {
  StereoRig rig;
  CameraIntrinsics& l = rig.left;
  l.width_px = 640, l.height_px = 480;
  l.fx_px = 800, l.fy_px = 798, l.cx_px = 322.5, l.cy_px = 237.5;
  l.dist = {-0.08, 0.02, 0, 0, 0};
  CameraIntrinsics& r = rig.right;
  r.width_px = 640, r.height_px = 480;
  r.fx_px = 805, r.fy_px = 803, r.cx_px = 317.0, r.cy_px = 243.0;
  r.dist = {-0.06, 0.015, 0, 0, 0};
  const double deg = M_PI / 180;
  // x_right = R (x_left - C): right camera centre C = (120, 0, 0) mm, turned 5 deg about y towards
  // the left camera's axis, with a little tilt and roll.
  rig.right_from_left.R = RotationFromEulerXyz(0.3 * deg, 5.0 * deg, 0.5 * deg);
  rig.right_from_left.t_mm = -(rig.right_from_left.R * Eigen::Vector3d(120, 0, 0));
  return rig;
}

void TargetPoseOptions::Check() const {
  if (!(min_distance_mm > 0) || !(max_distance_mm >= min_distance_mm))
    throw Error("TargetPoseOptions: need 0 < min_distance_mm <= max_distance_mm");
  if (!(max_tilt_rad >= 0 && max_tilt_rad < 1.4)) throw Error("TargetPoseOptions: max_tilt_rad must be in [0, 1.4)");
  if (!(max_roll_rad >= 0) || !(margin_px >= 0)) throw Error("TargetPoseOptions: roll and margin must be >= 0");
}

bool SheetFullyVisible(const CameraIntrinsics& cam, const Rigid3d& camera_from_target, const PlanarTarget& t,
                       double margin) {
  // Printed side facing the camera: the target's +z (into the sheet) points away from the camera.
  const Eigen::Vector3d normal = camera_from_target.R.col(2);
  if (normal.dot(camera_from_target.t_mm) <= 0) return false;
  for (int k = 0; k <= 8; ++k) {  // corners and edge midpoints (distortion bends the edges)
    const double fx = (k % 3) / 2.0, fy = static_cast<double>(k / 3) / 2.0;  // rows 0, 1, 2
    const Eigen::Vector3d p(t.sheet_origin_mm.x() + fx * t.width_mm, t.sheet_origin_mm.y() + fy * t.height_mm, 0);
    const auto q = cam.Project(camera_from_target * p);
    if (!q || q->x() < margin || q->y() < margin || q->x() > cam.width_px - 1 - margin ||
        q->y() > cam.height_px - 1 - margin)
      return false;
  }
  return true;
}

std::vector<Rigid3d> RandomTargetPoses(const StereoRig& rig, const PlanarTarget& t, int count, uint64_t seed,
                                       const TargetPoseOptions& o) {
  o.Check();
  if (count < 0) throw Error("RandomTargetPoses: count must be >= 0");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0, 1);
  const Eigen::Vector3d centre_in_target(t.sheet_origin_mm.x() + t.width_mm / 2,
                                         t.sheet_origin_mm.y() + t.height_mm / 2, 0);
  std::vector<Rigid3d> poses;
  int tries = 0;
  while (static_cast<int>(poses.size()) < count) {
    if (++tries > 20000 * std::max(1, count))
      throw Error("RandomTargetPoses: no pose keeps the target inside both images; relax the options");
    const double dist = o.min_distance_mm + uni(rng) * (o.max_distance_mm - o.min_distance_mm);
    // A viewing direction near the middle of both cameras (the rig verges at ~1.3 m).
    const Eigen::Vector3d dir =
        Eigen::Vector3d(0.06 + 0.25 * (uni(rng) - 0.5), 0.25 * (uni(rng) - 0.5), 1).normalized();
    const Eigen::Vector3d centre = dist * dir;
    const double tilt = o.max_tilt_rad * std::sqrt(uni(rng)), azimuth = 2 * M_PI * uni(rng);
    const double roll = o.max_roll_rad * (2 * uni(rng) - 1);
    const Eigen::Vector3d axis(std::cos(azimuth), std::sin(azimuth), 0);
    Rigid3d pose;
    pose.R = Eigen::AngleAxisd(tilt, axis).toRotationMatrix() *
             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    pose.t_mm = centre - pose.R * centre_in_target;
    if (!SheetFullyVisible(rig.left, pose, t, o.margin_px)) continue;
    if (!SheetFullyVisible(rig.right, rig.right_from_left * pose, t, o.margin_px)) continue;
    poses.push_back(pose);
  }
  return poses;
}

}  // namespace facecap::calib
