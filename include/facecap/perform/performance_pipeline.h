// The per-frame performance pipeline (paper sec. 6): markers in the head frame -> RBF map into
// mesh space -> muscle IK -> deformed face, with per-stage timings. One object per worker thread:
// it holds the IK's warm start; the FaceModel it drives is shared read-only.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "facecap/face/expressions.h"
#include "facecap/face/face_model.h"
#include "facecap/face/tissue_model.h"
#include "facecap/perform/corrective_layer.h"
#include "facecap/perform/correspondences.h"
#include "facecap/perform/face_ik_model.h"
#include "facecap/perform/muscle_ik.h"
#include "facecap/perform/rbf.h"
#include "facecap/tracking/marker_tracker.h"

namespace facecap::perform {

// Fits the marker -> mesh RBF (sec. 6.1) on the neutral frame: each marker with a vertex and a
// neutral position (head frame, mm) maps to its rest vertex (mesh frame, mm). Throws
// facecap::Error when fewer than 4 markers qualify or they are degenerate (FitRbf's messages),
// or a correspondence names a vertex outside the mesh.
Rbf3d FitMarkerToMeshRbf(const std::vector<Eigen::Vector3d>& neutral_in_head_mm, const Correspondences& correspondences,
                         const std::vector<Eigen::Vector3f>& rest_positions_mm, const RbfOptions& options = {},
                         RbfFitSummary* summary = nullptr);

// The pipeline's input from one tracked frame: head-frame positions of the tracked markers (layout
// order); carried markers too when `use_carried` (their positions are stale), lost ones never.
std::vector<std::optional<Eigen::Vector3d>> MarkersInHead(const TrackedFrame& frame, bool use_carried = false);

struct PipelineOptions {
  IkOptions ik;
  bool deform_full_mesh = true;  // false: only the IK (the studio may deform on the GPU)
  // Physical mode (sec. 5): the solved contractions drive the layered tissue simulation; the
  // output is its skin. Geometric mode deforms the mesh directly.
  bool physical = false;
  face::TissueOptions tissue;
  int tissue_frames_per_frame = 2;  // tissue frames (tissue.frame_dt_s each) per performed frame
  // When given (e.g. assets/expressions/universal.json), each frame also estimates which of these
  // expressions the solved contractions are nearest to (sec. 6.3), with a confidence.
  std::vector<face::Expression> expressions;
  // After the IK (and the deformation), what the muscles miss at the markers is spread over the
  // surface (corrective_layer.h), so the face passes through its markers; kind kNone = pure muscles.
  // Needs deform_full_mesh.
  CorrectiveOptions corrective;
};

// Wall-clock time of each stage of one frame, ms.
struct StageTimings {
  double map_ms = 0;
  double ik_ms = 0;
  double deform_ms = 0;  // geometric deformation or the tissue step
  double total_ms = 0;
};

// The result of one frame.
struct PerformedFrame {
  int64_t index = 0;
  double time_s = 0;
  double capture_time_s = std::numeric_limits<double>::quiet_NaN();  // host steady clock (frame_latency.h); NaN unknown
  Eigen::VectorXd dofs;                                              // muscle contractions, then the jaw angle (rad)
  std::vector<Eigen::Vector3f> positions_mm;  // the deformed mesh (empty unless deform_full_mesh)
  std::vector<Eigen::Vector3d> targets_mm;    // per marker, IK target in mesh space (NaN if unused)
  std::vector<double> residual_mm;            // per marker |vertex - target| after IK (NaN if unused)
  // per marker |vertex - target| of the output mesh, after the corrective layer (NaN if unused or
  // the mesh is not deformed); the IK's residual_mm when there is no corrective layer.
  std::vector<double> final_residual_mm;
  // What the corrective layer was applied with (CorrectiveLayer::Apply's residuals and flags), so
  // the output mesh can be made again from the DOFs alone (io::CompactGlbWriter::RegenerateFramesWith);
  // empty when no layer ran.
  std::vector<Eigen::Vector3d> corrective_residual_mm;
  double muscle_weight = 1.0;  // the share of the muscles' displacement kept (CorrectiveOptions::MuscleWeight)
  // The marker motion whose untrusted share the layer spread (target - rest, mesh mm; empty when
  // none was: the muscles trusted, or CorrectiveOptions::plate_share 0).
  std::vector<Eigen::Vector3d> corrective_motion_mm;
  std::vector<bool> corrective_used;
  int markers_used = 0;
  IkSummary ik;
  std::optional<face::ExpressionEstimate> expression;  // when PipelineOptions::expressions is set
  StageTimings timings;
};

// The output mesh from the muscles' mesh (`positions_mm`, in place) and what the frame's corrective
// step did (PerformedFrame's muscle_weight, corrective motion, residuals and flags): the muscles'
// displacement from the rest kept by that share, the untrusted share of the marker motion spread
// by the layer (CorrectiveLayer::MotionField; none for an empty motion), then the residuals
// spread (CorrectiveLayer::Apply; none when empty). The pipeline makes its mesh with it, and a
// recording makes the same mesh again from the DOFs. Throws facecap::Error when the mesh and the
// rest differ in size.
void ComposeOutputMesh(const std::vector<Eigen::Vector3f>& rest_mm, double muscle_weight, const CorrectiveLayer* layer,
                       const std::vector<Eigen::Vector3d>& motion_mm, const std::vector<Eigen::Vector3d>& residual_mm,
                       const std::vector<bool>& used, std::vector<Eigen::Vector3f>* positions_mm);

class PerformancePipeline {
 public:
  // `face` must outlive the pipeline. neutral_in_head_mm and correspondences are in layout order.
  // Throws facecap::Error when the sizes disagree, the correspondences do not fit the mesh, no
  // marker has a vertex, or the options are invalid.
  PerformancePipeline(const face::FaceModel& face, Correspondences correspondences, Rbf3d marker_to_mesh,
                      std::vector<Eigen::Vector3d> neutral_in_head_mm, PipelineOptions options = {});

