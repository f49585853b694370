// The evaluation protocol of issue 12: how faithfully the face model + IK reproduce the expressions
// of a real face, with perfect tracking, so only the face model, the IK and the corrective layer
// are measured. On a neutral mesh and expression meshes with the same vertices (e.g. ICT-FaceKit's):
//  1. the markers sit on the vertices facecap's auto-suggest picks on the neutral (the layout's
//     canonical positions carried onto the mesh, layout_on_mesh.h), the head frame is the mesh frame;
//  2. each expression moves every marker exactly as the scan moves its vertex;
//  3. the frame is solved as `facecap perform` does (the rig carried onto the mesh, muscle IK + jaw,
//     the corrective layer as configured), from rest (each expression is a held pose);
//  4. every vertex the expression moves by more than `moved_threshold_mm` is compared with the scan.
// Explained = 1 - sum |error|^2 / sum |displacement|^2 (1 perfect, 0 = staying neutral, < 0 worse).
// Baseline: the classic marker-driven deformation, a thin-plate RBF (with its affine part) of the
// marker displacements over the rest positions. Reported per expression, per face region and
// overall (sums over all expressions, i.e. weighted by displacement^2), beside the baseline.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "facecap/core/mesh.h"
#include "facecap/face/face_model.h"
#include "facecap/perform/correspondences.h"
#include "facecap/perform/performance_pipeline.h"
#include "facecap/tracking/marker_layout.h"

