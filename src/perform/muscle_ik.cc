#include "facecap/perform/muscle_ik.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "facecap/core/error.h"
#include "facecap/core/json_file.h"

namespace facecap::perform {

const char* IkSolverName(IkSolverKind kind) { return kind == IkSolverKind::kJacobianTranspose ? "jt" : "dls"; }

std::optional<IkSolverKind> ParseIkSolver(const std::string& name) {
  if (name == "jt") return IkSolverKind::kJacobianTranspose;
  if (name == "dls") return IkSolverKind::kDampedLeastSquares;
  return std::nullopt;
}

bool IkOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* why) {
    if (error) *error = why;
    return false;
  };
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (jt_max_iterations < 1) return fail("jt_max_iterations must be >= 1");
  if (!(tolerance_mm >= 0)) return fail("tolerance_mm must be >= 0");
  if (!(target_rms_mm >= 0)) return fail("target_rms_mm must be >= 0");
  if (!(jt_beta > 0) || !(jt_beta <= 2)) return fail("jt_beta must be in (0, 2]");
  if (!(initial_damping > 0)) return fail("initial_damping must be > 0");
  if (!(temporal_weight >= 0)) return fail("temporal_weight must be >= 0");
  if (!(effort_weight >= 0) || !std::isfinite(effort_weight)) return fail("effort_weight must be >= 0");
  if (!(effort_weight_underdetermined >= 0) || !std::isfinite(effort_weight_underdetermined))
    return fail("effort_weight_underdetermined must be >= 0");
  if (!(smoothness_weight_underdetermined >= 0) || !std::isfinite(smoothness_weight_underdetermined))
    return fail("smoothness_weight_underdetermined must be >= 0");
  if (!(finite_difference_step > 0) || !(finite_difference_step < 0.1))
    return fail("finite_difference_step must be in (0, 0.1)");
  if (!(head_rotation_prior >= 0) || !(head_shift_prior >= 0)) return fail("the head-frame priors must be >= 0");
  if (!(refine_head_frame_above_mm >= 0)) return fail("refine_head_frame_above_mm must be >= 0");
  if (!(max_head_rotation_rad >= 0) || !(max_head_rotation_rad <= 1) || !(max_head_shift_mm >= 0) ||
      !std::isfinite(max_head_shift_mm))
    return fail("max_head_rotation_rad must be in [0, 1] and max_head_shift_mm finite and >= 0");
  return true;
}

nlohmann::json IkOptions::ToJson() const {
  return {{"solver", IkSolverName(solver)},
          {"max_iterations", max_iterations},
          {"tolerance_mm", tolerance_mm},
          {"target_rms_mm", target_rms_mm},
          {"jt_max_iterations", jt_max_iterations},
          {"jt_beta", jt_beta},
          {"initial_damping", initial_damping},
          {"temporal_weight", temporal_weight},
          {"effort_weight", effort_weight},
          {"effort_weight_underdetermined", effort_weight_underdetermined},
          {"smoothness_weight_underdetermined", smoothness_weight_underdetermined},
          {"analytic_jacobian", analytic_jacobian},
          {"finite_difference_step", finite_difference_step},
          {"warm_start", warm_start},
          {"refine_head_frame", refine_head_frame},
          {"head_rotation_prior", head_rotation_prior},
          {"head_shift_prior", head_shift_prior},
          {"refine_head_frame_above_mm", refine_head_frame_above_mm},
          {"max_head_rotation_rad", max_head_rotation_rad},
          {"max_head_shift_mm", max_head_shift_mm}};
}

