#include "facecap/calib/stereo_calibration.h"

#include <gtest/gtest.h>

#include <numeric>

#include "facecap/calib/rotation_util.h"
#include "facecap/calib/synthetic_views.h"
#include "facecap/capture/target_renderer.h"
#include "facecap/core/error.h"

namespace facecap::calib {
namespace {

struct Scene {
  std::vector<cv::Mat> left, right;
  std::vector<Rigid3d> poses;
};

Scene Render(const StereoRig& rig, const PlanarTarget& t, int n, uint64_t seed, const TargetPoseOptions& po = {}) {
  Scene s;
  s.poses = RandomTargetPoses(rig, t, n, seed, po);
  capture::TargetRenderOptions ro;
  ro.noise_sigma = 2.0;  // webcam-like sensor noise
  for (size_t i = 0; i < s.poses.size(); ++i) {
    ro.noise_seed = seed * 100 + 2 * i;
    s.left.push_back(capture::RenderTarget(t, rig.left, s.poses[i], ro));
    ro.noise_seed += 1;
    s.right.push_back(capture::RenderTarget(t, rig.right, rig.right_from_left * s.poses[i], ro));
  }
  return s;
}

void ExpectIntrinsicsNear(const CameraIntrinsics& est, const CameraIntrinsics& truth, double f_tol, double c_tol) {
  EXPECT_NEAR(est.fx_px, truth.fx_px, f_tol);
  EXPECT_NEAR(est.fy_px, truth.fy_px, f_tol);
  EXPECT_NEAR(est.cx_px, truth.cx_px, c_tol);
  EXPECT_NEAR(est.cy_px, truth.cy_px, c_tol);
  // Distortion compared where it matters: undistorted positions over the image.
  double worst = 0;
  for (double u = 70; u < 600; u += 100)
    for (double v = 40; v < 450; v += 100)
      worst = std::max(
          worst,
          (est.UndistortToNormalised({u, v}) * truth.fx_px - truth.UndistortToNormalised({u, v}) * truth.fx_px).norm());
  EXPECT_LT(worst, 0.5) << "distortion differs by up to " << worst << " px";
}

// The paper's metric check on views not used for calibration, at 40, 65 and 100 cm.
std::vector<double> HeldOutErrors(const StereoRig& truth, const StereoRig& est, const PlanarTarget& t) {
  std::vector<double> all;
  for (double d : {400.0, 650.0, 1000.0}) {
    TargetPoseOptions po;
    po.min_distance_mm = po.max_distance_mm = d;
    po.max_tilt_rad = 0.5;
    const Scene s = Render(truth, t, 2, static_cast<uint64_t>(d), po);
    std::vector<std::vector<Eigen::Vector2d>> l, r;
    for (size_t i = 0; i < s.left.size(); ++i) {
      const auto dl = DetectTarget(s.left[i], t), dr = DetectTarget(s.right[i], t);
      if (!dl.found || !dr.found) continue;
      l.push_back(dl.image_points_px), r.push_back(dr.image_points_px);
    }
    EXPECT_EQ(l.size(), 2u) << "at " << d << " mm";
    const auto e = TargetTriangulationErrors(est, t, l, r);
    all.insert(all.end(), e.begin(), e.end());
  }
  return all;
}

double Mean(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / v.size(); }
double Std(const std::vector<double>& v) {
  const double m = Mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / v.size());
}

class StereoCalibrationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    target_ = new PlanarTarget(ParseTargetSpec("circles30"));
    rig_ = new StereoRig(ReferenceStereoRig());
    scene_ = new Scene(Render(*rig_, *target_, 12, 42));
    // One extra pair with the target half out of the right image: must be rejected and listed.
    Rigid3d off = scene_->poses[0];
    off.t_mm.x() += 200;
    capture::TargetRenderOptions ro;
    scene_->left.push_back(capture::RenderTarget(*target_, rig_->left, off, ro));
    scene_->right.push_back(capture::RenderTarget(*target_, rig_->right, rig_->right_from_left * off, ro));
  }
  static void TearDownTestSuite() { delete target_, delete rig_, delete scene_; }
  static PlanarTarget* target_;
  static StereoRig* rig_;
  static Scene* scene_;
};
PlanarTarget* StereoCalibrationTest::target_ = nullptr;
StereoRig* StereoCalibrationTest::rig_ = nullptr;
Scene* StereoCalibrationTest::scene_ = nullptr;

