// Per-actor calibration of the muscle rig (issue 12) from a short range-of-motion take: the neutral
// and a handful of held expressions, seen as marker positions. Each muscle's attachment (a linear
// muscle's bone and insertion points, a sphincter's centre), its zone (angle / semi-axes) and its
// fall-off are fitted so the rig reproduces that actor's markers, bounded and regularised towards
// the default (a Gauss-Newton prior), by block-coordinate descent: (1) the muscle IK solves each
// held expression's contractions with the current rig; (2) with those fixed, each muscle that
// takes part gets a damped Gauss-Newton step on its own parameters (finite differences). The
// rig is evaluated on the marker vertices only, so a fit takes well under a second.
// A core API: `facecap fit-rig` calls it with scan meshes; a studio step can call it with tracked
// held expressions (marker targets in mesh space, as PerformancePipeline forms them).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "facecap/face/face_model.h"
#include "facecap/face/muscle_rig.h"

namespace facecap::perform {

struct ActorFitOptions {
  int outer_iterations = 4;     // IK / rig alternations
  double max_shift_mm = 6.0;    // bound on each attachment point's move (mesh mm)
  double shift_sigma_mm = 3.0;  // prior: a shift of this size costs as much as 1 mm^2 of residual per marker
  double min_scale = 0.7, max_scale = 1.4;  // bounds on the zone and fall-off scales
  double scale_sigma = 0.15;                // prior on log-free scale change
  double min_activation = 0.05;             // a muscle is fitted only when some expression uses it this much
  bool IsValid(std::string* error) const;
};

// What the fit did (STYLE.md: an iterative solve returns a summary).
struct ActorFitSummary {
  bool converged = false;
  int iterations = 0;
  double initial_rms_mm = 0;  // IK residual at the markers over the held expressions, default rig
  double final_rms_mm = 0;    // the same with the fitted rig
  int muscles_fitted = 0;
  std::string message;
};

// `model`: the face with its (default, transferred) rig; `marker_vertices`: one vertex per marker;
// `held_targets_mm`: per held expression, per marker the target position in mesh space (NaN = not
// seen). Returns the fitted rig (same muscles, names and order). Throws facecap::Error for invalid
// options, mismatched sizes, a vertex out of range or no held expression.
face::MuscleRig FitRigToActor(const face::FaceModel& model, const std::vector<int>& marker_vertices,
                              const std::vector<std::vector<Eigen::Vector3d>>& held_targets_mm,
                              const ActorFitOptions& options = {}, ActorFitSummary* summary = nullptr);

}  // namespace facecap::perform