IkOptions IkOptions::FromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw Error(where + ": expected an object");
  IkOptions o;
  if (j.contains("solver")) {
    if (!j["solver"].is_string()) throw Error(where + ".solver: must be \"jt\" or \"dls\"");
    auto s = ParseIkSolver(j["solver"].get<std::string>());
    if (!s) throw Error(where + ".solver: unknown solver '" + j["solver"].get<std::string>() + "' (jt, dls)");
    o.solver = *s;
  }
  auto num = [&](const char* key, double* v) {
    if (!j.contains(key)) return;
    if (!j[key].is_number()) throw Error(where + "." + key + ": must be a number");
    *v = j[key].get<double>();
  };
  auto integer = [&](const char* key, int* v) {
    if (!j.contains(key)) return;
    *v = JsonInt(j[key], where + "." + key);
  };
  auto boolean = [&](const char* key, bool* v) {
    if (!j.contains(key)) return;
    if (!j[key].is_boolean()) throw Error(where + "." + key + ": must be true or false");
    *v = j[key].get<bool>();
  };
  integer("max_iterations", &o.max_iterations);
  num("tolerance_mm", &o.tolerance_mm);
  num("target_rms_mm", &o.target_rms_mm);
  integer("jt_max_iterations", &o.jt_max_iterations);
  num("jt_beta", &o.jt_beta);
  num("initial_damping", &o.initial_damping);
  num("temporal_weight", &o.temporal_weight);
  num("effort_weight", &o.effort_weight);
  num("effort_weight_underdetermined", &o.effort_weight_underdetermined);
  num("smoothness_weight_underdetermined", &o.smoothness_weight_underdetermined);
  boolean("analytic_jacobian", &o.analytic_jacobian);
  num("finite_difference_step", &o.finite_difference_step);
  boolean("warm_start", &o.warm_start);
  boolean("refine_head_frame", &o.refine_head_frame);
  num("head_rotation_prior", &o.head_rotation_prior);
  num("head_shift_prior", &o.head_shift_prior);
  num("refine_head_frame_above_mm", &o.refine_head_frame_above_mm);
  num("max_head_rotation_rad", &o.max_head_rotation_rad);
  num("max_head_shift_mm", &o.max_head_shift_mm);
  std::string why;
  if (!o.IsValid(&why)) throw Error(where + ": " + why);
  return o;
}

double IkSummary::HeadRotationDeg() const { return head_rotation_rad.norm() * 180.0 / M_PI; }

namespace {

struct Evaluator {
  const IkModel& model;
  const IkProblem& problem;
  std::vector<double> w;  // per marker weight
  int evaluations = 0;
  std::vector<Eigen::Vector3d> targets;  // problem.targets_mm, or their head-frame correction

  // Residuals per marker (e - g) at x.
  void Residuals(const Eigen::VectorXd& x, std::vector<Eigen::Vector3d>* e, std::vector<Eigen::Vector3d>* r) {
    model.DeformVertices(x, problem.vertices, e);
    ++evaluations;
    r->resize(e->size());
    for (size_t j = 0; j < e->size(); ++j) (*r)[j] = (*e)[j] - targets[j];
  }
  double RmsOf(const std::vector<Eigen::Vector3d>& r) const {
    double sum = 0, wsum = 0;
    for (size_t j = 0; j < r.size(); ++j) {
      sum += w[j] * r[j].squaredNorm();
      wsum += w[j];
    }
    return wsum > 0 ? std::sqrt(sum / wsum) : 0.0;
  }
  double DataCost(const std::vector<Eigen::Vector3d>& r) const {
    double c = 0;
    for (size_t j = 0; j < r.size(); ++j) c += 0.5 * w[j] * r[j].squaredNorm();
    return c;
  }
};

void CheckProblem(const IkModel& model, const IkProblem& p, const IkOptions& options, const Eigen::VectorXd& x) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("IK options: " + why);
  if (p.vertices.size() != p.targets_mm.size())
    throw Error("IK: " + std::to_string(p.vertices.size()) + " marker vertices but " +
                std::to_string(p.targets_mm.size()) + " targets");
  if (!p.weights.empty() && p.weights.size() != p.vertices.size())
    throw Error("IK: " + std::to_string(p.weights.size()) + " weights for " + std::to_string(p.vertices.size()) +
                " markers");
  if (x.size() != model.DofCount())
    throw Error("IK: " + std::to_string(x.size()) + " DOF values for a model with " + std::to_string(model.DofCount()) +
                " DOFs");
  for (size_t j = 0; j < p.vertices.size(); ++j) {
    if (p.vertices[j] < 0) throw Error("IK: marker " + std::to_string(j) + " has no vertex");
    if (!p.targets_mm[j].allFinite() && (p.weights.empty() || p.weights[j] != 0))
      throw Error("IK: the target of marker " + std::to_string(j) + " is NaN (give it weight 0)");
    if (!p.weights.empty() && !(p.weights[j] >= 0))
      throw Error("IK: the weight of marker " + std::to_string(j) + " is negative or NaN");
  }
}

