#include "facecap/perform/expression_evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "facecap/core/assets.h"
#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/landmarks.h"
#include "facecap/perform/face_loading.h"
#include "facecap/perform/layout_on_mesh.h"
#include "facecap/perform/rbf.h"
#include "facecap/perform/rig_reach.h"
#include "facecap/perform/rig_transfer.h"

namespace facecap::perform {

namespace fs = std::filesystem;

ExpressionSet LoadExpressionSet(const std::string& neutral_path, const std::string& folder) {
  ExpressionSet set;
  MeshLoadReport report;
  set.neutral = LoadMesh(neutral_path, {}, &report);
  if (!fs::is_directory(folder)) throw Error(folder + ": no such folder of expression meshes");
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(folder))
    if (entry.is_regular_file() && entry.path().extension() == ".obj") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw Error(folder + ": no .obj expression meshes");
  MeshLoadOptions same_units;
  same_units.units = report.units_detected;
  for (const auto& f : files) {
    const Mesh m = LoadMesh(f.string(), same_units);
    if (m.VertexCount() != set.neutral.VertexCount())
      throw Error(f.string() + ": " + std::to_string(m.VertexCount()) + " vertices, the neutral " + neutral_path +
                  " has " + std::to_string(set.neutral.VertexCount()) + " (expressions must share its vertex order)");
    set.shapes.push_back({f.stem().string(), m.positions_mm});
  }
  return set;
}

ExpressionShape MixExpressions(const Mesh& neutral, const std::vector<const ExpressionShape*>& shapes,
                               const std::vector<double>& weights) {
  if (shapes.size() != weights.size())
    throw Error("expression mix: " + std::to_string(shapes.size()) + " shapes but " + std::to_string(weights.size()) +
                " weights");
  ExpressionShape out;
  out.positions_mm = neutral.positions_mm;
  for (size_t i = 0; i < shapes.size(); ++i) {
    if (!shapes[i] || shapes[i]->positions_mm.size() != neutral.positions_mm.size())
      throw Error("expression mix: shape " + std::to_string(i) + " does not match the neutral's vertices");
    if (!std::isfinite(weights[i])) throw Error("expression mix: weight " + std::to_string(i) + " is not finite");
    char w[32];
    std::snprintf(w, sizeof w, "%.2f", weights[i]);
    out.name += (i ? " + " : "") + std::string(w) + " " + shapes[i]->name;
    const float wf = static_cast<float>(weights[i]);
    for (size_t v = 0; v < out.positions_mm.size(); ++v)
      out.positions_mm[v] += wf * (shapes[i]->positions_mm[v] - neutral.positions_mm[v]);
  }
  return out;
}

bool EvaluationOptions::IsValid(std::string* error) const {
  if (!(moved_threshold_mm >= 0) || !std::isfinite(moved_threshold_mm)) {
    if (error) *error = "moved_threshold_mm must be >= 0";
    return false;
  }
  if (!pipeline.corrective.IsValid(error)) return false;
  return pipeline.ik.IsValid(error);
}

void ScoreSums::Add(const ScoreSums& o) {
  vertices += o.vertices;
  displacement_sq += o.displacement_sq;
  error_sq += o.error_sq;
  baseline_error_sq += o.baseline_error_sq;
  ceiling_error_sq += o.ceiling_error_sq;
}

const std::vector<std::string>& ExpressionEvaluator::RegionNames() {
  static const std::vector<std::string> names = {"forehead", "brows", "eyes", "nose", "cheeks", "mouth", "chin"};
  return names;
}

namespace {

// The region of a default-face landmark by its name; -1 for interior points.
int RegionOfLandmark(const std::string& n) {
  auto has = [&](const char* s) { return n.find(s) != std::string::npos; };
  if (has("eyeball") || has("hinge")) return -1;
  if (has("forehead") || has("temple")) return 0;
  if (has("brow") || has("glabella")) return 1;
  if (has("eye") || has("lid") || has("pupil")) return 2;
  if (has("nose")) return 3;
  if (has("cheek") || has("nasolabial")) return 4;
  if (has("mouth") || has("lip")) return 5;
  return 6;  // chin, labiomental fold, jaw, throat
}

bool IsDefaultFace(const Mesh& mesh, const Mesh& default_face) {
  if (mesh.VertexCount() != default_face.VertexCount()) return false;
  for (int v = 0; v < mesh.VertexCount(); v += 97)
    if ((mesh.positions_mm[v] - default_face.positions_mm[v]).norm() > 1e-3f) return false;
  return true;
}

}  // namespace

