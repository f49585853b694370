#include "app/studio/map_step.h"
#include "facecap/core/assets.h"

#include <imgui.h>
#include <imgui_stdlib.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "app/studio/perform_take.h"
#include "app/studio/studio_state.h"
#include "facecap/core/error.h"
#include "facecap/face/muscle_rig.h"
#include "facecap/perform/face_loading.h"
#include "facecap/perform/layout_on_mesh.h"
#include "facecap/perform/performance_pipeline.h"
#include "facecap/perform/rig_transfer.h"
#include "facecap/perform/setup_file.h"
#include "facecap/tracking/marker_layout.h"

namespace facecap::app {
namespace {

namespace fs = std::filesystem;
using perform::Correspondences;

const ImVec4 kHeading(0.6f, 0.8f, 1.f, 1.f);
const Eigen::Vector4f kSelectedColour(1.f, 0.85f, 0.1f, 1.f);
const Eigen::Vector4f kSuggestedColour(1.f, 0.55f, 0.15f, 1.f);
const Eigen::Vector4f kAcceptedColour(0.25f, 0.9f, 0.45f, 1.f);
const Eigen::Vector4f kUnassignedColour(0.75f, 0.78f, 0.85f, 1.f);
const char* kKernelNames[] = {"biharmonic  r", "triharmonic  r^3", "thin plate  r^2 log r", "Gaussian", "multiquadric"};

ImVec4 ToImVec(const Eigen::Vector4f& c) { return ImVec4(c[0], c[1], c[2], c[3]); }

Eigen::Vector4f PairColour(const MapStepState& m, int i) {
  if (i == m.selected) return kSelectedColour;
  switch (m.pair_state[i]) {
    case PairState::kSuggested: return kSuggestedColour;
    case PairState::kAccepted:
    case PairState::kManual: return kAcceptedColour;
    default: return kUnassignedColour;
  }
}

bool Finite(const Eigen::Vector3d& p) { return p.allFinite(); }

// Something about the pairs changed: the RBF no longer matches them.
void PairsChanged(MapStepState& m) {
  m.rbf.reset();
  ++m.revision;
}

// The mesh_from_head similarity for drawing: Umeyama (1991) on the assigned pairs when there are
// three or more, else whatever alignment the last auto-suggest found.
void UpdateAlignment(Studio& studio) {
  MapStepState& m = studio.map;
  std::vector<Eigen::Vector3d> src, dst;
  for (const auto& [marker, vertex] : m.correspondences.Pairs())
    if (Finite(m.neutral_in_head_mm[marker]) && vertex < studio.face.rest.VertexCount()) {
      src.push_back(m.neutral_in_head_mm[marker]);
      dst.push_back(studio.face.rest.positions_mm[vertex].cast<double>());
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
void AdoptMarkers(Studio& studio, const std::vector<std::string>& names, const std::vector<bool>& anchors,
                  const std::vector<Eigen::Vector3d>& neutral) {
  MapStepState& m = studio.map;
  const bool same_names = names == m.names;
  const bool same_neutral = same_names && neutral.size() == m.neutral_in_head_mm.size() &&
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
    m.selected = names.empty() ? -1 : 0;
  }
  m.names = names;
  m.anchors = anchors;
  m.anchors.resize(names.size(), false);
  m.neutral_in_head_mm = neutral;
  m.has_alignment = false;
  UpdateAlignment(studio);
  PairsChanged(m);
}

void UseTake(Studio& studio) {
  if (!studio.map.take) return;
  const MarkerTake& t = *studio.map.take;
  AdoptMarkers(studio, t.names, t.anchors, t.neutral_in_head_mm);
}

void SubmitSuggest(Studio& studio) {
  MapStepState& m = studio.map;
  if (m.names.empty() || studio.face.rest.VertexCount() == 0) return;
  m.suggesting = true;
  auto mesh = std::make_shared<Mesh>(studio.face.rest);
  const bool is_layout_face = fs::path(studio.face.path).filename() == "default_face.obj";
  const auto names = m.names;
  const auto neutral = m.neutral_in_head_mm;
  auto result = std::make_shared<perform::CorrespondenceSuggestion>();
  const int revision = m.revision;
  studio.jobs.Submit(
      "Auto-suggest correspondences",
      [=](JobContext& context) {
        const MarkerLayout layout = LoadDefaultTrackingLayout();
        const Mesh layout_face =
            is_layout_face ? *mesh : LoadMesh(perform::DefaultFaceMeshPath(), {MeshUnits::kMillimetres});
        context.progress = 0.4f;
        *result = perform::SuggestFromLayout(layout, names, neutral, *mesh, layout_face, is_layout_face);
      },
      [&studio, result, revision] {
        MapStepState& s = studio.map;
        s.suggesting = false;
        if (revision != s.revision) {
          studio.log.Warning("auto-suggest: the markers changed meanwhile; run it again");
          return;
        }
        s.correspondences = result->correspondences;
        for (int i = 0; i < s.correspondences.marker_count(); ++i)
          s.pair_state[i] = s.correspondences.VertexOf(i) ? PairState::kSuggested : PairState::kNone;
        s.suggested_distance_mm = result->distance_mm;
        s.align_scale = result->scale;
        s.align_R = result->R;
        s.align_t_mm = result->t_mm;
        s.has_alignment = true;
        PairsChanged(s);
        char line[200];
        std::snprintf(line, sizeof(line),
                      "auto-suggest: %d of %d markers proposed, anchor fit %.2f mm RMS, marker-to-vertex %.2f mm RMS; "
                      "accept or fix each",
                      s.correspondences.AssignedCount(), s.correspondences.marker_count(), result->anchor_rms_mm,
                      result->rms_distance_mm);
        studio.log.Info(line);
      });
}

void FitRbf(Studio& studio) {
  MapStepState& m = studio.map;
  perform::RbfOptions options;
  options.kernel = static_cast<perform::RbfKernel>(m.kernel);
  options.smoothing = m.smoothing;
  try {
    // Twelve-odd centres: a small dense solve, microseconds; done here rather than on a worker.
    m.rbf = perform::FitMarkerToMeshRbf(m.neutral_in_head_mm, m.correspondences, studio.face.rest.positions_mm,
                                        options, &m.rbf_summary);
    ++m.revision;
    char line[160];
    std::snprintf(line, sizeof(line), "RBF (%s): %d centres, max residual %.3g mm", perform::RbfKernelName(options.kernel),
                  m.rbf->CentreCount(), m.rbf_summary.final_cost);
    studio.log.Info(line);
  } catch (const std::exception& e) {
    m.rbf.reset();
    studio.log.Error(std::string("RBF fit: ") + e.what());
  }
}

void AcceptAll(MapStepState& m) {
  for (auto& s : m.pair_state)
    if (s == PairState::kSuggested) s = PairState::kAccepted;
}

void AssignVertex(Studio& studio, const PickHit& hit) {
  MapStepState& m = studio.map;
  if (m.selected < 0 || m.selected >= m.correspondences.marker_count()) return;
  const int marker = m.selected;
  const auto previous = m.correspondences.Set(marker, hit.vertex);
  m.pair_state[marker] = PairState::kManual;
  const Eigen::Vector3f& at = studio.face.positions_mm[hit.vertex];
  char where[96];
  std::snprintf(where, sizeof where, " at (%.1f, %.1f, %.1f) mm", at.x(), at.y(), at.z());
  studio.log.Info("Map: " + m.names[marker] + " -> vertex " + std::to_string(hit.vertex) + where + " (clicked)");
  if (previous) {
    m.pair_state[*previous] = PairState::kNone;
    studio.log.Warning("vertex " + std::to_string(hit.vertex) + " belonged to " + m.names[*previous] +
                       "; it is unassigned now");
  }
  UpdateAlignment(studio);
  PairsChanged(m);
  // Move on to the next marker that still needs a vertex.
  for (int k = 1; k <= m.correspondences.marker_count(); ++k) {
    const int i = (marker + k) % m.correspondences.marker_count();
    if (!m.correspondences.VertexOf(i) && Finite(m.neutral_in_head_mm[i])) {
      m.selected = i;
      return;
    }
  }
}

Eigen::Vector3f Aligned(const MapStepState& m, const Eigen::Vector3d& p) {
  return (m.align_scale * (m.align_R * p) + m.align_t_mm).cast<float>();
}

void DrawPairsOverlay(Studio& studio, OverlayRenderer& overlay) {
  const MapStepState& m = studio.map;
  const auto& positions = studio.face.positions_mm;
  for (int i = 0; i < m.correspondences.marker_count(); ++i) {
    const Eigen::Vector4f c = PairColour(m, i);
    const auto v = m.correspondences.VertexOf(i);
    const bool vertex_ok = v && *v < static_cast<int>(positions.size());
    if (m.has_alignment && Finite(m.neutral_in_head_mm[i])) {
      const Eigen::Vector3f p = Aligned(m, m.neutral_in_head_mm[i]);
      overlay.Point(p, Eigen::Vector4f(c[0], c[1], c[2], 0.9f), i == m.selected ? 13.f : 10.f);
      if (vertex_ok) overlay.Line(p, positions[*v], c);
    }
    if (vertex_ok) overlay.Point(positions[*v], c, i == m.selected ? 9.f : 7.f);
  }
}

void DrawPairLabels(Studio& studio, ImDrawList* draw, const ViewportHooks::ToScreen& to_screen) {
  const MapStepState& m = studio.map;
  if (!m.show_labels) return;
  const auto& positions = studio.face.positions_mm;
  for (int i = 0; i < m.correspondences.marker_count(); ++i) {
    std::optional<Eigen::Vector3f> at;
    const auto v = m.correspondences.VertexOf(i);
    if (m.has_alignment && Finite(m.neutral_in_head_mm[i])) at = Aligned(m, m.neutral_in_head_mm[i]);
    else if (v && *v < static_cast<int>(positions.size())) at = positions[*v];
    if (!at) continue;
    const auto s = to_screen(*at);
    if (!s) continue;
    const char* name = m.names[i].c_str();
    const ImVec2 size = ImGui::CalcTextSize(name);
    const ImVec2 p(s->x() + 9.f, s->y() - size.y - 4.f);
    draw->AddRectFilled(ImVec2(p.x - 3, p.y - 1), ImVec2(p.x + size.x + 3, p.y + size.y + 1), IM_COL32(20, 22, 28, 190), 3.f);
    draw->AddText(p, ImGui::ColorConvertFloat4ToU32(ToImVec(PairColour(m, i))), name);
  }
}

// Carries the default rig onto a mesh that has none (rig_transfer.h) and hands it to the Face step.
void SubmitTransferRig(Studio& studio) {
  MapStepState& m = studio.map;
  m.transferring_rig = true;
  auto target = std::make_shared<Mesh>(studio.face.rest);
  const std::string mesh_path = studio.face.path;
  auto model = std::make_shared<std::shared_ptr<face::FaceModel>>();
  auto expressions = std::make_shared<std::vector<face::Expression>>();
  auto pairs = std::make_shared<perform::LandmarkPairs>();
  studio.jobs.Submit(
      "Carry the default rig onto " + fs::path(mesh_path).filename().string(),
      [=](JobContext& context) {
        const face::MuscleRig rig = face::LoadMuscleRig(perform::DefaultRigPath());
        const Mesh source = LoadMesh(perform::DefaultFaceMeshPath(), {MeshUnits::kMillimetres});
        context.progress = 0.2f;
        const face::MuscleRig carried = perform::TransferRigToMesh(rig, source, *target, pairs.get());
        context.progress = 0.7f;
        *model = std::make_shared<face::FaceModel>(*target, carried);
        *expressions = face::LoadExpressions(AssetPath("expressions/universal.json"));
      },
      [&studio, model, expressions, pairs, mesh_path] {
        studio.map.transferring_rig = false;
        if (studio.face.path != mesh_path) return;
        FaceStepState& f = studio.face_step;
        f.model = *model;
        f.model_mesh_path = mesh_path;
        f.rig_path = RigPathForMesh(mesh_path);
        f.expressions = *expressions;
        f.dofs = f.model->RestDofs();
        f.dofs_dirty = true;
        f.rig_edited = true;  // not saved yet: the Face step's editor offers "Save rig"
        studio.log.Info("carried the default rig onto " + fs::path(mesh_path).filename().string() + " (" +
                        std::to_string(pairs->source_mm.size()) + " landmark pairs, scale " +
                        std::to_string(pairs->scale).substr(0, 5) + "); edit it in the Face step");
      });
}

void SaveSetupFile(Studio& studio) {
  const MapStepState& m = studio.map;
  perform::SetupFile setup;
  try {
    setup.marker_layout = MarkerLayoutToJson(LoadDefaultTrackingLayout());
    setup.neutral_in_head_mm = m.neutral_in_head_mm;
    if (fs::path(studio.face.path).filename() != "default_face.obj") setup.mesh_path = fs::absolute(studio.face.path).string();
    if (studio.face_step.model)
      setup.muscle_rig = nlohmann::json::parse(face::MuscleRigToJsonText(studio.face_step.model->rig()));
    setup.correspondences = m.correspondences;
    setup.rbf_options.kernel = static_cast<perform::RbfKernel>(m.kernel);
    setup.rbf_options.smoothing = m.smoothing;
    setup.rbf = m.rbf;
    setup.ik.solver = studio.perform.solver == 1 ? perform::IkSolverKind::kJacobianTranspose
                                                 : perform::IkSolverKind::kDampedLeastSquares;
    setup.mode = studio.perform.physical ? perform::DeformMode::kPhysical : perform::DeformMode::kGeometric;
    perform::SaveSetup(setup, m.setup_path_field);
    studio.log.Info("saved the setup to " + m.setup_path_field + " (" + std::to_string(m.correspondences.AssignedCount()) +
                    " pairs" + (m.rbf ? ", RBF" : "") + ")");
  } catch (const std::exception& e) {
    studio.log.Error(std::string("saving the setup: ") + e.what());
  }
}

void LoadSetupFile(Studio& studio) {
  MapStepState& m = studio.map;
  try {
    const perform::SetupFile setup = perform::LoadSetup(m.setup_path_field);
    const auto& names = setup.correspondences.marker_names();
    if (names.empty()) throw Error(m.setup_path_field + ": no correspondences to map");
    std::vector<Eigen::Vector3d> neutral = setup.neutral_in_head_mm;
    if (neutral.size() != names.size()) neutral.assign(names.size(), Eigen::Vector3d::Constant(std::nan("")));
    const std::vector<bool> anchors = DefaultLayoutAnchorFlags(names);
    m.names.clear();  // take the setup's pairs as they are
    AdoptMarkers(studio, names, anchors, neutral);
    m.correspondences = setup.correspondences;
    m.pair_state.assign(names.size(), PairState::kNone);
    for (int i = 0; i < m.correspondences.marker_count(); ++i)
      if (m.correspondences.VertexOf(i)) m.pair_state[i] = PairState::kAccepted;
    m.kernel = static_cast<int>(setup.rbf_options.kernel);
    m.smoothing = static_cast<float>(setup.rbf_options.smoothing);
    UpdateAlignment(studio);
    PairsChanged(m);
    m.rbf = setup.rbf;
    studio.perform.solver = setup.ik.solver == perform::IkSolverKind::kJacobianTranspose ? 1 : 0;
    studio.perform.physical = setup.mode == perform::DeformMode::kPhysical;
    const std::string mesh = perform::ResolveSetupPath(m.setup_path_field, setup.mesh_path);
    if (!mesh.empty() && fs::absolute(mesh) != fs::absolute(studio.face.path)) SubmitLoadMesh(studio, mesh);
    studio.log.Info("loaded the setup " + m.setup_path_field + ": " + std::to_string(m.correspondences.AssignedCount()) +
                    " pairs" + (m.rbf ? ", fitted RBF" : ""));
  } catch (const std::exception& e) {
    studio.log.Error(std::string("loading the setup: ") + e.what());
  }
}

void DrawSourceSection(Studio& studio) {
  MapStepState& m = studio.map;
  ImGui::TextColored(kHeading, "Markers");
  const bool live_ok = studio.markers.HasNeutral();
  if (ImGui::RadioButton("Marker take", m.source == MarkerSource::kTake)) {
    m.source = MarkerSource::kTake;
    UseTake(studio);
  }
  ImGui::SameLine();
  if (!live_ok) ImGui::BeginDisabled();
  if (ImGui::RadioButton("Track step (live)", m.source == MarkerSource::kLive)) m.source = MarkerSource::kLive;
  if (!live_ok) ImGui::EndDisabled();
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
    ImGui::SetTooltip(live_ok ? "Map the Track step's neutral markers" : "The Track step has not captured a neutral yet");
  if (m.source == MarkerSource::kTake) {
    ImGui::SetNextItemWidth(-140);
    const bool enter = ImGui::InputTextWithHint("##take", "markers.csv (facecap track)", &m.take_path_field,
                                                ImGuiInputTextFlags_EnterReturnsTrue);
    ImGui::SameLine();
    if (m.loading_take) ImGui::BeginDisabled();
    if ((ImGui::Button("Load") || enter) && !m.take_path_field.empty()) SubmitLoadTake(studio, m.take_path_field);
    ImGui::SameLine();
    const bool can_synth = studio.face_step.model != nullptr && !m.loading_take;
    if (!can_synth && !m.loading_take) ImGui::BeginDisabled();
    if (ImGui::Button("Synthetic")) SubmitLoadTake(studio, "synth");
    if (!can_synth && !m.loading_take) ImGui::EndDisabled();
    if (m.loading_take) ImGui::EndDisabled();
    if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
      ImGui::SetTooltip("The virtual subject: this face performing the six expressions,\nmarkers on the default layout, no cameras needed");
    if (m.take) {
      const MarkerTake& t = *m.take;
      ImGui::TextDisabled("%s: %d markers, %d frames, %.0f Hz",
                          t.source == "synthetic" ? "synthetic" : fs::path(t.source).filename().string().c_str(),
                          t.marker_count(), t.frame_count(), t.rate_hz);
    } else if (m.loading_take) {
      ImGui::TextDisabled("Loading...");
    } else {
      ImGui::TextDisabled("Load a marker file, or try the synthetic take.");
    }
  } else {
    ImGui::TextDisabled("Track step: %zu markers, neutral captured", studio.markers.names.size());
  }
}

void DrawRigSection(Studio& studio) {
  const FaceStepState& f = studio.face_step;
  if (f.model || f.building || studio.face.path.empty()) return;
  ImGui::Separator();
  ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "This mesh has no muscle rig");
  ImGui::TextWrapped("Carry the default rig onto it (landmark pairs + RBF warp); edit the result in the Face step.");
  if (studio.map.transferring_rig) ImGui::BeginDisabled();
  if (ImGui::Button("Carry the default rig onto this mesh")) SubmitTransferRig(studio);
  if (studio.map.transferring_rig) ImGui::EndDisabled();
}

void DrawPairsSection(Studio& studio) {
  MapStepState& m = studio.map;
  ImGui::Separator();
  ImGui::TextColored(kHeading, "Correspondences");
  ImGui::SameLine();
  ImGui::TextDisabled("%d / %d", m.correspondences.AssignedCount(), m.correspondences.marker_count());
  if (m.names.empty()) {
    ImGui::TextDisabled("No markers yet.");
    return;
  }
  const float rows_h = std::min(ImGui::GetTextLineHeightWithSpacing() * (m.correspondences.marker_count() + 1.6f),
                                ImGui::GetContentRegionAvail().y * 0.45f);
  int accept = -1, clear = -1;
  if (ImGui::BeginTable("pairs", 4, ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerH | ImGuiTableFlags_ScrollY,
                        ImVec2(0, rows_h))) {
    ImGui::TableSetupScrollFreeze(0, 1);
    ImGui::TableSetupColumn("Marker", ImGuiTableColumnFlags_WidthStretch);
    ImGui::TableSetupColumn("Vertex", ImGuiTableColumnFlags_WidthFixed, 48);
    ImGui::TableSetupColumn("mm", ImGuiTableColumnFlags_WidthFixed, 34);
    ImGui::TableSetupColumn("", ImGuiTableColumnFlags_WidthFixed, 64);
    ImGui::TableHeadersRow();
    for (int i = 0; i < m.correspondences.marker_count(); ++i) {
      ImGui::PushID(i);
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      const Eigen::Vector4f c = PairColour(m, i);
      ImGui::PushStyleColor(ImGuiCol_Text, ToImVec(c));
      std::string label = m.names[i] + (m.anchors[i] ? "  (anchor)" : "");
      if (!Finite(m.neutral_in_head_mm[i])) label += "  never seen";
      if (ImGui::Selectable(label.c_str(), m.selected == i, ImGuiSelectableFlags_SpanAllColumns)) m.selected = i;
      ImGui::PopStyleColor();
      ImGui::TableNextColumn();
      const auto v = m.correspondences.VertexOf(i);
      if (v) ImGui::Text("%d", *v);
      else ImGui::TextDisabled("-");
      ImGui::TableNextColumn();
      if (m.pair_state[i] == PairState::kSuggested && i < static_cast<int>(m.suggested_distance_mm.size()) &&
          std::isfinite(m.suggested_distance_mm[i]))
        ImGui::Text("%.1f", m.suggested_distance_mm[i]);
      ImGui::TableNextColumn();
      if (m.pair_state[i] == PairState::kSuggested) {
        if (ImGui::SmallButton("ok")) accept = i;
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("Accept the proposed vertex");
        ImGui::SameLine();
      }
      if (v && ImGui::SmallButton("clear")) clear = i;
      ImGui::PopID();
    }
    ImGui::EndTable();
  }
  if (accept >= 0) m.pair_state[accept] = PairState::kAccepted;
  if (clear >= 0) {
    m.correspondences.Clear(clear);
    m.pair_state[clear] = PairState::kNone;
    m.selected = clear;
    PairsChanged(m);
  }
  if (m.selected >= 0 && m.selected < static_cast<int>(m.names.size()))
    ImGui::TextColored(ToImVec(kSelectedColour), m.correspondences.VertexOf(m.selected) ? "Click the face to move %s's vertex"
                                                                                        : "Click the face: the vertex of %s",
                       m.names[m.selected].c_str());

  if (m.suggesting) ImGui::BeginDisabled();
  if (ImGui::Button(m.suggesting ? "Suggesting..." : "Auto-suggest")) SubmitSuggest(studio);
  if (m.suggesting) ImGui::EndDisabled();
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
    ImGui::SetTooltip("Align the neutral markers to the mesh (similarity on the anchors and the layout's\n"
                      "canonical positions), propose the nearest vertex for each; then accept or fix each\n"
                      "(select a marker, click the right vertex).");
  ImGui::SameLine();
  int suggested = 0;
  for (auto s : m.pair_state) suggested += s == PairState::kSuggested;
  if (suggested == 0) ImGui::BeginDisabled();
  if (ImGui::Button("Accept all")) AcceptAll(m);
  if (suggested == 0) ImGui::EndDisabled();
  ImGui::SameLine();
  if (ImGui::Button("Clear all")) {
    m.correspondences.ClearAll();
    m.pair_state.assign(m.names.size(), PairState::kNone);
    m.selected = 0;
    PairsChanged(m);
  }
  ImGui::Checkbox("Labels", &m.show_labels);
  ImGui::SameLine();
  ImGui::TextColored(ToImVec(kAcceptedColour), "accepted");
  ImGui::SameLine();
  ImGui::TextColored(ToImVec(kSuggestedColour), "proposed");
  ImGui::SameLine();
  ImGui::TextColored(ToImVec(kUnassignedColour), "none");
}

void DrawRbfSection(Studio& studio) {
  MapStepState& m = studio.map;
  ImGui::Separator();
  ImGui::TextColored(kHeading, "RBF mapping");
  ImGui::SetNextItemWidth(170);
  if (ImGui::Combo("Kernel", &m.kernel, kKernelNames, 5)) m.rbf.reset();
  ImGui::SetNextItemWidth(170);
  if (ImGui::InputFloat("Smoothing", &m.smoothing, 0.f, 0.f, "%.4f")) {
    m.smoothing = std::max(0.f, m.smoothing);
    m.rbf.reset();
  }
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("0 interpolates the pairs exactly; larger values smooth the map");
  const bool can_fit = m.correspondences.AssignedCount() >= 4;
  if (!can_fit) ImGui::BeginDisabled();
  if (ImGui::Button("Fit RBF")) FitRbf(studio);
  if (!can_fit) ImGui::EndDisabled();
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled) && !can_fit)
    ImGui::SetTooltip("Needs at least 4 markers with a vertex");
  ImGui::SameLine();
  if (m.rbf) {
    ImGui::TextColored(ToImVec(kAcceptedColour), "fitted: %d centres, max %.2g mm", m.rbf->CentreCount(),
                       m.rbf_summary.final_cost);
    if (!m.rbf_summary.message.empty() && ImGui::IsItemHovered()) ImGui::SetTooltip("%s", m.rbf_summary.message.c_str());
  } else {
    ImGui::TextDisabled("not fitted");
  }
}

