#include "facecap/calib/tsai.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <filesystem>
#include <fstream>

#include "calib/tsai_test_util.h"
#include "facecap/calib/rotation_util.h"
#include "facecap/core/error.h"

namespace facecap::calib {
namespace {

using testing::FireISensor;
using testing::GridPoints;
using testing::TruthCamera;

// Parameters the tests compare: f, kappa1, Cx, Cy, sx, T (3), rotation vector about the truth (3).
constexpr int kNumParams = 11;

TsaiCamera Perturbed(const TsaiCamera& truth, const Eigen::VectorXd& p) {
  TsaiCamera c = truth;
  c.f_mm = p[0], c.kappa1_per_mm2 = p[1], c.cx_px = p[2], c.cy_px = p[3], c.sx = p[4];
  c.camera_from_world.t_mm = p.segment<3>(5);
  c.camera_from_world.R = ExpSo3(p.segment<3>(8)) * truth.camera_from_world.R;
  return c;
}

Eigen::VectorXd Params(const TsaiCamera& c, const TsaiCamera& truth) {
  Eigen::VectorXd p(kNumParams);
  p << c.f_mm, c.kappa1_per_mm2, c.cx_px, c.cy_px, c.sx, c.camera_from_world.t_mm,
      LogSo3(c.camera_from_world.R * truth.camera_from_world.R.transpose());
  return p;
}

// Cramer-Rao standard deviations of the free parameters for isotropic pixel noise sigma:
// sqrt(diag(sigma^2 (J^T J)^-1)) at the truth; fixed parameters get 0.
Eigen::VectorXd CramerRaoSigma(const TsaiCamera& truth, const std::vector<TsaiPoint>& pts, double sigma, bool free_sx) {
  std::vector<int> free = {0, 1, 2, 3, 5, 6, 7, 8, 9, 10};
  if (free_sx) free.push_back(4);
  const Eigen::VectorXd p0 = Params(truth, truth);
  Eigen::MatrixXd J(2 * pts.size(), free.size());
  for (size_t k = 0; k < free.size(); ++k) {
    const int j = free[k];
    const double h = 1e-6 * std::max(1e-3, std::abs(p0[j]));
    Eigen::VectorXd a = p0, b = p0;
    a[j] += h, b[j] -= h;
    const TsaiCamera ca = Perturbed(truth, a), cb = Perturbed(truth, b);
    for (size_t i = 0; i < pts.size(); ++i)
      J.block<2, 1>(2 * i, k) = (*ca.Project(pts[i].world_mm) - *cb.Project(pts[i].world_mm)) / (2 * h);
  }
  const Eigen::MatrixXd cov = sigma * sigma * (J.transpose() * J).inverse();
  Eigen::VectorXd out = Eigen::VectorXd::Zero(kNumParams);
  for (size_t k = 0; k < free.size(); ++k) out[free[k]] = std::sqrt(cov(k, k));
  return out;
}

void ExpectWithin(const Eigen::VectorXd& est, const Eigen::VectorXd& truth, const Eigen::VectorXd& tol) {
  const char* names[kNumParams] = {"f", "kappa1", "Cx", "Cy", "sx", "Tx", "Ty", "Tz", "wx", "wy", "wz"};
  for (int j = 0; j < kNumParams; ++j)
    EXPECT_LE(std::abs(est[j] - truth[j]), tol[j]) << names[j] << ": est " << est[j] << " truth " << truth[j];
}

TEST(Tsai, CoplanarNoiseFreeIsExact) {
  const TsaiCamera truth = TruthCamera(1.0);
  std::mt19937 rng(1);
  const auto pts = GridPoints(truth, 10, 8, 20, 0, 0, &rng);
  ASSERT_EQ(pts.size(), 80u);
  const TsaiResult r = CalibrateTsai(pts, FireISensor());
  EXPECT_TRUE(r.coplanar);
  EXPECT_TRUE(r.summary.converged) << r.summary.message;
  EXPECT_LT(r.summary.rms_px, 1e-6);
  Eigen::VectorXd tol(kNumParams);
  tol << 1e-6, 1e-7, 1e-4, 1e-4, 0, 1e-4, 1e-4, 1e-3, 1e-7, 1e-7, 1e-7;
  ExpectWithin(Params(r.camera, truth), Params(truth, truth), tol);
}

TEST(Tsai, CoplanarWithNoiseWithinCramerRaoBounds) {
  const TsaiCamera truth = TruthCamera(1.0);
  const double sigma = 0.2;
  std::mt19937 rng(7);
  const auto pts = GridPoints(truth, 10, 8, 20, 0, sigma, &rng);
  const TsaiResult r = CalibrateTsai(pts, FireISensor());
  EXPECT_TRUE(r.summary.converged) << r.summary.message;
  // The residual RMS of a good fit is sigma * sqrt((2n - p) / n) (2D RMS).
  EXPECT_NEAR(r.summary.rms_px, sigma * std::sqrt(2.0 * (160 - 10) / 160), 0.25 * sigma);
  const Eigen::VectorXd crb = CramerRaoSigma(truth, pts, sigma, false);
  ExpectWithin(Params(r.camera, truth), Params(truth, truth), 5 * crb);
  // One plane with a free image centre fixes f only to a few percent (Tsai 1987, sec. IV-B; this
  // is why the stereo path shares intrinsics over many views).
  EXPECT_GT(crb[0] / truth.f_mm, 0.005);
}

TEST(Tsai, NonCoplanarRecoversSxAndAll) {
  const TsaiCamera truth = TruthCamera(1.015);
  std::mt19937 rng(3);
  auto pts = GridPoints(truth, 9, 7, 22, 0, 0, &rng);
  const auto back = GridPoints(truth, 9, 7, 22, 120, 0, &rng);  // a second plane 120 mm behind
  pts.insert(pts.end(), back.begin(), back.end());
  TsaiResult r = CalibrateTsai(pts, FireISensor());
  EXPECT_FALSE(r.coplanar);
  EXPECT_TRUE(r.summary.converged) << r.summary.message;
  EXPECT_LT(r.summary.rms_px, 1e-6);
  Eigen::VectorXd tol(kNumParams);
  tol << 1e-6, 1e-7, 1e-4, 1e-4, 1e-7, 1e-4, 1e-4, 1e-3, 1e-7, 1e-7, 1e-7;
  ExpectWithin(Params(r.camera, truth), Params(truth, truth), tol);

  const double sigma = 0.2;
  std::mt19937 rng2(11);
  auto noisy = GridPoints(truth, 9, 7, 22, 0, sigma, &rng2);
  const auto noisy_back = GridPoints(truth, 9, 7, 22, 120, sigma, &rng2);
  noisy.insert(noisy.end(), noisy_back.begin(), noisy_back.end());
  r = CalibrateTsai(noisy, FireISensor());
  EXPECT_TRUE(r.summary.converged) << r.summary.message;
  ExpectWithin(Params(r.camera, truth), Params(truth, truth), 5 * CramerRaoSigma(truth, noisy, sigma, true));
}

TEST(Tsai, StagesImproveOnTheClosedForm) {
  const TsaiCamera truth = TruthCamera(1.0);
  std::mt19937 rng(5);
  const auto pts = GridPoints(truth, 10, 8, 20, 0, 0.1, &rng);
  TsaiOptions no_centre;
  no_centre.optimise_centre = false;
  const TsaiResult fixed = CalibrateTsai(pts, FireISensor(), no_centre);
  const TsaiResult full = CalibrateTsai(pts, FireISensor());
  // With Cx, Cy held at the (wrong by 4.5 px) frame centre the fit is worse than the full one.
  EXPECT_GT(fixed.summary.rms_px, full.summary.rms_px);
  EXPECT_EQ(fixed.camera.cx_px, 320.0);
  EXPECT_LT(std::abs(full.camera.cx_px - truth.cx_px), std::abs(320.0 - truth.cx_px));
}

TEST(Tsai, TooFewPointsRejected) {
  const TsaiCamera truth = TruthCamera(1.0);
  std::mt19937 rng(1);
  auto pts = GridPoints(truth, 2, 2, 20, 0, 0, &rng);
  try {
    CalibrateTsai(pts, FireISensor());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("at least 5"), std::string::npos) << e.what();
  }
  pts = GridPoints(truth, 3, 2, 20, 0, 0, &rng);
  TsaiOptions o;
  o.variant = TsaiVariant::kNonCoplanar;
  EXPECT_THROW(CalibrateTsai(pts, FireISensor(), o), Error);
}

TEST(Tsai, CollinearPointsRejected) {
  const TsaiCamera truth = TruthCamera(1.0);
  std::mt19937 rng(1);
  const auto pts = GridPoints(truth, 12, 1, 15, 0, 0, &rng);
  try {
    CalibrateTsai(pts, FireISensor());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos) << e.what();
  }
}