ExpressionEvaluator::ExpressionEvaluator(const Mesh& neutral, EvaluationOptions options)
    : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error("evaluation: " + why);
  if (neutral.VertexCount() == 0 || neutral.triangles.empty()) throw Error("evaluation: the neutral mesh is empty");
  options_.pipeline.deform_full_mesh = true;
  const MarkerLayout layout = options_.layout.markers.empty() ? LoadDefaultTrackingLayout() : options_.layout;
  layout.Validate("evaluation layout");
  const Mesh default_face = LoadMesh(DefaultFaceMeshPath(), {MeshUnits::kMillimetres});
  const bool is_default = IsDefaultFace(neutral, default_face);

  // The rig: given, or carried from the default face (as LoadFaceModel does for a mesh without a rig).
  face::MuscleRig rig;
  if (options_.rig) {
    rig = *options_.rig;
  } else {
    const face::MuscleRig source =
        face::LoadMuscleRig(options_.rig_path.empty() ? DefaultRigPath() : options_.rig_path);
    rig = is_default ? source : TransferRigToMesh(source, default_face, neutral);
  }
  face_ = std::make_unique<face::FaceModel>(neutral, std::move(rig));
  const Mesh& mesh = face_->rest();

  // Markers: where the layout's canonical positions land on this mesh, then auto-suggest's vertices.
  marker_names_ = layout.Names();
  const std::vector<Eigen::Vector3d> canonical = LayoutPositionsOnMesh(layout, mesh, default_face, is_default);
  const CorrespondenceSuggestion suggestion =
      SuggestFromLayout(layout, marker_names_, canonical, mesh, default_face, is_default);
  const Correspondences& corr = suggestion.correspondences;
  if (!corr.IsComplete()) throw Error("evaluation: auto-suggest left a marker without a vertex");
  std::vector<Eigen::Vector3d> neutral_in_head;
  for (int i = 0; i < corr.marker_count(); ++i) {
    marker_vertices_.push_back(*corr.VertexOf(i));
    neutral_in_head.push_back(mesh.positions_mm[marker_vertices_.back()].cast<double>());
  }
  const Rbf3d rbf = FitMarkerToMeshRbf(neutral_in_head, corr, mesh.positions_mm);
  pipeline_ = std::make_unique<PerformancePipeline>(*face_, corr, rbf, neutral_in_head, options_.pipeline);

  // Regions: the nearest of the default face's landmarks, carried onto this mesh.
  const face::FaceLandmarks landmarks = face::LoadLandmarks(AssetPath("faces/default_face_landmarks.json"));
  std::vector<Eigen::Vector3d> lm_pos;
  std::vector<int> lm_region;
  for (const auto& [name, lm] : landmarks.by_name) {
    const int r = RegionOfLandmark(name);
    if (r < 0) continue;
    lm_pos.push_back(lm.position_mm.cast<double>());
    lm_region.push_back(r);
  }
  if (!is_default) {
    const LandmarkPairs pairs = FindLandmarkPairs(default_face, mesh);
    RbfOptions warp_options;
    warp_options.smoothing = 0.01;
    const Rbf3d warp = FitRbf(pairs.source_mm, pairs.target_mm, warp_options);
    for (auto& p : lm_pos) p = warp.Map(p);
  }
  vertex_region_.assign(mesh.VertexCount(), 0);
  for (int v = 0; v < mesh.VertexCount(); ++v) {
    double best = std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < lm_pos.size(); ++k) {
      const double d = (mesh.positions_mm[v].cast<double>() - lm_pos[k]).squaredNorm();
      if (d < best) best = d, vertex_region_[v] = lm_region[k];
    }
  }
}

