// The head's rigid motion over a take, in the frames every export and stream uses.
//
// Scene frame ("world", glTF's convention): the left camera's frame turned 180 deg about its X axis,
// so +Y is up, the camera sits at the origin looking down -Z (a glTF camera's pose), and a face
// looking into the camera has its mesh axes aligned with the world's (+X the subject's left, +Y up,
// +Z out of the face). world_from_mesh = world_from_camera * camera_from_head * head_from_mesh,
// with head_from_mesh the rigid fit (Kabsch) of the markers' neutral head-frame positions to their
// rest vertices. Exports shift the translation by a constant so the face's first tracked frame
// starts at the scene origin; rotations are kept absolute (facing the camera = identity).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "facecap/core/camera.h"
#include "facecap/perform/correspondences.h"

namespace facecap::perform {

// OpenCV camera frame (x right, y down, z forward) -> the scene frame above.
Rigid3d WorldFromCamera();

// camera_from_head from markers seen in both frames (the tracker's camera-frame and head-frame
// positions of the same markers; the same rigid transform maps every one). nullopt when fewer than
// 3 non-collinear markers have both.
std::optional<Rigid3d> CameraFromHeadFromMarkers(const std::vector<std::optional<Eigen::Vector3d>>& in_head_mm,
                                                 const std::vector<std::optional<Eigen::Vector3d>>& in_camera_mm);

// mesh_from_head from the neutral markers and their vertices (rigid, Kabsch). Identity when fewer
// than 3 non-collinear pairs exist.
Rigid3d MeshFromHead(const std::vector<Eigen::Vector3d>& neutral_in_head_mm, const Correspondences& correspondences,
                     const std::vector<Eigen::Vector3f>& rest_positions_mm);

// Yaw (about +Y, positive turns the face toward the subject's left), pitch (about +X, positive
// tilts the face down) and roll (about +Z, positive tilts the head toward the subject's right),
// rad, with R = Ry(yaw) * Rx(pitch) * Rz(roll).
Eigen::Vector3d YawPitchRollRad(const Eigen::Matrix3d& world_from_mesh_R);
Eigen::Matrix3d RotationFromYawPitchRoll(double yaw_rad, double pitch_rad, double roll_rad);

// One frame of head motion in the scene frame.
struct HeadSample {
  bool tracked = false;  // a pose was measured this frame (else held / identity)
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  // world_from_mesh rotation
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();      // mesh origin, minus its first frame's
  Eigen::Vector3d yaw_pitch_roll_rad = Eigen::Vector3d::Zero();
};

// Turns per-frame camera_from_head into HeadSamples (a frame without a pose holds the last one).
class HeadMotion {
 public:
  explicit HeadMotion(const Rigid3d& mesh_from_head = {});
  HeadSample Add(const std::optional<Rigid3d>& camera_from_head);
  void Reset();

 private:
  Rigid3d head_from_mesh_;
  std::optional<Eigen::Vector3d> origin_mm_;  // the first tracked frame's mesh origin in the world
  HeadSample last_;
};

// The head as VMC's /VMC/Ext/Bone/Pos "Head" wants it: Unity's left-handed frame (+X right of an
// avatar facing +Z, +Y up), metres, quaternion x y z w. Our scene frame mirrored in X.
struct UnityPose {
  Eigen::Vector3f position_m = Eigen::Vector3f::Zero();
  Eigen::Vector4f rotation_xyzw = Eigen::Vector4f(0, 0, 0, 1);
};
UnityPose ToUnity(const HeadSample& head);

}  // namespace facecap::perform