namespace facecap::perform {

// One expression: the positions of every neutral vertex (mesh mm) in that expression.
struct ExpressionShape {
  std::string name;
  std::vector<Eigen::Vector3f> positions_mm;
};

// A neutral mesh and its expressions (same vertex order and units).
struct ExpressionSet {
  Mesh neutral;
  std::vector<ExpressionShape> shapes;
};

// Loads the neutral (units detected as LoadMesh does) and every *.obj in `folder`, sorted by name
// (the file name without .obj is the expression's name), converted with the neutral's scale.
// Throws facecap::Error naming the file for a missing folder, no expression, or a vertex count
// that differs from the neutral's.
ExpressionSet LoadExpressionSet(const std::string& neutral_path, const std::string& folder);

// neutral + sum_i weight_i (shape_i - neutral): a mix of expressions at partial intensities.
// Throws facecap::Error for mismatched sizes or a non-finite weight.
ExpressionShape MixExpressions(const Mesh& neutral, const std::vector<const ExpressionShape*>& shapes,
                               const std::vector<double>& weights);

struct EvaluationOptions {
  MarkerLayout layout;                 // empty (no markers) = the default 12 (assets/markers/default_12.json)
  std::optional<face::MuscleRig> rig;  // a rig for the neutral mesh; none = the default rig carried onto it
  std::string rig_path;                // or a rig file for the default face, carried onto the neutral ("" = default)
  PipelineOptions pipeline;            // as `facecap perform` uses them by default
  double moved_threshold_mm = 0.5;     // vertices moved less than this are not compared
  // Also fit the rig's reach (rig_reach.h: the best bounded mix of all DOFs to every compared
  // vertex), the ceiling no IK from markers can beat.
  bool compute_ceiling = true;
  bool IsValid(std::string* error) const;
};

// Sums for one set of compared vertices.
struct ScoreSums {
  int vertices = 0;
  double displacement_sq = 0;    // sum |scan - neutral|^2, mm^2
  double error_sq = 0;           // sum |solved - scan|^2, mm^2
  double baseline_error_sq = 0;  // sum |rbf - scan|^2, mm^2
  double ceiling_error_sq = 0;   // sum |best mix of all DOFs - scan|^2, mm^2 (0 when not computed)
  double Explained() const { return displacement_sq > 0 ? 1.0 - error_sq / displacement_sq : 1.0; }
  double BaselineExplained() const { return displacement_sq > 0 ? 1.0 - baseline_error_sq / displacement_sq : 1.0; }
  double CeilingExplained() const { return displacement_sq > 0 ? 1.0 - ceiling_error_sq / displacement_sq : 1.0; }
  void Add(const ScoreSums& o);
};

struct ExpressionScore {
  std::string name;
  ScoreSums all;
  std::vector<ScoreSums> regions;             // parallel to ExpressionEvaluator::RegionNames()
  double max_marker_move_mm = 0;              // the largest marker displacement of the expression
  double ik_rms_mm = 0;                       // muscle IK residual at the markers (RMS)
  double final_rms_mm = 0;                    // residual of the output mesh at the markers (after the corrective layer)
  double rms_error_mm = 0;                    // RMS error over the compared vertices
  std::vector<double> marker_ik_residual_mm;  // per marker, the muscle IK's |vertex - target|
  std::vector<double> marker_move_mm;         // per marker, how far the expression moves it
  Eigen::VectorXd dofs;                       // the solved contractions and jaw
  Eigen::VectorXd ceiling_dofs;               // the rig's reach: the best mix fitted to every compared vertex
};

struct EvaluationReport {
  std::vector<ExpressionScore> expressions;
  ScoreSums overall;
  std::vector<ScoreSums> regions;
  std::vector<std::string> region_names;
  double mean_ik_rms_mm = 0;  // mean over the expressions
  double mean_final_rms_mm = 0;
  int worse_than_baseline = 0;  // expressions whose explained is below the baseline's
  int markers = 0;
  bool has_ceiling = false;
  // A markdown table (one row per expression, then the overall and per-region rows; the ceiling
  // column when it was computed).
  std::string Markdown() const;
};

// The group of an expression for leave-one-group-out checks: mirror pairs share one (the name
// without a trailing _L/_R), and so do mouthLeft/mouthRight ("mouthLeftRight"): near copies of
// each other must not be split between the tuned and the held-out side.
std::string ExpressionGroup(const std::string& name);

// Leave one group out over several settings (each an EvaluationReport of the same shapes, in the
// same order): for each group, the setting with the best overall explained on the other groups is
// chosen and scored on the held-out group; the held-out sums add over the folds.
// Issue 12's per-expression goals: explained at least the thin-plate baseline's, and >= 0.5 when a
// marker moves >= 2 mm. True when `score` misses either.
bool MissesExpressionGoals(const ExpressionScore& score);

// How a fold chooses its setting on the other groups: the best overall explained (kOverall), or the
// fewest expressions missing the goals (MissesExpressionGoals), ties broken by overall (kGoals).
enum class SelectionCriterion { kOverall, kGoals };

struct LeaveOneGroupOutResult {
  ScoreSums held_out;               // the held-out scores of the chosen settings, summed over the folds
  int held_out_misses = 0;          // held-out expressions (of the chosen settings) missing the goals
  std::vector<std::string> groups;  // the folds, in order of first appearance
  std::vector<int> chosen;          // per fold, the index of the setting chosen on the other groups
};
// Throws facecap::Error for no settings, reports of different shapes, or fewer than two groups.
LeaveOneGroupOutResult LeaveOneGroupOut(const std::vector<EvaluationReport>& settings,
                                        SelectionCriterion criterion = SelectionCriterion::kOverall);

class ExpressionEvaluator {
 public:
  // Carries the rig and the layout onto `neutral`, auto-suggests the marker vertices, fits the
  // marker -> mesh map and builds the pipeline. Throws facecap::Error for an empty mesh, invalid
  // options or a failed transfer/suggestion.
  ExpressionEvaluator(const Mesh& neutral, EvaluationOptions options = {});

  // One expression (positions of every vertex). Throws facecap::Error for a wrong vertex count or NaN.
  ExpressionScore Evaluate(const ExpressionShape& shape);
  EvaluationReport EvaluateAll(const std::vector<ExpressionShape>& shapes);

  const face::FaceModel& face() const { return *face_; }
  const std::vector<int>& marker_vertices() const { return marker_vertices_; }
  const std::vector<std::string>& marker_names() const { return marker_names_; }
  static const std::vector<std::string>& RegionNames();  // forehead, brows, eyes, nose, cheeks, mouth, chin
  const std::vector<int>& vertex_regions() const { return vertex_region_; }
  // The last Evaluate's solved mesh and baseline mesh (for inspection and tests).
  const std::vector<Eigen::Vector3f>& last_solved() const { return last_solved_; }
  const std::vector<Eigen::Vector3f>& last_baseline() const { return last_baseline_; }

 private:
  EvaluationOptions options_;
  std::unique_ptr<face::FaceModel> face_;
  std::vector<std::string> marker_names_;
  std::vector<int> marker_vertices_;
  std::vector<int> vertex_region_;
  std::unique_ptr<PerformancePipeline> pipeline_;
  std::vector<Eigen::Vector3f> last_solved_, last_baseline_;
};

}  // namespace facecap::perform
