// A character with its own blendshapes (issue 13): a neutral mesh and named morph targets, e.g. an
// ARKit "perfect sync" avatar, and the per-frame solve of its weights from the markers.
//
// BlendshapeSolver (docs/perform.md, "Characters"): the RBF-mapped marker targets t_m (mesh space,
// as in the muscle path) are fitted by the character's shapes at the markers' vertices,
//   min_w  sum_m |n_m + sum_k w_k s_k(v_m) - t_m|^2 + lambda sum_k (w_k - p_k)^2 + mu |w - w_prev|^2,
//   0 <= w_k <= 1,
// a bounded, regularised (lambda, toward the prior p: the ARKit channel of the same name where the
// names match, 0 elsewhere) and temporally smooth (mu, toward the previous frame) least squares,
// solved by projected Gauss-Seidel on its normal equations (a convex box-constrained QP; each sweep
// minimises exactly along one weight, so the cost never rises).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "facecap/core/mesh.h"
#include "facecap/face/face_model.h"
#include "facecap/perform/arkit_channels.h"

namespace facecap::perform {

struct Character {
  std::string name = "character";
  Mesh neutral;                                                 // mm, the mesh frame
  std::vector<std::string> target_names;                        // unique, non-empty
  std::vector<std::vector<Eigen::Vector3f>> target_offsets_mm;  // per target, per vertex (from neutral)
  // Throws facecap::Error naming `where` for no targets, an empty or duplicate name, or a target
  // whose vertex count differs from the neutral's.
  void Check(const std::string& where) const;
  std::vector<Eigen::Vector3f> PositionsFor(const std::vector<double>& weights) const;  // neutral + sum w s
};

// A character made from the muscle face: one shape per ARKit channel the muscle rules drive, baked
// at full strength (each rule's muscles contracted by 1 / weight, clamped to their range) plus
// jawOpen (the jaw at its upper bound), named by ARKit. For tests and demos.
Character BakeArkitCharacter(const face::FaceModel& face);

struct BlendshapeSolveOptions {
  double regularisation_mm2 = 0.05;  // lambda: pull toward the prior, mm^2 per unit weight^2
  double smoothness_mm2 = 0.2;       // mu: pull toward the previous frame's weights
  int max_sweeps = 2000;
  double tolerance = 1e-7;  // stop when no weight changes by more than this
  bool IsValid(std::string* error) const;
};

struct BlendshapeSolveSummary {
  std::vector<double> weights;  // one per target, in [0, 1]
  int sweeps = 0;
  bool converged = false;
  int markers_used = 0;
  double rms_residual_mm = 0;  // over the used markers
};

class BlendshapeSolver {
 public:
  // marker_vertices: per marker (layout order), its vertex on the character (-1 = unpaired). Throws
  // facecap::Error for a bad character, vertices outside it or invalid options.
  BlendshapeSolver(const Character& character, std::vector<int> marker_vertices, BlendshapeSolveOptions options = {});

  // One frame: per marker, its target in the character's mesh space (NaN = not seen), and the ARKit
  // channels as the prior for targets named like them (nullptr: prior 0). Throws facecap::Error
  // when the marker count differs.
  BlendshapeSolveSummary Solve(const std::vector<Eigen::Vector3d>& targets_mm, const ArkitValues* arkit = nullptr);
  void Reset() { previous_.clear(); }

  // Per target: the ARKit channel its name matches, or -1.
  const std::vector<int>& arkit_index() const { return arkit_index_; }

 private:
  const Character& character_;
  std::vector<int> marker_vertices_;
  BlendshapeSolveOptions options_;
  std::vector<int> arkit_index_;
  std::vector<double> previous_;
};

}  // namespace facecap::perform
