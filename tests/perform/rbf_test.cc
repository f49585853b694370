#include "facecap/perform/rbf.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>

#include "facecap/core/error.h"

namespace facecap::perform {
namespace {

std::vector<Eigen::Vector3d> RandomPoints(int n, unsigned seed, double extent_mm = 80.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-extent_mm, extent_mm);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(u(rng), u(rng), 0.5 * u(rng));
  return p;
}

// A smooth non-rigid warp to fit: a rotation, scale, translation and a bump.
Eigen::Vector3d Warp(const Eigen::Vector3d& x) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
  Eigen::Vector3d y = 1.1 * (R * x) + Eigen::Vector3d(5, -3, 12);
  y.z() += 6.0 * std::exp(-x.squaredNorm() / (2 * 40.0 * 40.0));
  return y;
}

const RbfKernel kAll[] = {RbfKernel::kBiharmonic, RbfKernel::kTriharmonic, RbfKernel::kThinPlate, RbfKernel::kGaussian,
                          RbfKernel::kMultiquadric};

TEST(Rbf, ExactAtCentresForEveryKernel) {
  const auto src = RandomPoints(30, 1);
  std::vector<Eigen::Vector3d> dst;
  for (const auto& x : src) dst.push_back(Warp(x));
  for (RbfKernel k : kAll) {
    RbfOptions opt;
    opt.kernel = k;
    RbfFitSummary s;
    const Rbf3d rbf = FitRbf(src, dst, opt, &s);
    EXPECT_TRUE(s.converged) << RbfKernelName(k) << ": " << s.message;
    EXPECT_LT(s.final_cost, 1e-6) << RbfKernelName(k);
    for (size_t i = 0; i < src.size(); ++i)
      EXPECT_LT((rbf.Map(src[i]) - dst[i]).norm(), 1e-6) << RbfKernelName(k) << " centre " << i;
  }
}

TEST(Rbf, ReproducesIdentityAndAffineMapsEverywhere) {
  const auto src = RandomPoints(20, 2);
  const auto probes = RandomPoints(50, 3);
  Eigen::Matrix3d A;
  A << 1.2, 0.1, 0.0, -0.2, 0.9, 0.3, 0.05, 0.0, 1.1;
  const Eigen::Vector3d t(3, 4, -5);
  for (RbfKernel k : kAll) {
    RbfOptions opt;
    opt.kernel = k;
    const Rbf3d id = FitRbf(src, src, opt);
    std::vector<Eigen::Vector3d> dst;
    for (const auto& x : src) dst.push_back(A * x + t);
    const Rbf3d aff = FitRbf(src, dst, opt);
    for (const auto& p : probes) {
      EXPECT_LT((id.Map(p) - p).norm(), 1e-6) << RbfKernelName(k);
      EXPECT_LT((aff.Map(p) - (A * p + t)).norm(), 1e-6) << RbfKernelName(k);
      EXPECT_LT((aff.Jacobian(p) - A).norm(), 1e-6) << RbfKernelName(k);
    }
  }
}

TEST(Rbf, InterpolatesASmoothWarpBetweenCentres) {
  const auto src = RandomPoints(120, 4);
  std::vector<Eigen::Vector3d> dst;
  for (const auto& x : src) dst.push_back(Warp(x));
  const auto probes = RandomPoints(40, 5, 50.0);  // inside the hull of the centres
  for (RbfKernel k : kAll) {
    RbfOptions opt;
    opt.kernel = k;
    const Rbf3d rbf = FitRbf(src, dst, opt);
    double max_err = 0;
    for (const auto& p : probes) max_err = std::max(max_err, (rbf.Map(p) - Warp(p)).norm());
    std::printf("%s max error %.3f mm\n", RbfKernelName(k), max_err);
    EXPECT_LT(max_err, 1.0) << RbfKernelName(k);  // mm, a 6 mm bump sampled every ~25 mm
  }
}

TEST(Rbf, JacobianMatchesFiniteDifferences) {
  const auto src = RandomPoints(25, 6);
  std::vector<Eigen::Vector3d> dst;
  for (const auto& x : src) dst.push_back(Warp(x));
  for (RbfKernel k : kAll) {
    RbfOptions opt;
    opt.kernel = k;
    const Rbf3d rbf = FitRbf(src, dst, opt);
    const Eigen::Vector3d x(7.3, -4.1, 2.2);
    Eigen::Matrix3d fd;
    const double h = 1e-4;
    for (int c = 0; c < 3; ++c) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d(c) = h;
      fd.col(c) = (rbf.Map(x + d) - rbf.Map(x - d)) / (2 * h);
    }
    EXPECT_LT((rbf.Jacobian(x) - fd).norm(), 1e-5) << RbfKernelName(k);
  }
}

