// A small dense Levenberg-Marquardt least-squares solver with box bounds (Marquardt 1963, with
// diagonal scaling of J^T J), used by Tsai's method and the stereo refinements. Minimises
// 0.5 * |r(x)|^2; the Jacobian is user-supplied or by central differences.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>

#include "facecap/calib/summary.h"

namespace facecap::calib {

struct LmOptions {
  int max_iterations = 200;
  double function_tolerance = 1e-12;   // stop when the relative cost decrease is below this
  double parameter_tolerance = 1e-12;  // ... or the step is below this relative to |x|
  double gradient_tolerance = 1e-14;   // ... or max |J^T r| is below this
  double initial_lambda = 1e-3;
  Eigen::VectorXd lower, upper;   // box bounds (empty = none); same size as x when set
  Eigen::VectorXd typical;        // typical |x_j| for the difference step (empty = 1)
  double difference_step = 1e-6;  // relative central-difference step
  // False with a reason when sizes or values are inconsistent for a problem of n parameters.
  bool IsValid(int n, std::string* error) const;
};

// r(x): fills residuals (resized by the callee to a fixed m for all x).
using ResidualFunction = std::function<void(const Eigen::VectorXd& x, Eigen::VectorXd* residuals)>;
// J(x): m x n Jacobian of r; leave empty for central differences.
using JacobianFunction = std::function<void(const Eigen::VectorXd& x, Eigen::MatrixXd* jacobian)>;
// Called after each accepted step with (iteration, cost); return false to stop (cancel).
using IterationCallback = std::function<bool(int iteration, double cost)>;

// Minimises from *x (projected into the bounds first); *x holds the best point found. Invalid
// options give converged = false with the reason in message (nothing thrown).
Summary SolveLeastSquares(const ResidualFunction& residuals, Eigen::VectorXd* x, const LmOptions& options = {},
                          const JacobianFunction& jacobian = {}, const IterationCallback& callback = {});

}  // namespace facecap::calib