void DrawSetupSection(Studio& studio) {
  MapStepState& m = studio.map;
  ImGui::Separator();
  ImGui::TextColored(kHeading, "Setup file");
  ImGui::SetNextItemWidth(-1);
  ImGui::InputText("##setup", &m.setup_path_field);
  if (ImGui::Button("Save setup")) SaveSetupFile(studio);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("Markers, neutral, mesh, muscle rig, correspondences, RBF and IK options (JSON, written atomically)");
  ImGui::SameLine();
  if (ImGui::Button("Load setup")) LoadSetupFile(studio);
}

}  // namespace

void SubmitLoadTake(Studio& studio, const std::string& path_or_synth) {
  MapStepState& m = studio.map;
  auto take = std::make_shared<MarkerTake>();
  std::shared_ptr<const face::FaceModel> model = studio.face_step.model;
  const auto expressions = studio.face_step.expressions;
  const bool synth = path_or_synth == "synth" || path_or_synth == "synthetic";
  if (synth && !model) {
    studio.log.Error("the synthetic take needs the face's muscle rig (Face step)");
    return;
  }
  m.loading_take = true;
  studio.jobs.Submit(
      synth ? "Synthetic take" : "Load " + fs::path(path_or_synth).filename().string(),
      [=](JobContext&) { *take = synth ? MakeSyntheticTake(*model, expressions) : LoadMarkerTake(path_or_synth); },
      [&studio, take] {
        MapStepState& s = studio.map;
        s.loading_take = false;
        s.take = take;
        s.source = MarkerSource::kTake;
        UseTake(studio);
        studio.log.Info("marker take: " + std::to_string(take->marker_count()) + " markers, " +
                        std::to_string(take->frame_count()) + " frames (" + take->source + ")");
      });
}