  // One frame: markers in the head frame (layout order; nullopt or NaN = not tracked), the frame's
  // index and time on the source's clock, and its capture time on the host's steady clock (kept in
  // the result for the capture -> display latency). Throws facecap::Error for the wrong number of markers.
  PerformedFrame Process(const std::vector<std::optional<Eigen::Vector3d>>& markers_in_head_mm, int64_t index = 0,
                         double time_s = 0.0, double capture_time_s = std::numeric_limits<double>::quiet_NaN());
  void Reset();  // forget the previous frame (IK warm start)

  int marker_count() const { return static_cast<int>(neutral_in_head_mm_.size()); }
  const Correspondences& correspondences() const { return correspondences_; }
  const face::FaceModel& face() const { return face_; }
  const IkModel& ik_model() const { return ik_model_; }
  const PipelineOptions& options() const { return options_; }
  const CorrectiveLayer* corrective_layer() const { return corrective_.get(); }  // null: none
  // The same, to keep beyond the pipeline (an export makes the frames again with it).
  std::shared_ptr<const CorrectiveLayer> shared_corrective_layer() const { return corrective_; }

 private:
  const face::FaceModel& face_;
  FaceIkModel ik_model_;
  Correspondences correspondences_;
  Rbf3d rbf_;
  std::vector<Eigen::Vector3d> neutral_in_head_mm_;
  std::vector<Eigen::Vector3d> neutral_mapped_mm_;  // RBF(neutral): targets are rest + offsets
  PipelineOptions options_;
  MuscleIk ik_;
  std::unique_ptr<face::TissueModel> tissue_;          // physical mode only
  std::shared_ptr<const CorrectiveLayer> corrective_;  // when options.corrective.kind is not kNone
  std::vector<int> marker_vertex_;                     // per marker, its vertex (-1: none)
};

}  // namespace facecap::perform