TEST(Tsai, ParallelTargetRejected) {
  TsaiCamera truth = TruthCamera(1.0);
  truth.camera_from_world.R = RotationFromEulerXyz(0.01, -0.02, 0.5);  // 1.3 deg tilt
  std::mt19937 rng(1);
  const auto pts = GridPoints(truth, 10, 8, 20, 0, 0.05, &rng);
  try {
    CalibrateTsai(pts, FireISensor());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("parallel"), std::string::npos) << e.what();
  }
}

TEST(Tsai, WrongVariantRejected) {
  const TsaiCamera truth = TruthCamera(1.0);
  std::mt19937 rng(1);
  auto pts = GridPoints(truth, 10, 8, 20, 0, 0, &rng);
  TsaiOptions o;
  o.variant = TsaiVariant::kNonCoplanar;
  try {
    CalibrateTsai(pts, FireISensor(), o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("coplanar"), std::string::npos) << e.what();
  }
  pts[3].world_mm.z() = 5;
  o.variant = TsaiVariant::kCoplanar;
  EXPECT_THROW(CalibrateTsai(pts, FireISensor(), o), Error);
  pts[3].image_px.x() = std::nan("");
  EXPECT_THROW(CalibrateTsai(pts, FireISensor()), Error);
}

TEST(Tsai, MultiViewSharesIntrinsics) {
  const double sigma = 0.1;
  std::mt19937 rng(9);
  std::vector<std::vector<TsaiPoint>> views;
  TsaiCamera truth = TruthCamera(1.0);
  // Six views whose grids reach into different parts of the image (corners fix kappa1).
  const double poses[6][5] = {{0.6, -0.25, 0.15, 0, 0},  {-0.5, 0.3, -0.2, 0, 0},   {0.2, 0.6, 1.2, -60, -40},
                              {-0.3, -0.5, 2.0, 60, 40}, {0.4, 0.4, -0.5, 60, -40}, {-0.4, -0.3, 0.7, -60, 40}};
  for (const auto& a : poses) {
    TsaiCamera v = truth;
    v.camera_from_world.R = RotationFromEulerXyz(a[0], a[1], a[2]);
    v.camera_from_world.t_mm =
        -(v.camera_from_world.R * Eigen::Vector3d(130, 90, 0)) + Eigen::Vector3d(a[3], a[4], 600);
    views.push_back(GridPoints(v, 14, 10, 20, 0, sigma, &rng));
  }
  const TsaiMultiViewResult r = CalibrateTsaiMultiView(views, FireISensor());
  EXPECT_TRUE(r.summary.converged) << r.summary.message;
  int m = 0;
  for (const auto& v : views) m += 2 * static_cast<int>(v.size());
  // 2D RMS of the residual: sigma * sqrt(2 (m - p) / m) for m residuals and p = 4 + 36 parameters.
  EXPECT_NEAR(r.summary.rms_px, sigma * std::sqrt(2.0 * (m - 40) / m), 0.1 * sigma);
  EXPECT_NEAR(r.camera.f_mm, truth.f_mm, 0.005);
  EXPECT_NEAR(r.camera.cx_px, truth.cx_px, 1.0);
  EXPECT_NEAR(r.camera.cy_px, truth.cy_px, 1.0);
  EXPECT_NEAR(r.camera.kappa1_per_mm2, truth.kappa1_per_mm2, 2e-4);
  ASSERT_EQ(r.view_rms_px.size(), 6u);
  EXPECT_THROW(CalibrateTsaiMultiView({}, FireISensor()), Error);
}