ExpressionScore ExpressionEvaluator::Evaluate(const ExpressionShape& shape) {
  const Mesh& mesh = face_->rest();
  const int n = mesh.VertexCount();
  if (static_cast<int>(shape.positions_mm.size()) != n)
    throw Error("evaluation: expression '" + shape.name + "' has " + std::to_string(shape.positions_mm.size()) +
                " vertices, the neutral " + std::to_string(n));
  for (int v = 0; v < n; ++v)
    if (!shape.positions_mm[v].allFinite())
      throw Error("evaluation: expression '" + shape.name + "' vertex " + std::to_string(v) + " is not finite");
  ExpressionScore score;
  score.name = shape.name;
  // Perfect tracking: each marker where the scan puts its vertex (head frame = mesh frame).
  std::vector<std::optional<Eigen::Vector3d>> markers;
  std::vector<Eigen::Vector3d> source, target;
  for (int v : marker_vertices_) {
    markers.push_back(shape.positions_mm[v].cast<double>());
    source.push_back(mesh.positions_mm[v].cast<double>());
    target.push_back(shape.positions_mm[v].cast<double>());
    score.marker_move_mm.push_back((target.back() - source.back()).norm());
    score.max_marker_move_mm = std::max(score.max_marker_move_mm, score.marker_move_mm.back());
  }
  pipeline_->Reset();  // a held pose, solved from rest
  PerformedFrame out = pipeline_->Process(markers);
  last_solved_ = std::move(out.positions_mm);
  score.dofs = out.dofs;
  score.marker_ik_residual_mm = out.residual_mm;
  double ik_sq = 0, final_sq = 0;
  int used = 0;
  for (size_t i = 0; i < out.residual_mm.size(); ++i)
    if (std::isfinite(out.residual_mm[i])) {
      ik_sq += out.residual_mm[i] * out.residual_mm[i];
      final_sq += out.final_residual_mm[i] * out.final_residual_mm[i];
      ++used;
    }
  score.ik_rms_mm = used ? std::sqrt(ik_sq / used) : 0.0;
  score.final_rms_mm = used ? std::sqrt(final_sq / used) : 0.0;

  // Baseline: the thin-plate RBF of the marker displacements (Bookstein 1989), affine part included.
  RbfOptions tps;
  tps.kernel = RbfKernel::kThinPlate;
  const Rbf3d baseline = FitRbf(source, target, tps);
  last_baseline_.resize(n);
  score.regions.assign(RegionNames().size(), {});
  std::vector<int> moved;
  std::vector<Eigen::Vector3f> moved_targets;
  for (int v = 0; v < n; ++v) {
    last_baseline_[v] = baseline.Map(mesh.positions_mm[v].cast<double>()).cast<float>();
    if ((shape.positions_mm[v] - mesh.positions_mm[v]).cast<double>().norm() > options_.moved_threshold_mm) {
      moved.push_back(v);
      moved_targets.push_back(shape.positions_mm[v]);
    }
  }
  // The rig's reach: the best bounded mix of every DOF fitted to all the compared vertices.
  std::vector<Eigen::Vector3f> ceiling(moved.size());
  if (options_.compute_ceiling && !moved.empty()) {
    const ReachSummary reach = FitRigToVertices(*face_, moved, moved_targets);
    score.ceiling_dofs = reach.dofs;
    face_->DeformVertices(std::vector<double>(reach.dofs.data(), reach.dofs.data() + reach.dofs.size()), moved,
                          &ceiling);
  }
  for (size_t i = 0; i < moved.size(); ++i) {
    const int v = moved[i];
    const Eigen::Vector3d disp = (shape.positions_mm[v] - mesh.positions_mm[v]).cast<double>();
    ScoreSums s;
    s.vertices = 1;
    s.displacement_sq = disp.squaredNorm();
    s.error_sq = (last_solved_[v] - shape.positions_mm[v]).cast<double>().squaredNorm();
    s.baseline_error_sq = (last_baseline_[v] - shape.positions_mm[v]).cast<double>().squaredNorm();
    s.ceiling_error_sq = options_.compute_ceiling ? (ceiling[i] - shape.positions_mm[v]).cast<double>().squaredNorm()
                                                  : s.displacement_sq;
    score.all.Add(s);
    score.regions[vertex_region_[v]].Add(s);
  }
  score.rms_error_mm = score.all.vertices ? std::sqrt(score.all.error_sq / score.all.vertices) : 0.0;
  return score;
}

EvaluationReport ExpressionEvaluator::EvaluateAll(const std::vector<ExpressionShape>& shapes) {
  EvaluationReport report;
  report.region_names = RegionNames();
  report.regions.assign(RegionNames().size(), {});
  report.markers = static_cast<int>(marker_vertices_.size());
  report.has_ceiling = options_.compute_ceiling;
  for (const auto& shape : shapes) {
    ExpressionScore s = Evaluate(shape);
    report.overall.Add(s.all);
    for (size_t r = 0; r < s.regions.size(); ++r) report.regions[r].Add(s.regions[r]);
    report.mean_ik_rms_mm += s.ik_rms_mm / shapes.size();
    report.mean_final_rms_mm += s.final_rms_mm / shapes.size();
    if (s.all.Explained() < s.all.BaselineExplained()) ++report.worse_than_baseline;
    report.expressions.push_back(std::move(s));
  }
  return report;
}

std::string ExpressionGroup(const std::string& name) {
  if (name == "mouthLeft" || name == "mouthRight") return "mouthLeftRight";
  const size_t n = name.size();
  if (n > 2 && name[n - 2] == '_' && (name[n - 1] == 'L' || name[n - 1] == 'R')) return name.substr(0, n - 2);
  return name;
}

