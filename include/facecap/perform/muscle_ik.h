// Muscle inverse kinematics (paper sec. 6.2): contraction values (and the jaw rotation) that bring
// each marker's vertex onto its target position in mesh space.
//
// Two solvers:
// - kJacobianTranspose: the paper's Algorithm 2 as written. For each iteration, for each marker j,
//   for each DOF k that influences it: the Jacobian-transpose entry J_k from eq. 2 (muscle:
//   o - e) or eq. 3 (jaw: a' x (e - r')), the step de = beta_j (g - e) (eq. 4), dphi_k = J_k . de
//   (eq. 1), phi_k += dphi_k clamped to its range, then the marker vertex e is re-evaluated.
//   beta_j = beta / sum_k |J_k|^2 (the "beta tuned per marker" the paper suggests).
// - kDampedLeastSquares (the default): all DOFs at once, Levenberg-Marquardt (Marquardt 1963)
//   with box constraints (a projected step on the free variables), analytic Jacobian when the
//   model has one else central finite differences, over the marker vertices only; warm start from
//   the previous frame and a small temporal term w_t |phi - phi_prev|^2.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "facecap/perform/ik_model.h"

namespace facecap::perform {

enum class IkSolverKind { kJacobianTranspose, kDampedLeastSquares };
const char* IkSolverName(IkSolverKind kind);                      // "jt", "dls"
std::optional<IkSolverKind> ParseIkSolver(const std::string& name);  // nullopt for unknown

// Options for SolveMuscleIk (archived in the setup file).
struct IkOptions {
  IkSolverKind solver = IkSolverKind::kDampedLeastSquares;
  int max_iterations = 40;           // DLS: Jacobian evaluations; JT: outer loops of Algorithm 2
  double tolerance_mm = 1e-4;        // stop when an iteration improves the RMS residual by less
  double target_rms_mm = 0.0;        // stop as soon as the RMS residual is at or below this
  // Jacobian transpose (Algorithm 2).
  int jt_max_iterations = 2000;      // the JT baseline needs many more iterations
  double jt_beta = 0.5;              // eq. 4 scale, normalised per marker (see above)
  // Damped least squares.
  double initial_damping = 1e-3;     // LM lambda, relative to diag(J^T J)
  double temporal_weight = 0.05;     // w_t, mm^2 per (DOF unit)^2, against the previous frame
  bool analytic_jacobian = true;     // use the model's derivative when it has one
  double finite_difference_step = 1e-5;  // DOF units
  bool warm_start = true;            // MuscleIk: start from the previous frame's solution

  bool IsValid(std::string* error) const;
  nlohmann::json ToJson() const;
  // Missing fields keep their defaults; a mistyped or out-of-range field throws facecap::Error
  // naming `where` and the field.
  static IkOptions FromJson(const nlohmann::json& j, const std::string& where);
};

// One IK problem: the marker vertices, their targets in mesh space (mm) and a weight per marker
// (0 = marker not tracked this frame: ignored).
struct IkProblem {
  std::vector<int> vertices;
  std::vector<Eigen::Vector3d> targets_mm;
  std::vector<double> weights;  // empty = all 1
};

// What a solve did.
struct IkSummary {
  bool converged = false;
  int iterations = 0;
  double final_cost = 0.0;              // 0.5 * sum w |e - g|^2 (+ temporal term), mm^2
  std::string message;
  double rms_residual_mm = 0.0;         // over the weighted markers
  std::vector<double> residual_mm;      // per marker |e - g| at the solution (NaN when weight 0)
  std::vector<double> rms_history_mm;   // RMS after each iteration (index 0 = the start)
  int model_evaluations = 0;            // calls of DeformVertices / VertexJacobian
  int active_bounds = 0;                // DOFs at a bound at the end
};

// Solves from `dofs` (in: the start, out: the solution). `previous` (optional) is the previous
// frame's solution for the DLS temporal term. Throws facecap::Error for invalid options, mismatched
// problem sizes, a vertex the model rejects, or `dofs` of the wrong size.
IkSummary SolveMuscleIk(const IkModel& model, const IkProblem& problem, const IkOptions& options,
                        Eigen::VectorXd* dofs, const Eigen::VectorXd* previous = nullptr);

// Frame-to-frame IK: warm start and the temporal term from the last solution. Not thread-safe;
// one per performance (the live worker owns one).
class MuscleIk {
 public:
  MuscleIk(const IkModel& model, IkOptions options);
  IkSummary Solve(const IkProblem& problem);
  void Reset();  // forget the previous frame (a new take, a jump in the timeline)
  const Eigen::VectorXd& dofs() const { return dofs_; }
  const IkOptions& options() const { return options_; }

 private:
  const IkModel& model_;
  IkOptions options_;
  Eigen::VectorXd dofs_;
  bool has_previous_ = false;
};

}  // namespace facecap::perform
