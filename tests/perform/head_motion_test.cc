// Head motion (perform/head_motion.h): camera_from_head recovered from the markers' two frames,
// yaw/pitch/roll round trips and signs, HeadMotion's scene frame, VMC's Unity mirror.
#include "facecap/perform/head_motion.h"

#include <gtest/gtest.h>

#include <random>

namespace facecap::perform {
namespace {

Rigid3d RandomPose(std::mt19937& rng) {
  std::uniform_real_distribution<double> a(-0.4, 0.4), t(-50, 50);
  Rigid3d p;
  p.R = RotationFromYawPitchRoll(a(rng), a(rng), a(rng));
  p.t_mm = Eigen::Vector3d(t(rng), t(rng), 600 + t(rng));
  return p;
}

TEST(HeadMotion, CameraFromHeadIsRecoveredFromTheMarkers) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-60, 60);
  for (int seed = 0; seed < 5; ++seed) {
    const Rigid3d truth = RandomPose(rng);
    std::vector<std::optional<Eigen::Vector3d>> head, camera;
    for (int i = 0; i < 12; ++i) {
      const Eigen::Vector3d p(u(rng), u(rng), u(rng));
      head.push_back(p);
      camera.push_back(i == 3 ? std::nullopt : std::optional<Eigen::Vector3d>(truth * p));  // one missing
    }
    const auto fit = CameraFromHeadFromMarkers(head, camera);
    ASSERT_TRUE(fit);
    EXPECT_LT((fit->R - truth.R).norm(), 1e-9);
    EXPECT_LT((fit->t_mm - truth.t_mm).norm(), 1e-7);
  }
  // Two markers, or collinear ones, cannot fix a pose.
  EXPECT_FALSE(CameraFromHeadFromMarkers({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0)},
                                         {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0)}));
  EXPECT_FALSE(
      CameraFromHeadFromMarkers({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(2, 0, 0)},
                                {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(2, 0, 0)}));
}

TEST(HeadMotion, YawPitchRollRoundTripAndSigns) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> a(-1.2, 1.2);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d ypr(a(rng), a(rng), a(rng));
    EXPECT_LT((YawPitchRollRad(RotationFromYawPitchRoll(ypr[0], ypr[1], ypr[2])) - ypr).norm(), 1e-9);
  }
  // Yaw +: the face (+Z) turns toward the subject's left (+X); pitch +: it tilts down.
  EXPECT_GT((RotationFromYawPitchRoll(0.3, 0, 0) * Eigen::Vector3d::UnitZ()).x(), 0);
  EXPECT_LT((RotationFromYawPitchRoll(0, 0.3, 0) * Eigen::Vector3d::UnitZ()).y(), 0);
  // Gimbal lock still gives a rotation that reproduces R.
  const Eigen::Matrix3d locked = RotationFromYawPitchRoll(0.2, M_PI / 2, 0.0);
  const Eigen::Vector3d l = YawPitchRollRad(locked);
  EXPECT_LT((RotationFromYawPitchRoll(l[0], l[1], l[2]) - locked).norm(), 1e-6);
}

TEST(HeadMotion, AFrontalFaceIsIdentityInTheSceneAndMotionIsRelative) {
  // A face looking into the camera 600 mm away: camera_from_head turns head +Y (up) to camera -y
  // and head +Z (out of the face) to camera -z.
  Rigid3d frontal;
  frontal.R = Eigen::Vector3d(1, -1, -1).asDiagonal();
  frontal.t_mm = Eigen::Vector3d(10, 20, 600);
  HeadMotion motion;
  const HeadSample first = motion.Add(frontal);
  EXPECT_TRUE(first.tracked);
  EXPECT_LT(first.rotation.angularDistance(Eigen::Quaterniond::Identity()), 1e-9);
  EXPECT_LT(first.translation_mm.norm(), 1e-9);
  // The subject turns 0.2 rad to their left and moves 30 mm toward the camera.
  Rigid3d turned = frontal;
  turned.R = frontal.R * RotationFromYawPitchRoll(0.2, 0, 0);
  turned.t_mm.z() -= 30;
  const HeadSample s = motion.Add(turned);
  EXPECT_NEAR(s.yaw_pitch_roll_rad[0], 0.2, 1e-9);
  EXPECT_NEAR(s.yaw_pitch_roll_rad[1], 0.0, 1e-9);
  EXPECT_NEAR(s.translation_mm.z(), 30.0, 1e-9);  // toward the camera is +Z in the scene
  // A frame without a pose holds the last one, marked untracked.
  const HeadSample held = motion.Add(std::nullopt);
  EXPECT_FALSE(held.tracked);
  EXPECT_NEAR(held.yaw_pitch_roll_rad[0], 0.2, 1e-9);
  // Before any pose: identity.
  HeadMotion fresh;
  EXPECT_FALSE(fresh.Add(std::nullopt).tracked);
}

TEST(HeadMotion, UnityPoseMirrorsX) {
  HeadSample s;
  s.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  s.translation_mm = Eigen::Vector3d(10, 20, 30);
  const UnityPose u = ToUnity(s);
  EXPECT_NEAR(u.position_m.x(), -0.010f, 1e-7);
  EXPECT_NEAR(u.position_m.y(), 0.020f, 1e-7);
  EXPECT_NEAR(u.position_m.z(), 0.030f, 1e-7);
  // Mirror M = diag(-1, 1, 1): the Unity rotation is M R M.
  const Eigen::Matrix3d m = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  const Eigen::Quaterniond qu(u.rotation_xyzw[3], u.rotation_xyzw[0], u.rotation_xyzw[1], u.rotation_xyzw[2]);
  EXPECT_LT((qu.toRotationMatrix() - m * s.rotation.toRotationMatrix() * m).norm(), 1e-6);
}

}  // namespace
}  // namespace facecap::perform