void Finish(Evaluator& ev, const std::vector<Eigen::Vector3d>& r, const Eigen::VectorXd& x, const Eigen::VectorXd& lo,
            const Eigen::VectorXd& hi, IkSummary* s) {
  s->residual_mm.resize(r.size());
  for (size_t j = 0; j < r.size(); ++j)
    s->residual_mm[j] = ev.w[j] > 0 ? r[j].norm() : std::numeric_limits<double>::quiet_NaN();
  s->rms_residual_mm = ev.RmsOf(r);
  s->active_bounds = 0;
  for (int d = 0; d < x.size(); ++d)
    if (x(d) <= lo(d) + 1e-12 || x(d) >= hi(d) - 1e-12) ++s->active_bounds;
  s->model_evaluations = ev.evaluations;
}

// Algorithm 2 (paper sec. 6.2), as written.
IkSummary SolveJacobianTranspose(Evaluator& ev, const IkOptions& o, Eigen::VectorXd* x) {
  const IkModel& model = ev.model;
  const auto& p = ev.problem;
  const int m = static_cast<int>(p.vertices.size());
  const int n = model.DofCount();
  const Eigen::VectorXd lo = model.LowerBounds(), hi = model.UpperBounds();
  // Upon initialisation, the muscles that influence each marker (the paper: "each muscle has an
  // area of influence").
  std::vector<std::vector<int>> affecting(m);
  for (int j = 0; j < m; ++j)
    for (int k = 0; k < n; ++k)
      if (model.Influences(k, p.vertices[j])) affecting[j].push_back(k);

  IkSummary s;
  std::vector<Eigen::Vector3d> e, r;
  ev.Residuals(*x, &e, &r);
  double rms = ev.RmsOf(r);
  s.rms_history_mm.push_back(rms);
  std::vector<Eigen::Vector3d> one(1);
  std::vector<int> vertex(1);
  for (int it = 0; it < o.jt_max_iterations; ++it) {
    for (int j = 0; j < m; ++j) {
      if (ev.w[j] <= 0 || affecting[j].empty()) continue;
      vertex[0] = p.vertices[j];
      Eigen::Vector3d ej = e[j];
      // beta tuned per marker: normalise by the squared lengths of this marker's entries.
      double norm_sq = 0;
      for (int k : affecting[j]) {
        norm_sq += model.Joint(k, *x).Entry(ej).squaredNorm();  // eqs. 2 and 3
      }
      if (!(norm_sq > 0)) continue;
      const double beta = o.jt_beta / norm_sq;
      for (int k : affecting[j]) {
        const Eigen::Vector3d Jk = model.Joint(k, *x).Entry(ej);
        const Eigen::Vector3d de = beta * (p.targets_mm[j] - ej);  // eq. 4
        const double dphi = Jk.dot(de);                            // eq. 1
        (*x)(k) = std::clamp((*x)(k) + dphi, lo(k), hi(k));        // line 7, with bounds
        model.DeformVertices(*x, vertex, &one);                    // line 8: the new e_j
        ++ev.evaluations;
        ej = one[0];
      }
      e[j] = ej;
    }
    ev.Residuals(*x, &e, &r);
    const double new_rms = ev.RmsOf(r);
    s.rms_history_mm.push_back(new_rms);
    s.iterations = it + 1;
    const double gain = rms - new_rms;
    rms = new_rms;
    if (rms <= o.target_rms_mm) {
      s.converged = true;
      s.message = "reached the target residual";
      break;
    }
    if (std::abs(gain) < o.tolerance_mm * 1e-2) {
      s.converged = true;
      s.message = "the residual stopped improving";
      break;
    }
  }
  if (s.message.empty()) s.message = "stopped at the iteration limit";
  s.final_cost = ev.DataCost(r);
  s.targets_mm = p.targets_mm;
  Finish(ev, r, *x, lo, hi, &s);
  return s;
}

// The targets with the head-frame correction z = (rotation vector, shift): pivot + R (g - pivot) + t.
void CorrectTargets(const std::vector<Eigen::Vector3d>& g, const Eigen::Vector3d& pivot,
                    const Eigen::Matrix<double, 6, 1>& z, std::vector<Eigen::Vector3d>* out) {
  const Eigen::Vector3d omega = z.head<3>();
  const double angle = omega.norm();
  const Eigen::Matrix3d R =
      angle > 0 ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
  out->resize(g.size());
  for (size_t j = 0; j < g.size(); ++j) (*out)[j] = pivot + R * (g[j] - pivot) + z.tail<3>();
}