TEST(TsaiPoints, RoundTripAndErrorsNameTheLine) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/tsai";
  std::filesystem::create_directories(dir);
  const TsaiCamera truth = TruthCamera(1.0);
  std::mt19937 rng(1);
  const auto pts = GridPoints(truth, 4, 3, 20, 0, 0, &rng);
  SaveTsaiPoints(dir + "/pts.txt", pts);
  const auto back = LoadTsaiPoints(dir + "/pts.txt");
  ASSERT_EQ(back.size(), pts.size());
  EXPECT_NEAR((back[5].image_px - pts[5].image_px).norm(), 0, 1e-6);
  std::ofstream(dir + "/bad.txt") << "# comment\n1 2 3 4 5\n\n1 2 3 4\n";
  try {
    LoadTsaiPoints(dir + "/bad.txt");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.txt:4"), std::string::npos) << e.what();
  }
  std::ofstream(dir + "/nan.txt") << "1 2 3 x 5\n";
  EXPECT_THROW(LoadTsaiPoints(dir + "/nan.txt"), Error);
  std::ofstream(dir + "/empty.txt") << "# nothing\n";
  EXPECT_THROW(LoadTsaiPoints(dir + "/empty.txt"), Error);
  EXPECT_THROW(LoadTsaiPoints(dir + "/missing.txt"), Error);
}

}  // namespace
}  // namespace facecap::calib
