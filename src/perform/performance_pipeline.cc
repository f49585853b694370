#include "facecap/perform/performance_pipeline.h"

#include <chrono>
#include <cmath>
#include <limits>

#include "facecap/core/error.h"

namespace facecap::perform {
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

Rbf3d FitMarkerToMeshRbf(const std::vector<Eigen::Vector3d>& neutral_in_head_mm, const Correspondences& correspondences,
                         const std::vector<Eigen::Vector3f>& rest_positions_mm, const RbfOptions& options,
                         RbfFitSummary* summary) {
  if (static_cast<int>(neutral_in_head_mm.size()) != correspondences.marker_count())
    throw Error("marker mapping: " + std::to_string(neutral_in_head_mm.size()) + " neutral markers but " +
                std::to_string(correspondences.marker_count()) + " in the correspondences");
  correspondences.CheckAgainstMesh(static_cast<int>(rest_positions_mm.size()), "marker mapping");
  std::vector<Eigen::Vector3d> src, dst;
  for (const auto& [marker, vertex] : correspondences.Pairs()) {
    if (!neutral_in_head_mm[marker].allFinite()) continue;
    src.push_back(neutral_in_head_mm[marker]);
    dst.push_back(rest_positions_mm[vertex].cast<double>());
  }
  if (src.size() < 4)
    throw Error("marker mapping: only " + std::to_string(src.size()) +
                " markers have both a vertex and a neutral position; the RBF needs at least 4 "
                "(pair more markers in the Map step)");
  return FitRbf(src, dst, options, summary);
}

std::vector<std::optional<Eigen::Vector3d>> MarkersInHead(const TrackedFrame& frame, bool use_carried) {
  std::vector<std::optional<Eigen::Vector3d>> out;
  out.reserve(frame.markers.size());
  for (const auto& m : frame.markers) {
    const bool use = m.status == MarkerStatus::kTracked || (use_carried && m.status == MarkerStatus::kCarried);
    out.push_back(use ? m.point_in_head_mm : std::nullopt);
  }
  return out;
}

void ComposeOutputMesh(const std::vector<Eigen::Vector3f>& rest_mm, double muscle_weight, const CorrectiveLayer* layer,
                       const std::vector<Eigen::Vector3d>& motion_mm, const std::vector<Eigen::Vector3d>& residual_mm,
                       const std::vector<bool>& used, std::vector<Eigen::Vector3f>* positions_mm) {
  if (positions_mm->size() != rest_mm.size())
    throw Error("output mesh: " + std::to_string(positions_mm->size()) + " vertices, the rest mesh " +
                std::to_string(rest_mm.size()));
  if (muscle_weight < 1.0) {
    const float gamma = static_cast<float>(muscle_weight);
    for (size_t v = 0; v < positions_mm->size(); ++v)
      (*positions_mm)[v] = rest_mm[v] + gamma * ((*positions_mm)[v] - rest_mm[v]);
    if (layer && !motion_mm.empty()) {
      const std::vector<Eigen::Vector3f> field = layer->MotionField(motion_mm, used);
      for (size_t v = 0; v < positions_mm->size(); ++v) (*positions_mm)[v] += (1.0f - gamma) * field[v];
    }
  }
  if (layer && !residual_mm.empty() && !used.empty()) layer->Apply(residual_mm, used, positions_mm);
}

PerformancePipeline::PerformancePipeline(const face::FaceModel& face, Correspondences correspondences,
                                         Rbf3d marker_to_mesh, std::vector<Eigen::Vector3d> neutral_in_head_mm,
                                         PipelineOptions options)
    : face_(face),
      ik_model_(face),
      correspondences_(std::move(correspondences)),
      rbf_(std::move(marker_to_mesh)),
      neutral_in_head_mm_(std::move(neutral_in_head_mm)),
      options_(std::move(options)),
      ik_(ik_model_, options_.ik) {
  if (static_cast<int>(neutral_in_head_mm_.size()) != correspondences_.marker_count())
    throw Error("pipeline: " + std::to_string(neutral_in_head_mm_.size()) + " neutral markers but " +
                std::to_string(correspondences_.marker_count()) + " in the correspondences");
  correspondences_.CheckAgainstMesh(face_.rest().VertexCount(), "pipeline");
  if (correspondences_.AssignedCount() == 0) throw Error("pipeline: no marker is paired with a vertex");
  if (!rbf_.IsFitted()) throw Error("pipeline: the marker-to-mesh RBF is not fitted");
  if (options_.physical) {
    if (options_.tissue_frames_per_frame < 1) throw Error("pipeline: tissue_frames_per_frame must be >= 1");
    tissue_ = std::make_unique<face::TissueModel>(face_, options_.tissue);
  }
  marker_vertex_.assign(correspondences_.marker_count(), -1);
  for (const auto& [marker, vertex] : correspondences_.Pairs()) marker_vertex_[marker] = vertex;
  if (options_.corrective.kind != CorrectiveKind::kNone && options_.deform_full_mesh) {
    auto layer = std::make_shared<CorrectiveLayer>(face_.rest(), marker_vertex_, options_.corrective);
    if (options_.corrective.plate_share > 0) {  // the thin plate's share fades over what the jaw carries
      std::vector<float> mask(face_.JawWeights().size());
      for (size_t v = 0; v < mask.size(); ++v) mask[v] = 1.0f - face_.JawWeights()[v];
      layer->SetPlateMask(std::move(mask));
    }
    corrective_ = layer;
  }
  neutral_mapped_mm_.resize(neutral_in_head_mm_.size());
  for (size_t i = 0; i < neutral_in_head_mm_.size(); ++i)
    neutral_mapped_mm_[i] = neutral_in_head_mm_[i].allFinite()
                                ? rbf_.Map(neutral_in_head_mm_[i])
                                : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
}

PerformedFrame PerformancePipeline::Process(const std::vector<std::optional<Eigen::Vector3d>>& markers, int64_t index,
                                            double time_s, double capture_time_s) {
  if (static_cast<int>(markers.size()) != marker_count())
    throw Error("pipeline: frame " + std::to_string(index) + " has " + std::to_string(markers.size()) +
                " markers, the setup has " + std::to_string(marker_count()));
  const auto t0 = std::chrono::steady_clock::now();
  PerformedFrame out;
  out.index = index;
  out.time_s = time_s;
  out.capture_time_s = capture_time_s;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  out.targets_mm.assign(markers.size(), Eigen::Vector3d::Constant(nan));
  out.residual_mm.assign(markers.size(), nan);

  // Map: the marker's divergence from neutral, carried into mesh space, added to its rest vertex.
  IkProblem problem;
  std::vector<int> which;
  for (const auto& [marker, vertex] : correspondences_.Pairs()) {
    if (!markers[marker] || !markers[marker]->allFinite() || !neutral_mapped_mm_[marker].allFinite()) continue;
    const Eigen::Vector3d target =
        face_.rest().positions_mm[vertex].cast<double>() + (rbf_.Map(*markers[marker]) - neutral_mapped_mm_[marker]);
    out.targets_mm[marker] = target;
    problem.vertices.push_back(vertex);
    problem.targets_mm.push_back(target);
    which.push_back(marker);
  }
  out.markers_used = static_cast<int>(which.size());
  out.timings.map_ms = MsSince(t0);

  const auto t1 = std::chrono::steady_clock::now();
  out.ik = ik_.Solve(problem);
  out.dofs = ik_.dofs();
  for (size_t k = 0; k < which.size() && k < out.ik.residual_mm.size(); ++k)
    out.residual_mm[which[k]] = out.ik.residual_mm[k];
  // The targets the solution fits: with the head frame refined, the corrected ones.
  for (size_t k = 0; k < which.size() && k < out.ik.targets_mm.size(); ++k)
    out.targets_mm[which[k]] = out.ik.targets_mm[k];
  out.timings.ik_ms = MsSince(t1);

  const auto t2 = std::chrono::steady_clock::now();
  if (tissue_) {
    tissue_->SetDofs(ToStdVector(out.dofs));
    for (int k = 0; k < options_.tissue_frames_per_frame; ++k) tissue_->StepFrame();
    if (options_.deform_full_mesh) out.positions_mm = tissue_->positions_mm();
  } else if (options_.deform_full_mesh) {
    face_.DeformGeometric(ToStdVector(out.dofs), &out.positions_mm);
  }
  out.final_residual_mm = out.residual_mm;
  if (options_.deform_full_mesh && !out.positions_mm.empty()) {
    // What the muscles missed at each marker, on the output mesh (the tissue's skin in physical mode).
    std::vector<Eigen::Vector3d> missed(markers.size(), Eigen::Vector3d::Zero());
    std::vector<bool> used(markers.size(), false);
    std::vector<Eigen::Vector3d> goal = out.targets_mm;
    if (options_.corrective.to_measured_targets)
      for (size_t k = 0; k < which.size(); ++k) goal[which[k]] = problem.targets_mm[k];
    const auto& rest = face_.rest().positions_mm;
    double missed_sq = 0, moved_sq = 0;
    for (int marker : which) {
      const int v = marker_vertex_[marker];
      missed[marker] = goal[marker] - out.positions_mm[v].cast<double>();
      used[marker] = missed[marker].allFinite();
      if (!used[marker]) continue;
      missed_sq += missed[marker].squaredNorm();
      moved_sq += (goal[marker] - rest[v].cast<double>()).squaredNorm();
    }
    // Trust in the muscles (corrective_layer.h): a frame they explain poorly keeps only part of their
    // displacement, and the spread carries the rest of the marker motion.
    out.muscle_weight = 1.0;
    if (corrective_ && moved_sq > 0)
      out.muscle_weight = options_.corrective.MuscleWeight(std::sqrt(missed_sq / moved_sq));
    // The untrusted share of the marker motion, (1 - gamma)(target - rest), goes to the layer's own
    // spread (partly a thin plate); the muscles keep gamma of theirs. Then what that misses at the
    // markers is spread as the corrective residual.
    std::vector<Eigen::Vector3d> motion;
    if (corrective_ && out.muscle_weight < 1.0 && options_.corrective.plate_share > 0) {
      motion.assign(markers.size(), Eigen::Vector3d::Zero());
      for (int marker : which)
        if (used[marker]) motion[marker] = goal[marker] - rest[marker_vertex_[marker]].cast<double>();
    }
    ComposeOutputMesh(rest, out.muscle_weight, corrective_.get(), motion, {}, used, &out.positions_mm);
    for (int marker : which)
      if (used[marker]) missed[marker] = goal[marker] - out.positions_mm[marker_vertex_[marker]].cast<double>();
    if (corrective_) {
      corrective_->Apply(missed, used, &out.positions_mm);
      out.corrective_motion_mm = std::move(motion);
      out.corrective_residual_mm = missed;
      out.corrective_used = used;
    }
    for (int marker : which)
      out.final_residual_mm[marker] = (goal[marker] - out.positions_mm[marker_vertex_[marker]].cast<double>()).norm();
  }
  out.timings.deform_ms = MsSince(t2);
  if (!options_.expressions.empty())
    out.expression = face::EstimateExpression(face_.rig(), options_.expressions, ToStdVector(out.dofs));
  out.timings.total_ms = MsSince(t0);
  return out;
}

void PerformancePipeline::Reset() {
  ik_.Reset();
  if (tissue_) tissue_->Reset();
}

}  // namespace facecap::perform
