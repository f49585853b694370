#include "facecap/perform/head_motion.h"

#include <algorithm>
#include <cmath>

#include "facecap/tracking/head_frame.h"

namespace facecap::perform {

Rigid3d WorldFromCamera() {
  Rigid3d t;
  t.R = Eigen::Vector3d(1, -1, -1).asDiagonal();
  return t;
}

std::optional<Rigid3d> CameraFromHeadFromMarkers(const std::vector<std::optional<Eigen::Vector3d>>& in_head_mm,
                                                 const std::vector<std::optional<Eigen::Vector3d>>& in_camera_mm) {
  std::vector<Eigen::Vector3d> a, b;
  for (size_t i = 0; i < in_head_mm.size() && i < in_camera_mm.size(); ++i)
    if (in_head_mm[i] && in_camera_mm[i] && in_head_mm[i]->allFinite() && in_camera_mm[i]->allFinite()) {
      a.push_back(*in_head_mm[i]);
      b.push_back(*in_camera_mm[i]);
    }
  const auto fit = FitRigid(a, b);
  if (!fit) return std::nullopt;
  return fit->b_from_a;
}

Rigid3d MeshFromHead(const std::vector<Eigen::Vector3d>& neutral_in_head_mm, const Correspondences& correspondences,
                     const std::vector<Eigen::Vector3f>& rest_positions_mm) {
  std::vector<Eigen::Vector3d> a, b;
  for (const auto& [m, v] : correspondences.Pairs())
    if (m < static_cast<int>(neutral_in_head_mm.size()) && neutral_in_head_mm[m].allFinite() &&
        v < static_cast<int>(rest_positions_mm.size())) {
      a.push_back(neutral_in_head_mm[m]);
      b.push_back(rest_positions_mm[v].cast<double>());
    }
  const auto fit = FitRigid(a, b);
  return fit ? fit->b_from_a : Rigid3d{};
}

Eigen::Matrix3d RotationFromYawPitchRoll(double yaw, double pitch, double roll) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

Eigen::Vector3d YawPitchRollRad(const Eigen::Matrix3d& R) {
  // R = Ry(y) Rx(p) Rz(r): R(1,2) = -sin p, R(0,2) = cos p sin y, R(2,2) = cos p cos y,
  // R(1,0) = cos p sin r, R(1,1) = cos p cos r.
  const double pitch = std::asin(std::clamp(-R(1, 2), -1.0, 1.0));
  double yaw, roll;
  if (std::abs(R(1, 2)) < 1.0 - 1e-9) {
    yaw = std::atan2(R(0, 2), R(2, 2));
    roll = std::atan2(R(1, 0), R(1, 1));
  } else {  // gimbal lock: put everything into yaw
    yaw = std::atan2(-R(2, 0), R(0, 0));
    roll = 0.0;
  }
  // Positive pitch tilts the face down: a rotation about +X by +p turns +Z (out of the face) to -Y.
  return Eigen::Vector3d(yaw, pitch, roll);
}

HeadMotion::HeadMotion(const Rigid3d& mesh_from_head) : head_from_mesh_(mesh_from_head.Inverse()) {}

void HeadMotion::Reset() {
  origin_mm_.reset();
  last_ = HeadSample{};
}

HeadSample HeadMotion::Add(const std::optional<Rigid3d>& camera_from_head) {
  if (!camera_from_head) {
    HeadSample held = last_;
    held.tracked = false;
    return held;
  }
  const Rigid3d world_from_mesh = WorldFromCamera() * (*camera_from_head) * head_from_mesh_;
  if (!origin_mm_) origin_mm_ = world_from_mesh.t_mm;
  HeadSample s;
  s.tracked = true;
  s.rotation = Eigen::Quaterniond(world_from_mesh.R).normalized();
  s.translation_mm = world_from_mesh.t_mm - *origin_mm_;
  s.yaw_pitch_roll_rad = YawPitchRollRad(s.rotation.toRotationMatrix());
  last_ = s;
  return s;
}

UnityPose ToUnity(const HeadSample& head) {
  // Mirroring X (x -> -x) maps a right-handed frame onto Unity's left-handed one; a rotation's
  // quaternion (x, y, z, w) becomes (x, -y, -z, w).
  UnityPose u;
  u.position_m = (0.001 * Eigen::Vector3d(-head.translation_mm.x(), head.translation_mm.y(), head.translation_mm.z()))
                     .cast<float>();
  const Eigen::Quaterniond q = head.rotation.normalized();
  u.rotation_xyzw = Eigen::Vector4f(static_cast<float>(q.x()), static_cast<float>(-q.y()), static_cast<float>(-q.z()),
                                    static_cast<float>(q.w()));
  return u;
}

}  // namespace facecap::perform