// Projected Levenberg-Marquardt on the box lo <= x <= hi, over the DOFs and (refine_head_frame)
// the head-frame correction z: y = [x; z].
IkSummary SolveDampedLeastSquares(Evaluator& ev, const IkOptions& o, Eigen::VectorXd* x,
                                  const Eigen::VectorXd* previous) {
  const IkModel& model = ev.model;
  const auto& p = ev.problem;
  const int m = static_cast<int>(p.vertices.size());
  const int n = model.DofCount();
  int used = 0;
  for (int j = 0; j < m; ++j) used += ev.w[j] > 0;
  // A rigid correction needs three markers off a line; with fewer it would only absorb the data.
  const bool rigid = o.refine_head_frame && used >= 4 && (o.max_head_rotation_rad > 0 || o.max_head_shift_mm > 0);
  const int nz = rigid ? 6 : 0, ny = n + nz;
  Eigen::VectorXd lo(ny), hi(ny);
  lo.head(n) = model.LowerBounds();
  hi.head(n) = model.UpperBounds();
  if (rigid) {
    lo.segment<3>(n).setConstant(-o.max_head_rotation_rad);
    hi.segment<3>(n).setConstant(o.max_head_rotation_rad);
    lo.tail<3>().setConstant(-o.max_head_shift_mm);
    hi.tail<3>().setConstant(o.max_head_shift_mm);
  }
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  double wsum = 0;
  for (int j = 0; j < m; ++j)
    if (ev.w[j] > 0) pivot += ev.w[j] * p.targets_mm[j], wsum += ev.w[j];
  if (wsum > 0) pivot /= wsum;
  Eigen::VectorXd y(ny);
  y.head(n) = x->cwiseMax(lo.head(n)).cwiseMin(hi.head(n));
  if (rigid) y.tail(nz).setZero();
  auto z_of = [&](const Eigen::VectorXd& yy) {
    Eigen::Matrix<double, 6, 1> z = Eigen::Matrix<double, 6, 1>::Zero();
    if (rigid) z = yy.tail<6>();
    return z;
  };
  auto set_targets = [&](const Eigen::VectorXd& yy) {
    if (rigid)
      CorrectTargets(p.targets_mm, pivot, z_of(yy), &ev.targets);
    else
      ev.targets = p.targets_mm;
  };
  const double wt = previous ? o.temporal_weight : 0.0;
  const bool underdetermined = n > 3 * used;
  const double we = o.effort_weight + (underdetermined ? o.effort_weight_underdetermined : 0.0);
  const bool smooth = underdetermined && o.smoothness_weight_underdetermined > 0;
  const Eigen::MatrixXd* gram = smooth ? model.SmoothnessGram() : nullptr;
  const double ws = smooth && gram && gram->rows() == n ? o.smoothness_weight_underdetermined : 0.0;
  const Eigen::VectorXd rest = model.RestDofs();
  auto total_cost = [&](const std::vector<Eigen::Vector3d>& r, const Eigen::VectorXd& yy) {
    double c = ev.DataCost(r);
    if (we > 0) c += 0.5 * we * (yy.head(n) - rest).squaredNorm();
    if (ws > 0) c += 0.5 * ws * (yy.head(n) - rest).dot(*gram * (yy.head(n) - rest));
    if (wt > 0) c += 0.5 * wt * (yy.head(n) - *previous).squaredNorm();
    if (rigid)
      c += 0.5 *
           (o.head_rotation_prior * yy.segment<3>(n).squaredNorm() + o.head_shift_prior * yy.tail<3>().squaredNorm());
    return c;
  };
  IkSummary s;
  std::vector<Eigen::Vector3d> e, r;
  set_targets(y);
  ev.Residuals(y.head(n), &e, &r);
  double cost = total_cost(r, y);
  double rms = ev.RmsOf(r);
  s.rms_history_mm.push_back(rms);
  double lambda = o.initial_damping;
  Eigen::MatrixXd J(3 * m, ny);
  Eigen::MatrixXd Jx(3 * m, n);
  std::vector<Eigen::Vector3d> ep, em, rp, gp, gm;
  Eigen::VectorXd yp;
  for (int it = 0; it < o.max_iterations; ++it) {
    if (rms <= o.target_rms_mm) {
      s.converged = true;
      s.message = "reached the target residual";
      break;
    }
    const Eigen::VectorXd xk = y.head(n);
    // Jacobian over the marker vertices only.
    bool analytic = o.analytic_jacobian && model.VertexJacobian(xk, p.vertices, &Jx);
    if (analytic) {
      ++ev.evaluations;
    } else {
      Jx.resize(3 * m, n);
      for (int d = 0; d < n; ++d) {
        const double h = o.finite_difference_step * std::max(1.0, hi(d) - lo(d));
        Eigen::VectorXd xa = xk, xb = xk;
        xa(d) = std::min(hi(d), xk(d) + h);
        xb(d) = std::max(lo(d), xk(d) - h);
        model.DeformVertices(xa, p.vertices, &ep);
        model.DeformVertices(xb, p.vertices, &em);
        ev.evaluations += 2;
        const double span = xa(d) - xb(d);
        for (int j = 0; j < m; ++j) Jx.block<3, 1>(3 * j, d) = (ep[j] - em[j]) / span;
      }
    }
    J.leftCols(n) = Jx;
    if (rigid) {
      // r = e - (pivot + R (g - pivot) + t): dr/dt = -I; dr/d(omega) by central differences (no model call).
      const Eigen::Matrix<double, 6, 1> z = z_of(y);
      for (int k = 0; k < 3; ++k) {
        const double h = 1e-6;
        Eigen::Matrix<double, 6, 1> za = z, zb = z;
        za(k) += h;
        zb(k) -= h;
        CorrectTargets(p.targets_mm, pivot, za, &gp);
        CorrectTargets(p.targets_mm, pivot, zb, &gm);
        for (int j = 0; j < m; ++j) J.block<3, 1>(3 * j, n + k) = -(gp[j] - gm[j]) / (2 * h);
      }
      for (int j = 0; j < m; ++j) J.block<3, 3>(3 * j, n + 3) = -Eigen::Matrix3d::Identity();
    }
    // Normal equations with weights, the temporal term and the head-frame prior.
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(ny, ny);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(ny);
    for (int j = 0; j < m; ++j) {
      if (ev.w[j] <= 0) continue;
      const auto Jj = J.middleRows<3>(3 * j);
      H.noalias() += ev.w[j] * Jj.transpose() * Jj;
      g.noalias() += ev.w[j] * Jj.transpose() * r[j];
    }
    if (we > 0) {
      H.diagonal().head(n).array() += we;
      g.head(n) += we * (xk - rest);
    }
    if (ws > 0) {
      H.topLeftCorner(n, n) += ws * *gram;
      g.head(n) += ws * (*gram * (xk - rest));
    }
    if (wt > 0) {
      H.diagonal().head(n).array() += wt;
      g.head(n) += wt * (xk - *previous);
    }
    if (rigid) {
      H.diagonal().segment<3>(n).array() += o.head_rotation_prior;
      H.diagonal().tail<3>().array() += o.head_shift_prior;
      g.segment<3>(n) += o.head_rotation_prior * y.segment<3>(n);
      g.tail<3>() += o.head_shift_prior * y.tail<3>();
    }
    // Free variables: not pinned at a bound by a gradient pushing outwards.
    std::vector<int> free_dofs;
    for (int d = 0; d < ny; ++d) {
      const bool at_lo = y(d) <= lo(d) + 1e-12 && g(d) > 0;
      const bool at_hi = y(d) >= hi(d) - 1e-12 && g(d) < 0;
      if (!at_lo && !at_hi) free_dofs.push_back(d);
    }
    if (free_dofs.empty() || g.norm() < 1e-12) {
      s.converged = true;
      s.message = "stationary point (gradient zero on the free DOFs)";
      break;
    }
    const int nf = static_cast<int>(free_dofs.size());
    Eigen::MatrixXd Hf(nf, nf);
    Eigen::VectorXd gf(nf);
    for (int a = 0; a < nf; ++a) {
      gf(a) = g(free_dofs[a]);
      for (int b = 0; b < nf; ++b) Hf(a, b) = H(free_dofs[a], free_dofs[b]);
    }
    const double diag_floor = 1e-9 * std::max(1.0, Hf.diagonal().maxCoeff());
    bool accepted = false;
    for (int attempt = 0; attempt < 12; ++attempt) {
      Eigen::MatrixXd A = Hf;
      for (int a = 0; a < nf; ++a) A(a, a) += lambda * std::max(Hf(a, a), diag_floor) + diag_floor;
      const Eigen::VectorXd step = A.ldlt().solve(-gf);
      yp = y;
      for (int a = 0; a < nf; ++a) yp(free_dofs[a]) += step(a);
      yp = yp.cwiseMax(lo).cwiseMin(hi);
      set_targets(yp);
      ev.Residuals(yp.head(n), &ep, &rp);
      const double new_cost = total_cost(rp, yp);
      if (new_cost < cost) {
        y = yp;
        e.swap(ep);
        r.swap(rp);
        const double old_cost = cost;
        cost = new_cost;
        lambda = std::max(lambda / 3.0, 1e-9);
        accepted = true;
        const double new_rms = ev.RmsOf(r);
        const double gain = rms - new_rms;
        rms = new_rms;
        s.rms_history_mm.push_back(rms);
        s.iterations = it + 1;
        if (std::abs(gain) < o.tolerance_mm && (old_cost - new_cost) < 1e-9 * std::max(1.0, old_cost)) {
          s.converged = true;
          s.message = "the residual stopped improving";
        }
        break;
      }
      lambda *= 4.0;
    }
    if (!accepted) {
      set_targets(y);
      s.iterations = it + 1;
      s.rms_history_mm.push_back(rms);
      s.converged = true;
      s.message = "no step lowers the cost (a local minimum)";
      break;
    }
    if (s.converged) break;
  }
  if (s.message.empty()) s.message = s.converged ? "converged" : "stopped at the iteration limit";
  s.final_cost = cost;
  *x = y.head(n);
  if (rigid) {
    s.head_rotation_rad = y.segment<3>(n);
    s.head_shift_mm = y.tail<3>();
    s.head_pivot_mm = pivot;
  }
  set_targets(y);
  s.targets_mm = ev.targets;
  Finish(ev, r, *x, lo.head(n), hi.head(n), &s);
  return s;
}
}  // namespace