bool MissesExpressionGoals(const ExpressionScore& score) {
  const double explained = score.all.Explained();
  return explained < score.all.BaselineExplained() || (score.max_marker_move_mm >= 2.0 && explained < 0.5);
}

LeaveOneGroupOutResult LeaveOneGroupOut(const std::vector<EvaluationReport>& settings, SelectionCriterion criterion) {
  if (settings.empty()) throw Error("leave one group out: no settings");
  const auto& first = settings.front().expressions;
  for (size_t k = 1; k < settings.size(); ++k) {
    const auto& other = settings[k].expressions;
    bool same = other.size() == first.size();
    for (size_t i = 0; same && i < first.size(); ++i) same = other[i].name == first[i].name;
    if (!same) throw Error("leave one group out: setting " + std::to_string(k) + " has other shapes than setting 0");
  }
  LeaveOneGroupOutResult out;
  std::vector<int> group_of;
  for (const auto& e : first) {
    const std::string g = ExpressionGroup(e.name);
    const auto it = std::find(out.groups.begin(), out.groups.end(), g);
    group_of.push_back(static_cast<int>(it - out.groups.begin()));
    if (it == out.groups.end()) out.groups.push_back(g);
  }
  if (out.groups.size() < 2) throw Error("leave one group out: the shapes form fewer than two groups");
  for (int fold = 0; fold < static_cast<int>(out.groups.size()); ++fold) {
    int best = 0, best_misses = 0;
    double best_explained = -std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < settings.size(); ++k) {
      ScoreSums tuned;
      int misses = 0;
      for (size_t i = 0; i < first.size(); ++i)
        if (group_of[i] != fold) {
          tuned.Add(settings[k].expressions[i].all);
          if (criterion == SelectionCriterion::kGoals) misses += MissesExpressionGoals(settings[k].expressions[i]);
        }
      const bool better =
          k == 0 || misses < best_misses || (misses == best_misses && tuned.Explained() > best_explained);
      if (better) best_explained = tuned.Explained(), best_misses = misses, best = static_cast<int>(k);
    }
    out.chosen.push_back(best);
    for (size_t i = 0; i < first.size(); ++i)
      if (group_of[i] == fold) {
        out.held_out.Add(settings[best].expressions[i].all);
        out.held_out_misses += MissesExpressionGoals(settings[best].expressions[i]);
      }
  }
  return out;
}

std::string EvaluationReport::Markdown() const {
  std::string md;
  char line[512];
  const auto ceiling = [&](const ScoreSums& s) {
    char c[32];
    std::snprintf(c, sizeof c, " %.2f |", s.CeilingExplained());
    return has_ceiling ? std::string(c) : std::string();
  };
  md += "| expression | marker move (mm) | vertices | explained | RBF baseline |";
  md += has_ceiling ? " ceiling (rig's reach) |" : "";
  md += " IK residual (mm RMS) | after corrective (mm RMS) | vertex RMS error (mm) |\n|---|---|---|---|---|";
  md += has_ceiling ? "---|" : "";
  md += "---|---|---|\n";
  for (const auto& e : expressions) {
    std::snprintf(line, sizeof line, "| %s | %.1f | %d | %.2f | %.2f |%s %.2f | %.2f | %.2f |\n", e.name.c_str(),
                  e.max_marker_move_mm, e.all.vertices, e.all.Explained(), e.all.BaselineExplained(),
                  ceiling(e.all).c_str(), e.ik_rms_mm, e.final_rms_mm, e.rms_error_mm);
    md += line;
  }
  std::snprintf(line, sizeof line,
                "| **all (weighted by displacement²)** | | %d | **%.2f** | %.2f |%s %.2f (mean) | %.2f (mean) | |\n",
                overall.vertices, overall.Explained(), overall.BaselineExplained(), ceiling(overall).c_str(),
                mean_ik_rms_mm, mean_final_rms_mm);
  md += line;
  std::snprintf(line, sizeof line, "\n%d markers; worse than the baseline on %d of %zu expressions.\n\n", markers,
                worse_than_baseline, expressions.size());
  md += line;
  md += has_ceiling ? "| region | vertices compared | explained | RBF baseline | ceiling |\n|---|---|---|---|---|\n"
                    : "| region | vertices compared | explained | RBF baseline |\n|---|---|---|---|\n";
  for (size_t r = 0; r < regions.size(); ++r) {
    std::snprintf(line, sizeof line, "| %s | %d | %.2f | %.2f |%s\n", region_names[r].c_str(), regions[r].vertices,
                  regions[r].Explained(), regions[r].BaselineExplained(), ceiling(regions[r]).c_str());
    md += line;
  }
  return md;
}

}  // namespace facecap::perform
