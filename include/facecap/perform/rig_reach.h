// The rig's reach on a shape (issue 12's "ceiling"): the best bounded mix of ALL the rig's DOFs
// fitted to the target positions of many vertices at once (e.g. every vertex a scanned expression
// moves), far more than any marker layout shows the IK. No IK from markers can explain a shape
// better than this, so it tells whether the face model can make the shape at all.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "facecap/face/face_model.h"

namespace facecap::perform {

struct ReachOptions {
  int gauss_newton_steps = 6;    // linearised bounded fits, each evaluated exactly (the jaw is nonlinear)
  int sweeps = 400;              // projected coordinate-descent sweeps per bounded fit
  double regularisation = 1e-6;  // Tikhonov weight relative to the mean diagonal of J^T J
  bool IsValid(std::string* error) const;
};

struct ReachSummary {
  Eigen::VectorXd dofs;           // the best mix found (each DOF within its range)
  double error_sq_mm2 = 0;        // sum over the vertices of |deformed - target|^2 at dofs
  double start_error_sq_mm2 = 0;  // the same at rest
  int steps = 0;                  // Gauss-Newton steps that lowered the error
  std::string message;
};

// Minimises sum_i |deform(dofs)[vertices[i]] - targets_mm[i]|^2 over dofs within the rig's ranges
// (Gauss-Newton with a box-constrained linear least-squares step, solved by projected coordinate
// descent on its normal equations; a step that does not lower the exact error is halved).
// Throws facecap::Error for mismatched sizes, a vertex out of range, non-finite targets or bad options.
ReachSummary FitRigToVertices(const face::FaceModel& face, const std::vector<int>& vertices,
                              const std::vector<Eigen::Vector3f>& targets_mm, const ReachOptions& options = {});

// Box-constrained least squares: min 0.5 x^T H x - g^T x with lo <= x <= hi (H symmetric positive
// definite), by projected Gauss-Seidel from x (clamped first). Returns the solution.
Eigen::VectorXd SolveBoxedQuadratic(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                                    const Eigen::VectorXd& hi, Eigen::VectorXd x, int sweeps);

}  // namespace facecap::perform