void CheckResult(const StereoCalibrationResult& r, const StereoRig& truth, const PlanarTarget& t, const char* label) {
  const StereoRig& est = r.rig.rig;
  ExpectIntrinsicsNear(est.left, truth.left, 1.5, 1.5);
  ExpectIntrinsicsNear(est.right, truth.right, 1.5, 1.5);
  EXPECT_NEAR(est.BaselineMm(), truth.BaselineMm(), 0.3);
  EXPECT_LT((est.right_from_left.t_mm - truth.right_from_left.t_mm).norm(), 0.5);
  EXPECT_LT(RotationAngleBetween(est.right_from_left.R, truth.right_from_left.R), 1e-3);
  EXPECT_LT(r.rig.errors.stereo_rms_px, 0.1);
  EXPECT_LT(r.rig.errors.epipolar_rms_px, 0.05);
  EXPECT_EQ(r.rig.errors.views_used, 12);
  EXPECT_EQ(r.rig.errors.views_rejected, 1);
  ASSERT_EQ(r.views.size(), 13u);
  EXPECT_FALSE(r.views.back().used);
  EXPECT_NE(r.views.back().reason.find("not fully seen"), std::string::npos) << r.views.back().reason;
  for (size_t i = 0; i + 1 < r.views.size(); ++i) EXPECT_LT(r.views[i].left_rms_px, 0.15);
  // The paper: ~1 mm mean, 0.48 mm std at 40-100 cm. On the calibration views and held-out ones:
  EXPECT_LT(r.rig.errors.target_error_mean_mm, 0.3);
  EXPECT_LT(r.rig.errors.target_error_std_mm, 0.2);
  const auto held = HeldOutErrors(truth, est, t);
  std::printf(
      "[%s] fx %.2f/%.2f baseline %.3f (truth %.3f) stereo %.3f px epi %.3f px target %.3f +- %.3f mm, "
      "held-out 40-100 cm %.3f +- %.3f mm (max %.3f)\n",
      label, est.left.fx_px, est.right.fx_px, est.BaselineMm(), truth.BaselineMm(), r.rig.errors.stereo_rms_px,
      r.rig.errors.epipolar_rms_px, r.rig.errors.target_error_mean_mm, r.rig.errors.target_error_std_mm, Mean(held),
      Std(held), *std::max_element(held.begin(), held.end()));
  EXPECT_LT(Mean(held), 0.5);
  EXPECT_LT(Std(held), 0.48);
}

TEST_F(StereoCalibrationTest, ZhangRecoversTheRig) {
  std::vector<double> fractions;
  const auto r =
      CalibrateStereoImages(scene_->left, scene_->right, *target_, {}, {}, [&](double f, const std::string&) {
        fractions.push_back(f);
        return true;
      });
  CheckResult(r, *rig_, *target_, "zhang");
  EXPECT_EQ(r.rig.method, "zhang");
  ASSERT_GE(fractions.size(), 5u);
  EXPECT_TRUE(std::is_sorted(fractions.begin(), fractions.end()));
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);
}

TEST_F(StereoCalibrationTest, TsaiRecoversTheRig) {
  StereoCalibrationOptions o;
  o.method = CalibrationMethod::kTsai;
  const auto r = CalibrateStereoImages(scene_->left, scene_->right, *target_, o);
  CheckResult(r, *rig_, *target_, "tsai");
  EXPECT_EQ(r.rig.method, "tsai");
}

TEST_F(StereoCalibrationTest, BiasCorrectionHelpsCircleTargets) {
  StereoCalibrationOptions o;
  o.correct_circle_bias = false;
  const auto raw = CalibrateStereoImages(scene_->left, scene_->right, *target_, o);
  const auto corrected = CalibrateStereoImages(scene_->left, scene_->right, *target_);
  std::printf("stereo RMS without / with ellipse-bias correction: %.4f / %.4f px\n", raw.rig.errors.stereo_rms_px,
              corrected.rig.errors.stereo_rms_px);
  EXPECT_LT(corrected.rig.errors.stereo_rms_px, raw.rig.errors.stereo_rms_px);
}