IkSummary SolveMuscleIk(const IkModel& model, const IkProblem& problem, const IkOptions& options, Eigen::VectorXd* dofs,
                        const Eigen::VectorXd* previous) {
  if (!dofs) throw Error("IK: no DOF vector given");
  CheckProblem(model, problem, options, *dofs);
  if (previous && previous->size() != model.DofCount())
    throw Error("IK: the previous frame has " + std::to_string(previous->size()) + " DOFs, the model " +
                std::to_string(model.DofCount()));
  Evaluator ev{model, problem, {}, 0, problem.targets_mm};
  ev.w = problem.weights.empty() ? std::vector<double>(problem.vertices.size(), 1.0) : problem.weights;
  if (problem.vertices.empty()) {
    IkSummary s;
    s.converged = true;
    s.message = "no markers: nothing to solve";
    return s;
  }
  *dofs = dofs->cwiseMax(model.LowerBounds()).cwiseMin(model.UpperBounds());
  if (options.solver == IkSolverKind::kJacobianTranspose) return SolveJacobianTranspose(ev, options, dofs);
  if (!options.refine_head_frame || !(options.refine_head_frame_above_mm > 0))
    return SolveDampedLeastSquares(ev, options, dofs, previous);
  // The head frame is refined only when the contractions alone leave more than the threshold.
  IkOptions fixed_frame = options;
  fixed_frame.refine_head_frame = false;
  IkSummary first = SolveDampedLeastSquares(ev, fixed_frame, dofs, previous);
  if (first.rms_residual_mm <= options.refine_head_frame_above_mm) return first;
  IkSummary second = SolveDampedLeastSquares(ev, options, dofs, previous);
  second.iterations += first.iterations;
  second.rms_history_mm.insert(second.rms_history_mm.begin(), first.rms_history_mm.begin(), first.rms_history_mm.end());
  return second;
}

MuscleIk::MuscleIk(const IkModel& model, IkOptions options)
    : model_(model), options_(options), dofs_(model.RestDofs()) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error("IK options: " + why);
}

IkSummary MuscleIk::Solve(const IkProblem& problem) {
  const Eigen::VectorXd previous = dofs_;  // the last frame's solution (rest before the first)
  if (!options_.warm_start || !has_previous_) dofs_ = model_.RestDofs();
  IkSummary s = SolveMuscleIk(model_, problem, options_, &dofs_, has_previous_ ? &previous : nullptr);
  has_previous_ = true;
  return s;
}

void MuscleIk::Reset() {
  dofs_ = model_.RestDofs();
  has_previous_ = false;
}

}  // namespace facecap::perform
