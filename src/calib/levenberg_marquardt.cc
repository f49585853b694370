#include "facecap/calib/levenberg_marquardt.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace facecap::calib {
namespace {

void Project(const LmOptions& o, Eigen::VectorXd* x) {
  if (o.lower.size() == x->size()) *x = x->cwiseMax(o.lower);
  if (o.upper.size() == x->size()) *x = x->cwiseMin(o.upper);
}

void NumericJacobian(const ResidualFunction& f, const Eigen::VectorXd& x, const LmOptions& o, int m,
                     Eigen::MatrixXd* J) {
  J->resize(m, x.size());
  Eigen::VectorXd xp = x, xm = x, rp, rm;
  for (int j = 0; j < x.size(); ++j) {
    const double scale = o.typical.size() == x.size() ? std::max(std::abs(o.typical[j]), 1e-300) : 1.0;
    const double h = o.difference_step * std::max(std::abs(x[j]), scale);
    xp[j] = x[j] + h;
    xm[j] = x[j] - h;
    f(xp, &rp);
    f(xm, &rm);
    J->col(j) = (rp - rm) / (2 * h);
    xp[j] = xm[j] = x[j];
  }
}

}  // namespace

bool LmOptions::IsValid(int n, std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(function_tolerance >= 0) || !(parameter_tolerance >= 0) || !(gradient_tolerance >= 0))
    return fail("tolerances must be >= 0");
  if (!(initial_lambda > 0)) return fail("initial_lambda must be > 0");
  if (!(difference_step > 0) || difference_step > 0.1) return fail("difference_step must be in (0, 0.1]");
  if (lower.size() != 0 && lower.size() != n) return fail("lower bounds size differs from x");
  if (upper.size() != 0 && upper.size() != n) return fail("upper bounds size differs from x");
  if (typical.size() != 0 && typical.size() != n) return fail("typical size differs from x");
  if (lower.size() == n && upper.size() == n && (lower.array() > upper.array()).any())
    return fail("a lower bound exceeds its upper bound");
  return true;
}

Summary SolveLeastSquares(const ResidualFunction& residuals, Eigen::VectorXd* x, const LmOptions& o,
                          const JacobianFunction& jacobian, const IterationCallback& callback) {
  Summary s;
  const int n = static_cast<int>(x->size());
  std::string why;
  if (!o.IsValid(n, &why)) {
    s.message = "invalid LM options: " + why;
    return s;
  }
  if (n == 0) {
    s.message = "no parameters";
    return s;
  }
  Project(o, x);
  Eigen::VectorXd r;
  residuals(*x, &r);
  const int m = static_cast<int>(r.size());
  if (m < n) {
    s.message = "fewer residuals (" + std::to_string(m) + ") than parameters (" + std::to_string(n) + ")";
    return s;
  }
  double cost = 0.5 * r.squaredNorm();
  s.initial_cost = s.final_cost = cost;
  if (!std::isfinite(cost)) {
    s.message = "the residuals are not finite at the starting point";
    return s;
  }
  double lambda = o.initial_lambda;
  Eigen::MatrixXd J;
  for (int it = 0; it < o.max_iterations; ++it) {
    s.iterations = it + 1;
    if (jacobian)
      jacobian(*x, &J);
    else
      NumericJacobian(residuals, *x, o, m, &J);
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r;
    Eigen::VectorXd g_free = g;  // the projected gradient: zero where a bound blocks descent
    for (int j = 0; j < n; ++j) {
      if (o.lower.size() == n && (*x)[j] <= o.lower[j] && g[j] > 0) g_free[j] = 0;
      if (o.upper.size() == n && (*x)[j] >= o.upper[j] && g[j] < 0) g_free[j] = 0;
    }
    if (g_free.lpNorm<Eigen::Infinity>() <= o.gradient_tolerance) {
      s.converged = true;
      s.message = "gradient tolerance reached";
      break;
    }
    Eigen::VectorXd diag = JtJ.diagonal().cwiseMax(1e-12 * std::max(1.0, JtJ.diagonal().maxCoeff()));
    // Active set: a parameter on a bound whose descent direction points outwards stays there.
    std::vector<bool> active(n, false);
    for (int j = 0; j < n; ++j) {
      if (o.lower.size() == n && (*x)[j] <= o.lower[j] && g[j] > 0) active[j] = true;
      if (o.upper.size() == n && (*x)[j] >= o.upper[j] && g[j] < 0) active[j] = true;
    }
    bool accepted = false;
    while (lambda < 1e16) {
      Eigen::MatrixXd A = JtJ;
      A.diagonal() += lambda * diag;
      Eigen::VectorXd rhs = -g;
      for (int j = 0; j < n; ++j)
        if (active[j]) {
          A.row(j).setZero();
          A.col(j).setZero();
          A(j, j) = 1;
          rhs[j] = 0;
        }
      const Eigen::VectorXd dx = A.ldlt().solve(rhs);
      Eigen::VectorXd x_new = *x + dx;
      Project(o, &x_new);
      Eigen::VectorXd r_new;
      residuals(x_new, &r_new);
      const double cost_new = 0.5 * r_new.squaredNorm();
      if (std::isfinite(cost_new) && cost_new < cost) {
        const double step = (x_new - *x).norm();
        const double decrease = (cost - cost_new) / std::max(cost, 1e-300);
        *x = x_new;
        r = r_new;
        cost = cost_new;
        lambda = std::max(lambda / 10, 1e-15);
        accepted = true;
        if (decrease < o.function_tolerance) {
          s.converged = true;
          s.message = "function tolerance reached";
        } else if (step <= o.parameter_tolerance * (x->norm() + o.parameter_tolerance)) {
          s.converged = true;
          s.message = "parameter tolerance reached";
        }
        break;
      }
      lambda *= 10;
    }
    s.final_cost = cost;
    if (!accepted) {
      // No step decreases the cost: a minimum to the precision of the model evaluation.
      s.converged = true;
      s.message = "no further decrease possible (at a minimum)";
      break;
    }
    if (callback && !callback(s.iterations, cost)) {
      s.message = "cancelled";
      s.converged = false;
      break;
    }
    if (s.converged) break;
  }
  s.final_cost = cost;
  if (!s.converged && s.message.empty())
    s.message = "maximum iterations (" + std::to_string(o.max_iterations) + ") reached";
  return s;
}

}  // namespace facecap::calib