TEST_F(StereoCalibrationTest, CancelAndTooFewViews) {
  EXPECT_THROW(CalibrateStereoImages(scene_->left, scene_->right, *target_, {}, {},
                                     [](double f, const std::string&) { return f < 0.5; }),
               Error);
  std::vector<cv::Mat> two_l(scene_->left.begin(), scene_->left.begin() + 2);
  std::vector<cv::Mat> two_r(scene_->right.begin(), scene_->right.begin() + 2);
  try {
    CalibrateStereoImages(two_l, two_r, *target_);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("at least 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(CalibrateStereoImages(two_l, {scene_->right[0]}, *target_), Error);
  std::vector<cv::Mat> small = {cv::Mat(100, 100, CV_8UC1), two_l[1]};
  EXPECT_THROW(CalibrateStereoImages(small, two_r, *target_), Error);
}

TEST(StereoCalibration, ChessboardZhang) {
  const PlanarTarget t = ParseTargetSpec("chessboard:9x6:22");
  const StereoRig rig = ReferenceStereoRig();
  const Scene s = Render(rig, t, 10, 7);
  const auto r = CalibrateStereoImages(s.left, s.right, t);
  EXPECT_NEAR(r.rig.rig.left.fx_px, rig.left.fx_px, 2.0);
  EXPECT_NEAR(r.rig.rig.BaselineMm(), rig.BaselineMm(), 0.5);
  EXPECT_LT(r.rig.errors.target_error_mean_mm, 0.3);
  std::printf("[chessboard] fx %.2f baseline %.3f stereo %.3f px target %.3f +- %.3f mm\n", r.rig.rig.left.fx_px,
              r.rig.rig.BaselineMm(), r.rig.errors.stereo_rms_px, r.rig.errors.target_error_mean_mm,
              r.rig.errors.target_error_std_mm);
}

TEST(StereoCalibration, MetricHelpers) {
  const StereoRig rig = ReferenceStereoRig();
  const PlanarTarget t = ParseTargetSpec("circles30");
  const auto poses = RandomTargetPoses(rig, t, 2, 3);
  std::vector<std::vector<Eigen::Vector2d>> l(2), r(2);
  for (int v = 0; v < 2; ++v)
    for (const auto& p : t.points_mm) {
      l[v].push_back(*rig.left.Project(poses[v] * p));
      r[v].push_back(*rig.right.Project(rig.right_from_left * poses[v] * p));
    }
  // Exact projections: zero epipolar and triangulation error.
  EXPECT_LT(EpipolarRmsPx(rig, l, r), 1e-6);
  for (double e : TargetTriangulationErrors(rig, t, l, r)) EXPECT_LT(e, 1e-6);
  // A 1 px horizontal shift on the right changes depth, not the epipolar error...
  auto shifted = r;
  for (auto& p : shifted[0]) p.x() += 1.0;
  EXPECT_GT(Mean(TargetTriangulationErrors(rig, t, l, shifted)), 0.01);
  // ...a vertical one shows up as epipolar error (the rig's epipolar lines are nearly horizontal).
  shifted = r;
  for (auto& p : shifted[0]) p.y() += 1.0;
  EXPECT_GT(EpipolarRmsPx(rig, l, shifted), 0.3);
  EXPECT_THROW(TargetTriangulationErrors(rig, t, l, {r[0]}), Error);
  l[1].pop_back();
  EXPECT_THROW(TargetTriangulationErrors(rig, t, l, r), Error);
  // Ellipse centroid of a fronto-parallel circle at the principal point is its projected centre.
  Rigid3d front;
  front.t_mm = Eigen::Vector3d(0, 0, 500);
  CameraIntrinsics pinhole = rig.left;
  pinhole.dist = {0, 0, 0, 0, 0};
  EXPECT_LT((ImagedCircleCentroid(pinhole, front, Eigen::Vector3d::Zero(), 10) -
             Eigen::Vector2d(pinhole.cx_px, pinhole.cy_px))
                .norm(),
            1e-9);
  EXPECT_THROW(ParseCalibrationMethod("dlt"), Error);
}

}  // namespace
}  // namespace facecap::calib
