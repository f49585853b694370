#include "facecap/calib/levenberg_marquardt.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace facecap::calib {
namespace {

void Rosenbrock(const Eigen::VectorXd& x, Eigen::VectorXd* r) {
  r->resize(2);
  (*r)[0] = 10 * (x[1] - x[0] * x[0]);
  (*r)[1] = 1 - x[0];
}

TEST(LevenbergMarquardt, FindsRosenbrockMinimum) {
  Eigen::VectorXd x(2);
  x << -1.2, 1.0;
  const Summary s = SolveLeastSquares(Rosenbrock, &x);
  EXPECT_TRUE(s.converged) << s.message;
  EXPECT_NEAR(x[0], 1.0, 1e-8);
  EXPECT_NEAR(x[1], 1.0, 1e-8);
  EXPECT_LT(s.final_cost, 1e-16);
  EXPECT_GT(s.initial_cost, 1.0);
}

TEST(LevenbergMarquardt, RespectsBoxBounds) {
  Eigen::VectorXd x(2);
  x << -1.2, 1.0;
  LmOptions o;
  o.lower = Eigen::Vector2d(-2, -2);
  o.upper = Eigen::Vector2d(0.5, 2);
  const Summary s = SolveLeastSquares(Rosenbrock, &x, o);
  EXPECT_TRUE(s.converged) << s.message;
  // Constrained optimum: x0 = 0.5 on the bound, x1 = x0^2.
  EXPECT_NEAR(x[0], 0.5, 1e-9);
  EXPECT_NEAR(x[1], 0.25, 1e-6);
}

TEST(LevenbergMarquardt, FitsNoisyExponentialWithAnalyticJacobian) {
  // y = a exp(-b t) + noise; LS estimate close to the truth within the noise.
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.01);
  const int m = 200;
  Eigen::VectorXd t(m), y(m);
  for (int i = 0; i < m; ++i) {
    t[i] = i * 0.02;
    y[i] = 2.5 * std::exp(-1.3 * t[i]) + noise(rng);
  }
  auto f = [&](const Eigen::VectorXd& p, Eigen::VectorXd* r) { *r = (p[0] * (-p[1] * t.array()).exp()).matrix() - y; };
  auto J = [&](const Eigen::VectorXd& p, Eigen::MatrixXd* jac) {
    jac->resize(m, 2);
    jac->col(0) = (-p[1] * t.array()).exp().matrix();
    jac->col(1) = (-p[0] * t.array() * (-p[1] * t.array()).exp()).matrix();
  };
  Eigen::VectorXd p(2);
  p << 1.0, 0.1;
  const Summary s = SolveLeastSquares(f, &p, {}, J);
  EXPECT_TRUE(s.converged) << s.message;
  EXPECT_NEAR(p[0], 2.5, 0.01);
  EXPECT_NEAR(p[1], 1.3, 0.01);
  // Final cost ~ 0.5 m sigma^2.
  EXPECT_NEAR(s.final_cost, 0.5 * m * 1e-4, 0.3 * 0.5 * m * 1e-4);
  // The numeric Jacobian gives the same answer.
  Eigen::VectorXd q(2);
  q << 1.0, 0.1;
  SolveLeastSquares(f, &q);
  EXPECT_NEAR((p - q).norm(), 0, 1e-7);
}

TEST(LevenbergMarquardt, CallbackCancels) {
  Eigen::VectorXd x(2);
  x << -1.2, 1.0;
  int calls = 0;
  const Summary s = SolveLeastSquares(Rosenbrock, &x, {}, {}, [&](int, double) { return ++calls < 3; });
  EXPECT_FALSE(s.converged);
  EXPECT_EQ(s.message, "cancelled");
  EXPECT_EQ(calls, 3);
}

TEST(LevenbergMarquardt, DegenerateAndInvalidInputsReported) {
  Eigen::VectorXd x(3);
  x.setZero();
  // Fewer residuals than parameters.
  Summary s = SolveLeastSquares(Rosenbrock, &x);
  EXPECT_FALSE(s.converged);
  EXPECT_NE(s.message.find("fewer residuals"), std::string::npos);
  Eigen::VectorXd y(2);
  y << 0, 0;
  LmOptions bad;
  bad.lower = Eigen::Vector3d(0, 0, 0);
  s = SolveLeastSquares(Rosenbrock, &y, bad);
  EXPECT_FALSE(s.converged);
  EXPECT_NE(s.message.find("lower bounds"), std::string::npos);
  // A non-finite start.
  auto nan_fn = [](const Eigen::VectorXd&, Eigen::VectorXd* r) { *r = Eigen::Vector2d(std::nan(""), 0); };
  s = SolveLeastSquares(nan_fn, &y);
  EXPECT_FALSE(s.converged);
  EXPECT_NE(s.message.find("not finite"), std::string::npos);
}

}  // namespace
}  // namespace facecap::calib
