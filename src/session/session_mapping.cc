// The Session's mapping operations (paper sec. 6.1): the markers to map, their vertices, the RBF,
// and the setup file that archives them.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "facecap/core/error.h"
#include "facecap/perform/face_loading.h"
#include "facecap/perform/layout_on_mesh.h"
#include "facecap/session/session.h"
#include "facecap/tracking/marker_layout.h"

namespace facecap::session {
namespace {

namespace fs = std::filesystem;
using perform::Correspondences;

bool Finite(const Eigen::Vector3d& p) { return p.allFinite(); }

}  // namespace

int MappingPart::CountIn(PairState state) const {
  return static_cast<int>(std::count(pair_state.begin(), pair_state.end(), state));
}

Eigen::Vector3f MappingPart::Aligned(const Eigen::Vector3d& p) const {
  return (align_scale * (align_R * p) + align_t_mm).cast<float>();
}

void Session::PairsChanged() {
  mapping_.rbf.reset();
  ++mapping_.revision;
}

// The mesh_from_head similarity for drawing: Umeyama (1991) on the assigned pairs when there are
// three or more, else whatever alignment the last Suggest found.
void Session::UpdateAlignment() {
  MappingPart& m = mapping_;
  std::vector<Eigen::Vector3d> src, dst;
  for (const auto& [marker, vertex] : m.correspondences.Pairs())
    if (marker < static_cast<int>(m.neutral_in_head_mm.size()) && Finite(m.neutral_in_head_mm[marker]) &&
        vertex < face_.rest.VertexCount()) {
      src.push_back(m.neutral_in_head_mm[marker]);
      dst.push_back(face_.rest.positions_mm[vertex].cast<double>());
    }
  if (src.size() < 3) return;
  Eigen::Matrix3Xd a(3, src.size()), b(3, dst.size());
  for (size_t i = 0; i < src.size(); ++i) {
    a.col(i) = src[i];
    b.col(i) = dst[i];
  }
  const Eigen::Matrix4d T = Eigen::umeyama(a, b, true);
  const Eigen::Matrix3d sR = T.topLeftCorner<3, 3>();
  const double s = std::cbrt(sR.determinant());
  if (!(s > 0) || !T.allFinite()) return;
  m.align_scale = s;
  m.align_R = sR / s;
  m.align_t_mm = T.topRightCorner<3, 1>();
  m.has_alignment = true;
}

// Takes a new set of markers to map; keeps the assignments of markers whose names stay.
void Session::AdoptMarkers(const std::vector<std::string>& names, const std::vector<bool>& anchors,
                           const std::vector<Eigen::Vector3d>& neutral) {
  MappingPart& m = mapping_;
  const bool same_names = names == m.names;
  const bool same_neutral =
      same_names && neutral.size() == m.neutral_in_head_mm.size() &&
      std::equal(neutral.begin(), neutral.end(), m.neutral_in_head_mm.begin(),
                 [](const auto& a, const auto& b) { return a.isApprox(b, 1e-9) || (!Finite(a) && !Finite(b)); });
  if (same_neutral) return;
  if (!same_names) {
    Correspondences next(names);
    std::vector<PairState> state(names.size(), PairState::kNone);
    for (int i = 0; i < m.correspondences.marker_count(); ++i) {
      const auto v = m.correspondences.VertexOf(i);
      const auto it = std::find(names.begin(), names.end(), m.correspondences.marker_names()[i]);
      if (v && it != names.end()) {
        next.Set(static_cast<int>(it - names.begin()), *v);
        state[it - names.begin()] = m.pair_state[i];
      }
    }
    m.correspondences = std::move(next);
    m.pair_state = std::move(state);
    m.suggested_distance_mm.assign(names.size(), std::nan(""));
  }
  m.names = names;
  m.anchors = anchors;
  m.anchors.resize(names.size(), false);
  m.neutral_in_head_mm = neutral;
  m.neutral_frames.clear();
  m.has_alignment = false;
  UpdateAlignment();
  PairsChanged();
}

JobHandle Session::LoadTake(const std::string& path_or_synth, bool use_carried) {
  const bool synth = path_or_synth == "synth" || path_or_synth == "synthetic";
  const std::string name = synth ? "Synthetic take" : "Load " + fs::path(path_or_synth).filename().string();
  if (synth && !face_.model) return jobs_.Finished(name, "the synthetic take needs the face's muscle rig (Face step)");
  auto take = std::make_shared<MarkerTake>();
  std::shared_ptr<const face::FaceModel> model = face_.model;
  const auto expressions = face_.expressions;
  return jobs_.Submit(
      name,
      [=](JobContext&) {
        *take = synth ? MakeSyntheticTake(*model, expressions) : LoadMarkerTake(path_or_synth, use_carried);
      },
      [this, take] { AdoptTake(take); });
}

JobHandle Session::UseTrackedTake(std::shared_ptr<const TrackedTake> tracked, const std::string& source,
                                  bool use_carried) {
  const std::string name = "Use " + source;
  if (!tracked || tracked->frames.empty()) return jobs_.Finished(name, source + ": no tracked frames");
  auto take = std::make_shared<MarkerTake>();
  return jobs_.Submit(
      name, [=](JobContext&) { *take = MarkerTakeFromTracked(tracked->frames, tracked->names, source, use_carried); },
      [this, take] { AdoptTake(take); });
}

void Session::AdoptTake(std::shared_ptr<const MarkerTake> take) {
  mapping_.take = take;
  mapping_.source = MarkerSource::kTake;
  AdoptMarkers(take->names, take->anchors, take->neutral_in_head_mm);
  ++mapping_.revision;
  log_.Info("marker take: " + std::to_string(take->marker_count()) + " markers, " +
            std::to_string(take->frame_count()) + " frames (" + take->source + ")");
}

void Session::UseMarkerSource(MarkerSource source) {
  if (source == MarkerSource::kLive && !markers_.HasNeutral()) return;
  mapping_.source = source;
  ++mapping_.revision;
  if (source == MarkerSource::kLive)
    AdoptMarkers(markers_.names, markers_.anchors, markers_.neutral_in_head_mm);
  else if (mapping_.take)
    AdoptMarkers(mapping_.take->names, mapping_.take->anchors, mapping_.take->neutral_in_head_mm);
}

Status Session::UseMappingLayout(const std::string& path) {
  try {
    mapping_.layout = path.empty() ? nullptr : std::make_shared<const MarkerLayout>(LoadTrackingLayout(path));
  } catch (const std::exception& e) {
    log_.Error(std::string("marker layout: ") + e.what());
    return {false, e.what()};
  }
  ++mapping_.revision;
  const std::string line = "mapping layout: " + (path.empty() ? std::string("the default 12 markers") : path);
  log_.Info(line);
  return {true, line};
}

JobHandle Session::Suggest() {
  const std::string name = "Auto-suggest correspondences";
  if (mapping_.names.empty()) return jobs_.Finished(name, "no markers to map: load a take or track a neutral");
  if (face_.rest.VertexCount() == 0) return jobs_.Finished(name, "no mesh is loaded");
  auto mesh = std::make_shared<Mesh>(face_.rest);
  const bool is_layout_face = IsDefaultFace(face_.mesh_path);
  const auto names = mapping_.names;
  const auto neutral = mapping_.neutral_in_head_mm;
  auto result = std::make_shared<perform::CorrespondenceSuggestion>();
  const int revision = mapping_.revision;
  std::shared_ptr<const MarkerLayout> chosen = mapping_.layout;
  return jobs_.Submit(
      name,
      [=](JobContext& context) {
        const MarkerLayout layout = chosen ? *chosen : LoadDefaultTrackingLayout();
        const Mesh layout_face =
            is_layout_face ? *mesh : facecap::LoadMesh(perform::DefaultFaceMeshPath(), {MeshUnits::kMillimetres});
        context.progress = 0.4f;
        *result = perform::SuggestFromLayout(layout, names, neutral, *mesh, layout_face, is_layout_face);
      },
      [this, result, revision] {
        MappingPart& m = mapping_;
        if (revision != m.revision) throw Error("the markers changed meanwhile; run it again");
        m.correspondences = result->correspondences;
        for (int i = 0; i < m.correspondences.marker_count(); ++i)
          m.pair_state[i] = m.correspondences.VertexOf(i) ? PairState::kSuggested : PairState::kNone;
        m.suggested_distance_mm = result->distance_mm;
        m.align_scale = result->scale;
        m.align_R = result->R;
        m.align_t_mm = result->t_mm;
        m.has_alignment = true;
        PairsChanged();
        char line[200];
        std::snprintf(line, sizeof(line),
                      "auto-suggest: %d of %d markers proposed, anchor fit %.2f mm RMS, marker-to-vertex %.2f mm "
                      "RMS; accept or fix each",
                      m.correspondences.AssignedCount(), m.correspondences.marker_count(), result->anchor_rms_mm,
                      result->rms_distance_mm);
        log_.Info(line);
      });
}

Status Session::UseCorrespondences(const Correspondences& given, const std::string& where) {
  MappingPart& m = mapping_;
  Correspondences next(m.names);
  for (int i = 0; i < given.marker_count(); ++i) {
    const auto v = given.VertexOf(i);
    const auto it = std::find(m.names.begin(), m.names.end(), given.marker_names()[i]);
    if (v && it != m.names.end()) next.Set(static_cast<int>(it - m.names.begin()), *v);
  }
  if (next.AssignedCount() == 0) {
    const std::string why = where + ": no marker of the correspondences is in the marker file (names differ?)";
    log_.Error(why);
    return {false, why};
  }
  m.correspondences = std::move(next);
  m.pair_state.assign(m.names.size(), PairState::kNone);
  for (int i = 0; i < m.correspondences.marker_count(); ++i)
    if (m.correspondences.VertexOf(i)) m.pair_state[i] = PairState::kAccepted;
  m.has_alignment = false;
  UpdateAlignment();
  PairsChanged();
  const std::string line = "correspondences from " + where + ": " + std::to_string(m.correspondences.AssignedCount()) +
                           " of " + std::to_string(m.names.size()) + " markers paired";
  log_.Info(line);
  return {true, line};
}

void Session::AcceptPair(int marker) {
  if (marker < 0 || marker >= static_cast<int>(mapping_.pair_state.size())) return;
  if (mapping_.pair_state[marker] != PairState::kSuggested) return;
  mapping_.pair_state[marker] = PairState::kAccepted;
  ++mapping_.revision;
}

void Session::AcceptAllPairs() {
  for (auto& s : mapping_.pair_state)
    if (s == PairState::kSuggested) s = PairState::kAccepted;
  ++mapping_.revision;
}

std::optional<int> Session::AssignVertex(int marker, int vertex) {
  MappingPart& m = mapping_;
  if (marker < 0 || marker >= m.correspondences.marker_count() || vertex < 0 || vertex >= face_.rest.VertexCount())
    return std::nullopt;
  const auto previous = m.correspondences.Set(marker, vertex);
  m.pair_state[marker] = PairState::kManual;
  if (previous) m.pair_state[*previous] = PairState::kNone;
  UpdateAlignment();
  PairsChanged();
  return previous;
}

void Session::ClearPair(int marker) {
  if (marker < 0 || marker >= mapping_.correspondences.marker_count()) return;
  mapping_.correspondences.Clear(marker);
  mapping_.pair_state[marker] = PairState::kNone;
  PairsChanged();
}

void Session::ClearAllPairs() {
  mapping_.correspondences.ClearAll();
  mapping_.pair_state.assign(mapping_.names.size(), PairState::kNone);
  PairsChanged();
}

void Session::SetRbfOptions(const perform::RbfOptions& options) {
  mapping_.rbf_options = options;
  mapping_.rbf_options.smoothing = std::max(0.0, mapping_.rbf_options.smoothing);
  PairsChanged();
}

perform::RbfFitSummary Session::FitRbf() {
  MappingPart& m = mapping_;
  try {
    // Twelve-odd centres: a small dense solve, microseconds; done at once rather than on a worker.
    m.rbf = perform::FitMarkerToMeshRbf(m.neutral_in_head_mm, m.correspondences, face_.rest.positions_mm, m.rbf_options,
                                        &m.rbf_summary);
    ++m.revision;
    char line[160];
    std::snprintf(line, sizeof(line), "RBF (%s): %d centres, max residual %.3g mm",
                  perform::RbfKernelName(m.rbf_options.kernel), m.rbf->CentreCount(), m.rbf_summary.final_cost);
    log_.Info(line);
  } catch (const std::exception& e) {
    m.rbf.reset();
    ++m.revision;
    m.rbf_summary = {};
    m.rbf_summary.converged = false;
    m.rbf_summary.message = e.what();
    log_.Error(std::string("RBF fit: ") + e.what());
  }
  return m.rbf_summary;
}

Status Session::SaveSetup(const std::string& path) {
  const MappingPart& m = mapping_;
  // What the setup loaded holds beyond the session's parts (cameras, colour, tracker) is kept.
  perform::SetupFile setup = m.loaded_setup ? *m.loaded_setup : perform::SetupFile{};
  try {
    setup.marker_layout = MarkerLayoutToJson(m.layout ? *m.layout : LoadDefaultTrackingLayout());
    setup.neutral_in_head_mm = m.neutral_in_head_mm;
    setup.mesh_path.clear();
    setup.character_path.clear();
    setup.character_shapes.clear();
    setup.muscle_rig_path.clear();  // the rig in use goes inline
    setup.muscle_rig = nullptr;
    setup.actor_fit = nullptr;
    if (character_.loaded()) {  // recorded as the character (issue 13), not as a mesh
      setup.character_path = fs::absolute(character_.path).string();
      for (const std::string& shape : character_.shape_paths)
        setup.character_shapes.push_back(fs::absolute(shape).string());
    } else if (!IsDefaultFace(face_.mesh_path)) {
      setup.mesh_path = fs::absolute(face_.mesh_path).string();
    }
    if (face_.model) setup.muscle_rig = nlohmann::json::parse(face::MuscleRigToJsonText(face_.model->rig()));
    if (face_.model && face_.model == face_.actor_fit_model) setup.actor_fit = face_.actor_fit;
    setup.correspondences = m.correspondences;
    setup.rbf_options = m.rbf_options;
    setup.rbf = m.rbf;
    setup.ik = ik_.options;
    setup.ik.solver = ik_.solver;
    setup.mode = ik_.mode;
    setup.corrective = ik_.corrective;
    perform::SaveSetup(setup, path);
  } catch (const std::exception& e) {
    log_.Error(std::string("saving the setup: ") + e.what());
    return {false, e.what()};
  }
  const std::string line = "saved the setup to " + path + " (" + std::to_string(m.correspondences.AssignedCount()) +
                           " pairs" + (m.rbf ? ", RBF" : "") + ")";
  log_.Info(line);
  return {true, line};
}

JobHandle Session::LoadSetup(const std::string& path, const SetupLoadOptions& options) {
  const std::string name = "Load setup " + fs::path(path).filename().string();
  MappingPart& m = mapping_;
  std::string mesh, rig, character;
  std::vector<std::string> character_shapes;
  auto setup = std::make_shared<perform::SetupFile>();
  try {
    *setup = perform::LoadSetup(path);
    const auto& names = setup->correspondences.marker_names();
    auto layout = setup->marker_layout.is_null() ? nullptr
                                                 : std::make_shared<const MarkerLayout>(MarkerLayoutFromJson(
                                                       setup->marker_layout, path + ": marker_layout"));
    if (options.onto_loaded_markers) {
      // The markers loaded stay; the setup's neutral (where it has one) and pairs go onto them by name.
      if (m.names.empty()) throw Error(path + ": load the markers before the setup");
      std::vector<Eigen::Vector3d> neutral = m.neutral_in_head_mm;
      if (setup->neutral_in_head_mm.size() == names.size())
        for (size_t i = 0; i < names.size(); ++i) {
          const auto it = std::find(m.names.begin(), m.names.end(), names[i]);
          if (it != m.names.end() && Finite(setup->neutral_in_head_mm[i]))
            neutral[it - m.names.begin()] = setup->neutral_in_head_mm[i];
        }
      AdoptMarkers(m.names, m.anchors, neutral);
      if (setup->correspondences.AssignedCount() > 0) {
        const Status paired = UseCorrespondences(setup->correspondences, path);
        if (!paired.ok) throw Error(paired.message);
      }
    } else {
      if (names.empty()) throw Error(path + ": no correspondences to map");
      std::vector<Eigen::Vector3d> neutral = setup->neutral_in_head_mm;
      if (neutral.size() != names.size()) neutral.assign(names.size(), Eigen::Vector3d::Constant(std::nan("")));
      m.names.clear();  // take the setup's pairs as they are
      AdoptMarkers(names, DefaultLayoutAnchorFlags(names), neutral);
      m.correspondences = setup->correspondences;
      m.pair_state.assign(names.size(), PairState::kNone);
      for (int i = 0; i < m.correspondences.marker_count(); ++i)
        if (m.correspondences.VertexOf(i)) m.pair_state[i] = PairState::kAccepted;
    }
    m.rbf_options = setup->rbf_options;
    UpdateAlignment();
    PairsChanged();
    if (setup->correspondences.AssignedCount() > 0) m.rbf = setup->rbf;  // fitted with these pairs
    m.layout = layout;
    m.loaded_setup = setup;
    SetIkOptions(setup->ik);
    SetDeformMode(setup->mode);
    SetCorrective(setup->corrective);
    mesh = perform::ResolveSetupPath(path, setup->mesh_path);
    rig = perform::ResolveSetupPath(path, setup->muscle_rig_path);
    character = perform::ResolveSetupPath(path, setup->character_path);
    for (const std::string& shape : setup->character_shapes)
      character_shapes.push_back(perform::ResolveSetupPath(path, shape));
    log_.Info("loaded the setup " + path + ": " + std::to_string(m.correspondences.AssignedCount()) + " pairs" +
              (m.rbf ? ", fitted RBF" : ""));
  } catch (const std::exception& e) {
    return jobs_.Finished("loading the setup", e.what());  // logged
  }
  // After the face it names is loaded: its RBF (fitted on that face) and an actor fit come back.
  // An inline rig is used when no rig file is named (a fitted actor's, or the rig as it was saved).
  // A refit (fit-rig) starts from the mesh's own rig, not from the rig an earlier actor fit made.
  const bool fitted_rig = options.refit_actor && !setup->actor_fit.is_null();
  const nlohmann::json inline_rig = rig.empty() && !fitted_rig ? setup->muscle_rig : nlohmann::json();
  auto then = [this, setup, pairs = m.correspondences, from_inline = !inline_rig.is_null()] {
    const Correspondences& now = mapping_.correspondences;
    bool same = now.marker_names() == pairs.marker_names();
    for (int i = 0; same && i < now.marker_count(); ++i) same = now.VertexOf(i) == pairs.VertexOf(i);
    if (same && setup->correspondences.AssignedCount() > 0 && setup->rbf) {
      mapping_.rbf = setup->rbf;
      ++mapping_.revision;
    }
    if (from_inline && !setup->actor_fit.is_null() && face_.model) {
      face_.actor_fit_model = face_.model;
      face_.actor_fit = setup->actor_fit;
    }
  };
  if (!character.empty() && (!character_.loaded() || fs::absolute(character) != fs::absolute(character_.path)))
    return LoadCharacterThen(character, character_shapes, rig, inline_rig, then);
  if ((!mesh.empty() && fs::absolute(mesh) != fs::absolute(face_.mesh_path)) ||
      (character.empty() && face_.rest.VertexCount() == 0))
    return LoadFace(mesh, rig, inline_rig, then);
  return jobs_.Finished(name);
}

}  // namespace facecap::session