TEST(Rbf, SmoothingTradesExactnessForSmoothness) {
  auto src = RandomPoints(40, 7);
  std::mt19937 rng(8);
  std::normal_distribution<double> noise(0, 1.0);
  std::vector<Eigen::Vector3d> dst;
  for (const auto& x : src) dst.push_back(Warp(x) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  RbfOptions smooth;
  smooth.smoothing = 0.05;
  RbfFitSummary exact_s, smooth_s;
  FitRbf(src, dst, {}, &exact_s);
  FitRbf(src, dst, smooth, &smooth_s);
  EXPECT_LT(exact_s.final_cost, 1e-6);
  EXPECT_GT(smooth_s.rms_residual_mm, 0.1);  // no longer passes through the noisy targets
  EXPECT_TRUE(smooth_s.converged);
}

TEST(Rbf, RejectsDegenerateInput) {
  auto src = RandomPoints(10, 9);
  auto expect_error = [](const std::vector<Eigen::Vector3d>& s, const std::vector<Eigen::Vector3d>& d,
                         const std::string& needle) {
    try {
      FitRbf(s, d);
      FAIL() << "expected an error containing '" << needle << "'";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  // Fewer than 4.
  std::vector<Eigen::Vector3d> three(src.begin(), src.begin() + 3);
  expect_error(three, three, "at least 4");
  // Coincident.
  auto dup = src;
  dup[7] = dup[2];
  expect_error(dup, dup, "source points 2 and 7 coincide");
  // Coplanar (z = 0.2 x + 1).
  auto planar = src;
  for (auto& p : planar) p.z() = 0.2 * p.x() + 1.0;
  expect_error(planar, planar, "coplanar");
  // Collinear.
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 6; ++i) line.emplace_back(i, 2 * i, 3 * i);
  expect_error(line, line, "collinear");
  // Bad input: size mismatch, NaN, bad options.
  std::vector<Eigen::Vector3d> fewer(src.begin(), src.end() - 1);
  expect_error(src, fewer, "must pair up");
  auto nan = src;
  nan[4].y() = std::nan("");
  expect_error(nan, src, "source point 4 is NaN");
  RbfOptions bad;
  bad.smoothing = -1;
  EXPECT_THROW(FitRbf(src, src, bad), Error);
}

TEST(Rbf, JsonRoundTripGivesTheSameMap) {
  const auto src = RandomPoints(15, 10);
  std::vector<Eigen::Vector3d> dst;
  for (const auto& x : src) dst.push_back(Warp(x));
  RbfOptions opt;
  opt.kernel = RbfKernel::kGaussian;
  const Rbf3d rbf = FitRbf(src, dst, opt);
  EXPECT_GT(rbf.shape_mm(), 0);  // automatic width resolved
  const Rbf3d back = Rbf3d::FromJson(nlohmann::json::parse(rbf.ToJson().dump()));
  for (const auto& p : RandomPoints(10, 11)) EXPECT_LT((back.Map(p) - rbf.Map(p)).norm(), 1e-9);
  EXPECT_EQ(back.options().kernel, RbfKernel::kGaussian);
}

TEST(Rbf, MalformedJsonNamesTheField) {
  const auto src = RandomPoints(8, 12);
  nlohmann::json j = FitRbf(src, src).ToJson();
  auto expect = [](const nlohmann::json& bad, const std::string& needle) {
    try {
      Rbf3d::FromJson(bad, "setup.rbf");
      FAIL() << "expected an error with " << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  auto a = j;
  a["kernel"] = "cubic";
  expect(a, "setup.rbf.kernel");
  auto b = j;
  b["weights"].erase(0);
  expect(b, "setup.rbf.weights");
  auto c = j;
  c["centres_mm"][3] = {1, "x", 2};
  expect(c, "setup.rbf.centres_mm[3]");
  auto d = j;
  d.erase("affine");
  expect(d, "setup.rbf.affine");
  EXPECT_THROW(Rbf3d().Map(Eigen::Vector3d::Zero()), Error);
}

}  // namespace
}  // namespace facecap::perform
