#include "facecap/perform/rig_reach.h"

#include <algorithm>
#include <cmath>

#include "facecap/core/error.h"

namespace facecap::perform {

bool ReachOptions::IsValid(std::string* error) const {
  if (gauss_newton_steps < 1 || gauss_newton_steps > 100) {
    if (error) *error = "gauss_newton_steps must be in 1..100";
    return false;
  }
  if (sweeps < 1 || sweeps > 100000) {
    if (error) *error = "sweeps must be in 1..100000";
    return false;
  }
  if (!(regularisation >= 0) || !std::isfinite(regularisation)) {
    if (error) *error = "regularisation must be a finite number >= 0";
    return false;
  }
  return true;
}

Eigen::VectorXd SolveBoxedQuadratic(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                                    const Eigen::VectorXd& hi, Eigen::VectorXd x, int sweeps) {
  const int n = static_cast<int>(g.size());
  x = x.cwiseMax(lo).cwiseMin(hi);
  for (int sweep = 0; sweep < sweeps; ++sweep) {
    double largest_change = 0;
    for (int k = 0; k < n; ++k) {
      if (!(H(k, k) > 0)) continue;
      // Exact minimiser along coordinate k, projected onto its bounds.
      const double grad = H.row(k).dot(x) - g(k);
      const double next = std::clamp(x(k) - grad / H(k, k), lo(k), hi(k));
      largest_change = std::max(largest_change, std::abs(next - x(k)));
      x(k) = next;
    }
    if (largest_change < 1e-10) break;
  }
  return x;
}

namespace {

double ErrorSq(const face::FaceModel& face, const Eigen::VectorXd& dofs, const std::vector<int>& vertices,
               const std::vector<Eigen::Vector3f>& targets, std::vector<Eigen::Vector3f>* deformed) {
  face.DeformVertices(std::vector<double>(dofs.data(), dofs.data() + dofs.size()), vertices, deformed);
  double sum = 0;
  for (size_t i = 0; i < vertices.size(); ++i) sum += ((*deformed)[i] - targets[i]).cast<double>().squaredNorm();
  return sum;
}

}  // namespace

ReachSummary FitRigToVertices(const face::FaceModel& face, const std::vector<int>& vertices,
                              const std::vector<Eigen::Vector3f>& targets_mm, const ReachOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("rig reach: " + why);
  if (vertices.size() != targets_mm.size())
    throw Error("rig reach: " + std::to_string(vertices.size()) + " vertices but " + std::to_string(targets_mm.size()) +
                " targets");
  for (size_t i = 0; i < vertices.size(); ++i) {
    if (vertices[i] < 0 || vertices[i] >= face.rest().VertexCount())
      throw Error("rig reach: vertex " + std::to_string(vertices[i]) + " out of range (the mesh has " +
                  std::to_string(face.rest().VertexCount()) + ")");
    if (!targets_mm[i].allFinite()) throw Error("rig reach: target " + std::to_string(i) + " is not finite");
  }
  const int n = face.DofCount();
  Eigen::VectorXd lo(n), hi(n);
  for (int k = 0; k < n; ++k) lo(k) = face.DofMin(k), hi(k) = face.DofMax(k);
  ReachSummary out;
  out.dofs = Eigen::VectorXd::Zero(n).cwiseMax(lo).cwiseMin(hi);
  std::vector<Eigen::Vector3f> deformed;
  out.start_error_sq_mm2 = out.error_sq_mm2 = ErrorSq(face, out.dofs, vertices, targets_mm, &deformed);
  if (vertices.empty()) {
    out.message = "no vertices";
    return out;
  }
  for (int step = 0; step < options.gauss_newton_steps; ++step) {
    const std::vector<double> at(out.dofs.data(), out.dofs.data() + n);
    const Eigen::MatrixXd J = face.Jacobian(at, vertices);
    Eigen::VectorXd r(3 * vertices.size());
    for (size_t i = 0; i < vertices.size(); ++i) r.segment<3>(3 * i) = (targets_mm[i] - deformed[i]).cast<double>();
    Eigen::MatrixXd H = J.transpose() * J;
    const double mean_diag = std::max(H.diagonal().mean(), 1e-12);
    H.diagonal().array() += options.regularisation * mean_diag;
    const Eigen::VectorXd g = J.transpose() * r;
    Eigen::VectorXd delta =
        SolveBoxedQuadratic(H, g, lo - out.dofs, hi - out.dofs, Eigen::VectorXd::Zero(n), options.sweeps);
    bool improved = false;
    for (int halving = 0; halving < 8 && !improved; ++halving, delta *= 0.5) {
      const Eigen::VectorXd next = (out.dofs + delta).cwiseMax(lo).cwiseMin(hi);
      std::vector<Eigen::Vector3f> next_deformed;
      const double e = ErrorSq(face, next, vertices, targets_mm, &next_deformed);
      if (e < out.error_sq_mm2) {
        improved = true;
        const double gain = out.error_sq_mm2 - e;
        out.dofs = next;
        out.error_sq_mm2 = e;
        deformed = std::move(next_deformed);
        ++out.steps;
        if (gain < 1e-9 * std::max(1.0, e)) step = options.gauss_newton_steps;  // converged
      }
    }
    if (!improved) break;
  }
  out.message = "error " + std::to_string(out.start_error_sq_mm2) + " -> " + std::to_string(out.error_sq_mm2) +
                " mm^2 in " + std::to_string(out.steps) + " steps";
  return out;
}

}  // namespace facecap::perform
