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
//   Optionally (the default) the same solve refines the head frame: the targets g_j are taken
//   as c + R(omega) (g_j - c) + t (c: their centroid, omega a rotation vector, t a shift, mesh
//   frame), with 6 more unknowns under a weak prior 0.5 (mu_r |omega|^2 + mu_t |t|^2). The head
//   frame comes from the anchor markers, whose skin moves with some expressions: at the demo's
//   peak surprise the tracker's head pose is 3.2 deg off and no contraction can explain that.
//   It runs only when the contractions alone leave a residual above refine_head_frame_above_mm.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "facecap/perform/ik_model.h"

namespace facecap::perform {

enum class IkSolverKind { kJacobianTranspose, kDampedLeastSquares };
const char* IkSolverName(IkSolverKind kind);                         // "jt", "dls"
std::optional<IkSolverKind> ParseIkSolver(const std::string& name);  // nullopt for unknown

// Options for SolveMuscleIk (archived in the setup file).
struct IkOptions {
  IkSolverKind solver = IkSolverKind::kDampedLeastSquares;
  int max_iterations = 40;     // DLS: Jacobian evaluations; JT: outer loops of Algorithm 2
  double tolerance_mm = 1e-4;  // stop when an iteration improves the RMS residual by less
  double target_rms_mm = 0.0;  // stop as soon as the RMS residual is at or below this
  // Jacobian transpose (Algorithm 2).
  int jt_max_iterations = 2000;  // the JT baseline needs many more iterations
  double jt_beta = 0.5;          // eq. 4 scale, normalised per marker (see above)
  // Damped least squares.
  double initial_damping = 1e-3;  // LM lambda, relative to diag(J^T J)
  double temporal_weight = 0.05;  // w_t, mm^2 per (DOF unit)^2, against the previous frame
  // w_e, mm^2 per (DOF unit)^2: a small effort prior 0.5 w_e |phi - rest|^2 (the least muscle
  // activity that explains the markers), so a rig with more DOFs than marker coordinates picks
  // the plainest mix instead of an arbitrary one (0 = off).
  double effort_weight = 0.0;
  // The same prior, added when the solve is underdetermined (more DOFs than marker coordinates:
  // the default 37-muscle rig with the 12 markers). 3 mm^2: on ICT's shapes it raised the explained
  // variance on each half of the shapes alike (docs/perform.md, "Real expressions").
  double effort_weight_underdetermined = 3.0;
  // w_s, mm^2: the surface smoothness prior 0.5 w_s (phi - rest)^T G (phi - rest) (surface_prior.h:
  // of the mixes that fit the markers, the one whose surface displacement bends least), added when
  // the solve is underdetermined and the model has a Gram matrix (0 = off, the default). 0.3 lifts
  // ICT's shapes 0.80 -> 0.83 but leaves held-out groups as they were and lowers the synthetic
  // subject's own expressions (docs/perform.md, "Real expressions"), so it is an option.
  double smoothness_weight_underdetermined = 0.0;
  bool analytic_jacobian = true;         // use the model's derivative when it has one
  double finite_difference_step = 1e-5;  // DOF units
  bool warm_start = true;                // MuscleIk: start from the previous frame's solution
  // DLS: refine the head frame (a small rigid correction of the targets, see above). The priors
  // are the MAP weights sigma_marker^2 / sigma^2 for a marker noise of 0.3 mm and a head-frame
  // error of sigma = 1 deg (rotation) and 0.4 mm (shift); the refinement runs only when the
  // contractions alone leave more than the tracking's accuracy (0.3 mm RMS), so a well-explained
  // frame keeps its 18 unknowns (with 12 markers the extra 6 would also fit noise).
  bool refine_head_frame = true;
  double head_rotation_prior = 300.0;       // mu_r, mm^2 per rad^2
  double head_shift_prior = 0.5;            // mu_t, mm^2 per mm^2
  double refine_head_frame_above_mm = 0.3;  // refine only above this fixed-frame RMS (0: always)
  double max_head_rotation_rad = 0.1;       // bounds of the correction
  double max_head_shift_mm = 10.0;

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
  double final_cost = 0.0;  // 0.5 * sum w |e - g|^2 (+ temporal term, + head-frame prior), mm^2
  std::string message;
  double rms_residual_mm = 0.0;        // over the weighted markers
  std::vector<double> residual_mm;     // per marker |e - g| at the solution (NaN when weight 0)
  std::vector<double> rms_history_mm;  // RMS after each iteration (index 0 = the start)
  int model_evaluations = 0;           // calls of DeformVertices / VertexJacobian
  int active_bounds = 0;               // DOFs at a bound at the end
  // The head-frame correction (refine_head_frame): targets used = pivot + R(rotation) (g - pivot)
  // + shift, mesh frame; zero when not refined. residual_mm is against the corrected targets.
  Eigen::Vector3d head_rotation_rad = Eigen::Vector3d::Zero();  // rotation vector
  Eigen::Vector3d head_shift_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d head_pivot_mm = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> targets_mm;  // the targets the solution fits (corrected), per marker
  double HeadRotationDeg() const;           // |rotation| in degrees
};

// Solves from `dofs` (in: the start, out: the solution). `previous` (optional) is the previous
// frame's solution for the DLS temporal term. Throws facecap::Error for invalid options, mismatched
// problem sizes, a vertex the model rejects, or `dofs` of the wrong size.
IkSummary SolveMuscleIk(const IkModel& model, const IkProblem& problem, const IkOptions& options, Eigen::VectorXd* dofs,
                        const Eigen::VectorXd* previous = nullptr);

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