bool MapReady(const Studio& studio) {
  return studio.map.rbf.has_value() && studio.map.correspondences.AssignedCount() >= 4;
}

bool MapBusy(const Studio& studio) {
  const MapStepState& m = studio.map;
  if (m.auto_await_live && m.names.empty()) return false;  // live: the screenshot does not wait for a neutral
  return m.auto_setup || !m.pending_take.empty() || !m.pending_setup.empty() || m.loading_take || m.suggesting || m.transferring_rig;
}

void TickMapStep(Studio& studio) {
  MapStepState& m = studio.map;
  if (m.loading_take && !studio.jobs.Busy()) m.loading_take = false;  // the job failed (logged)
  if (m.suggesting && !studio.jobs.Busy()) m.suggesting = false;
  if (m.transferring_rig && !studio.jobs.Busy()) m.transferring_rig = false;
  if (!m.pending_take.empty() && studio.face_step.model && !m.loading_take) {
    SubmitLoadTake(studio, m.pending_take);
    m.pending_take.clear();
  }
  if (!m.pending_setup.empty() && m.pending_take.empty() && !m.loading_take && studio.face_step.model &&
      !studio.jobs.Busy()) {
    m.setup_path_field = m.pending_setup;
    m.pending_setup.clear();
    LoadSetupFile(studio);
  }
  // The Track step's first neutral: map it when no take is loaded (the user can switch back).
  if (m.source == MarkerSource::kTake && !m.take && !m.loading_take && m.pending_take.empty() &&
      studio.markers.HasNeutral() && m.names.empty()) {
    m.source = MarkerSource::kLive;
    studio.log.Info("Map: using the Track step's neutral markers (live)");
  }
  if (m.source == MarkerSource::kLive && studio.markers.HasNeutral())
    AdoptMarkers(studio, studio.markers.names, studio.markers.anchors, studio.markers.neutral_in_head_mm);
  // Start-up automation: carry the default rig onto a mesh without one, then once a take and the
  // rig exist, suggest, accept all and fit.
  if (m.auto_setup && !m.auto_transfer_tried && !studio.face_step.model && !studio.face_step.building &&
      !m.transferring_rig && !studio.face.path.empty() && studio.face_step.model_mesh_path == studio.face.path &&
      !studio.jobs.Busy()) {
    m.auto_transfer_tried = true;
    SubmitTransferRig(studio);
  }
  // Start-up automation: once a take and the rig exist, suggest, accept all and fit.
  if (m.auto_setup && !m.loading_take && !m.suggesting && !m.names.empty() && studio.face_step.model) {
    int suggested = 0;
    for (auto s : m.pair_state) suggested += s == PairState::kSuggested;
    if (m.correspondences.AssignedCount() == 0) {
      SubmitSuggest(studio);
    } else {
      if (suggested > 0) AcceptAll(m);
      if (!m.rbf) FitRbf(studio);
      m.auto_setup = false;
    }
  }
  if (m.auto_setup && m.pending_take.empty() && !m.loading_take && !m.transferring_rig && !studio.jobs.Busy() &&
      m.names.empty() && !m.auto_await_live && (studio.face_step.model || m.auto_transfer_tried))
    m.auto_setup = false;  // nothing to set up (the take failed to load: logged)
}

void DrawMapStep(Studio& studio) {
  DrawSourceSection(studio);
  DrawRigSection(studio);
  DrawPairsSection(studio);
  DrawRbfSection(studio);
  DrawSetupSection(studio);
  studio.viewport_hooks.overlay = [&studio](OverlayRenderer& overlay) { DrawPairsOverlay(studio, overlay); };
  studio.viewport_hooks.labels = [&studio](ImDrawList* draw, const ViewportHooks::ToScreen& to_screen) {
    DrawPairLabels(studio, draw, to_screen);
  };
  studio.viewport_hooks.picked = [&studio](const PickHit& hit) { AssignVertex(studio, hit); };
}

}  // namespace facecap::app
