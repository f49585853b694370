#include "app/studio/map_step.h"

#include <imgui.h>
#include <imgui_stdlib.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "app/studio/studio_state.h"
#include "app/studio/widgets.h"

namespace facecap::app {
namespace {

namespace fs = std::filesystem;
using namespace widgets;
using session::MappingPart;
using session::MarkerSource;
using session::PairState;

const Eigen::Vector4f kSelectedColour(1.f, 0.85f, 0.1f, 1.f);
const Eigen::Vector4f kSuggestedColour(1.f, 0.55f, 0.15f, 1.f);
const Eigen::Vector4f kAcceptedColour(0.25f, 0.9f, 0.45f, 1.f);
const Eigen::Vector4f kUnassignedColour(0.75f, 0.78f, 0.85f, 1.f);
constexpr EnumChoice<perform::RbfKernel> kKernels[] = {{perform::RbfKernel::kBiharmonic, "biharmonic  r"},
                                                       {perform::RbfKernel::kTriharmonic, "triharmonic  r^3"},
                                                       {perform::RbfKernel::kThinPlate, "thin plate  r^2 log r"},
                                                       {perform::RbfKernel::kGaussian, "Gaussian"},
                                                       {perform::RbfKernel::kMultiquadric, "multiquadric"}};

Eigen::Vector4f PairColour(const MappingPart& m, int selected, int i) {
  if (i == selected) return kSelectedColour;
  switch (m.pair_state[i]) {
    case PairState::kSuggested: return kSuggestedColour;
    case PairState::kAccepted:
    case PairState::kManual: return kAcceptedColour;
    default: return kUnassignedColour;
  }
}

bool Finite(const Eigen::Vector3d& p) { return p.allFinite(); }

void AssignVertex(Studio& studio, const PickHit& hit) {
  MapStepState& v = studio.map;
  session::Session& session = studio.session;
  const MappingPart& m = session.mapping();
  if (v.selected < 0 || v.selected >= m.correspondences.marker_count()) return;
  const int marker = v.selected;
  const auto previous = session.AssignVertex(marker, hit.vertex);
  const Eigen::Vector3f& at = studio.face.positions_mm[hit.vertex];
  char where[96];
  std::snprintf(where, sizeof where, " at (%.1f, %.1f, %.1f) mm", at.x(), at.y(), at.z());
  studio.log.Info("Map: " + m.names[marker] + " -> vertex " + std::to_string(hit.vertex) + where + " (clicked)");
  if (previous)
    studio.log.Warning("vertex " + std::to_string(hit.vertex) + " belonged to " + m.names[*previous] +
                       "; it is unassigned now");
  // Move on to the next marker that still needs a vertex.
  for (int k = 1; k <= m.correspondences.marker_count(); ++k) {
    const int i = (marker + k) % m.correspondences.marker_count();
    if (!m.correspondences.VertexOf(i) && Finite(m.neutral_in_head_mm[i])) {
      v.selected = i;
      return;
    }
  }
}

void DrawPairsOverlay(Studio& studio, OverlayRenderer& overlay) {
  const MappingPart& m = studio.session.mapping();
  const auto& positions = studio.face.positions_mm;
  for (int i = 0; i < m.correspondences.marker_count(); ++i) {
    const Eigen::Vector4f c = PairColour(m, studio.map.selected, i);
    const auto v = m.correspondences.VertexOf(i);
    const bool vertex_ok = v && *v < static_cast<int>(positions.size());
    const bool selected = i == studio.map.selected;
    if (m.has_alignment && Finite(m.neutral_in_head_mm[i])) {
      const Eigen::Vector3f p = m.Aligned(m.neutral_in_head_mm[i]);
      overlay.Point(p, Eigen::Vector4f(c[0], c[1], c[2], 0.9f), selected ? 13.f : 10.f);
      if (vertex_ok) overlay.Line(p, positions[*v], c);
    }
    if (vertex_ok) overlay.Point(positions[*v], c, selected ? 9.f : 7.f);
  }
}

void DrawPairLabels(Studio& studio, ImDrawList* draw, const ViewportHooks::ToScreen& to_screen) {
  const MappingPart& m = studio.session.mapping();
  if (!studio.map.show_labels) return;
  const auto& positions = studio.face.positions_mm;
  for (int i = 0; i < m.correspondences.marker_count(); ++i) {
    std::optional<Eigen::Vector3f> at;
    const auto v = m.correspondences.VertexOf(i);
    if (m.has_alignment && Finite(m.neutral_in_head_mm[i]))
      at = m.Aligned(m.neutral_in_head_mm[i]);
    else if (v && *v < static_cast<int>(positions.size()))
      at = positions[*v];
    if (!at) continue;
    const auto s = to_screen(*at);
    if (!s) continue;
    const char* name = m.names[i].c_str();
    const ImVec2 size = ImGui::CalcTextSize(name);
    const ImVec2 p(s->x() + 9.f, s->y() - size.y - 4.f);
    draw->AddRectFilled(ImVec2(p.x - 3, p.y - 1), ImVec2(p.x + size.x + 3, p.y + size.y + 1), IM_COL32(20, 22, 28, 190),
                        3.f);
    draw->AddText(p, ImGui::ColorConvertFloat4ToU32(ToImVec(PairColour(m, studio.map.selected, i))), name);
  }
}

void DrawSourceSection(Studio& studio) {
  MapStepState& v = studio.map;
  session::Session& session = studio.session;
  const MappingPart& m = session.mapping();
  Title("Markers");
  const bool live_ok = session.markers().HasNeutral();
  if (ImGui::RadioButton("Marker take", m.source == MarkerSource::kTake)) session.UseMarkerSource(MarkerSource::kTake);
  ImGui::SameLine();
  {
    Disabled off(!live_ok);
    if (ImGui::RadioButton("Track step (live)", m.source == MarkerSource::kLive))
      session.UseMarkerSource(MarkerSource::kLive);
  }
  Tip(live_ok ? "Map the Track step's neutral markers" : "The Track step has not captured a neutral yet");
  if (m.source == MarkerSource::kLive) {
    ImGui::TextDisabled("Track step: %zu markers, neutral captured", session.markers().names.size());
    return;
  }
  const bool loading = v.take_job.running();
  ImGui::SetNextItemWidth(-140);
  const bool enter = ImGui::InputTextWithHint("##take", "markers.csv (facecap track)", &v.take_path_field,
                                              ImGuiInputTextFlags_EnterReturnsTrue);
  ImGui::SameLine();
  {
    Disabled off(loading);
    if ((ImGui::Button("Load") || enter) && !v.take_path_field.empty())
      v.take_job = session.LoadTake(v.take_path_field);
    ImGui::SameLine();
    Disabled no_rig(!loading && !session.face().model);
    if (ImGui::Button("Synthetic")) v.take_job = session.LoadTake("synth");
  }
  Tip("The virtual subject: this face performing the six expressions,\nmarkers on the default layout, no cameras "
      "needed");
  if (m.take) {
    const session::MarkerTake& t = *m.take;
    ImGui::TextDisabled("%s: %d markers, %d frames, %.0f Hz",
                        t.source == "synthetic" ? "synthetic" : fs::path(t.source).filename().string().c_str(),
                        t.marker_count(), t.frame_count(), t.rate_hz);
  } else if (loading) {
    ImGui::TextDisabled("Loading...");
  } else {
    ImGui::TextDisabled("Load a marker file, or try the synthetic take.");
  }
}

void DrawRigSection(Studio& studio) {
  session::Session& session = studio.session;
  if (session.face().model || session.face().mesh_path.empty()) return;
  ImGui::Separator();
  ImGui::TextColored(kWarn, "This mesh has no muscle rig");
  ImGui::TextWrapped("Carry the default rig onto it (landmark pairs + RBF warp); edit the result in the Face step.");
  Disabled off(studio.map.transfer_job.running());
  if (ImGui::Button("Carry the default rig onto this mesh")) studio.map.transfer_job = session.TransferRig();
}

void DrawPairsSection(Studio& studio) {
  MapStepState& v = studio.map;
  session::Session& session = studio.session;
  const MappingPart& m = session.mapping();
  Heading("Correspondences");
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
      ImGui::PushStyleColor(ImGuiCol_Text, ToImVec(PairColour(m, v.selected, i)));
      std::string label = m.names[i] + (m.anchors[i] ? "  (anchor)" : "");
      if (!Finite(m.neutral_in_head_mm[i])) label += "  never seen";
      if (ImGui::Selectable(label.c_str(), v.selected == i, ImGuiSelectableFlags_SpanAllColumns)) v.selected = i;
      ImGui::PopStyleColor();
      ImGui::TableNextColumn();
      const auto vertex = m.correspondences.VertexOf(i);
      if (vertex)
        ImGui::Text("%d", *vertex);
      else
        ImGui::TextDisabled("-");
      ImGui::TableNextColumn();
      if (m.pair_state[i] == PairState::kSuggested && i < static_cast<int>(m.suggested_distance_mm.size()) &&
          std::isfinite(m.suggested_distance_mm[i]))
        ImGui::Text("%.1f", m.suggested_distance_mm[i]);
      ImGui::TableNextColumn();
      if (m.pair_state[i] == PairState::kSuggested) {
        if (ImGui::SmallButton("ok")) accept = i;
        Tip("Accept the proposed vertex");
        ImGui::SameLine();
      }
      if (vertex && ImGui::SmallButton("clear")) clear = i;
      ImGui::PopID();
    }
    ImGui::EndTable();
  }
  if (accept >= 0) session.AcceptPair(accept);
  if (clear >= 0) {
    session.ClearPair(clear);
    v.selected = clear;
  }
  if (v.selected >= 0 && v.selected < static_cast<int>(m.names.size()))
    ImGui::TextColored(ToImVec(kSelectedColour),
                       m.correspondences.VertexOf(v.selected) ? "Click the face to move %s's vertex"
                                                              : "Click the face: the vertex of %s",
                       m.names[v.selected].c_str());
  {
    const bool suggesting = v.suggest_job.running();
    Disabled off(suggesting);
    if (ImGui::Button(suggesting ? "Suggesting..." : "Auto-suggest")) v.suggest_job = session.Suggest();
  }
  Tip("Align the neutral markers to the mesh (similarity on the anchors and the layout's\n"
      "canonical positions), propose the nearest vertex for each; then accept or fix each\n"
      "(select a marker, click the right vertex).");
  ImGui::SameLine();
  {
    Disabled off(m.CountIn(PairState::kSuggested) == 0);
    if (ImGui::Button("Accept all")) session.AcceptAllPairs();
  }
  ImGui::SameLine();
  if (ImGui::Button("Clear all")) {
    session.ClearAllPairs();
    v.selected = 0;
  }
  ImGui::Checkbox("Labels", &v.show_labels);
  ImGui::SameLine();
  ImGui::TextColored(ToImVec(kAcceptedColour), "accepted");
  ImGui::SameLine();
  ImGui::TextColored(ToImVec(kSuggestedColour), "proposed");
  ImGui::SameLine();
  ImGui::TextColored(ToImVec(kUnassignedColour), "none");
}

void DrawRbfSection(Studio& studio) {
  session::Session& session = studio.session;
  const MappingPart& m = session.mapping();
  Heading("RBF mapping");
  perform::RbfOptions options = m.rbf_options;
  ImGui::SetNextItemWidth(170);
  if (EnumCombo("Kernel", &options.kernel, kKernels)) session.SetRbfOptions(options);
  float smoothing = static_cast<float>(options.smoothing);
  ImGui::SetNextItemWidth(170);
  if (ImGui::InputFloat("Smoothing", &smoothing, 0.f, 0.f, "%.4f")) {
    options.smoothing = std::max(0.f, smoothing);
    session.SetRbfOptions(options);
  }
  Tip("0 interpolates the pairs exactly; larger values smooth the map");
  const bool can_fit = m.correspondences.AssignedCount() >= 4;
  {
    Disabled off(!can_fit);
    if (ImGui::Button("Fit RBF")) session.FitRbf();
  }
  if (!can_fit) Tip("Needs at least 4 markers with a vertex");
  ImGui::SameLine();
  if (m.rbf) {
    ImGui::TextColored(ToImVec(kAcceptedColour), "fitted: %d centres, max %.2g mm", m.rbf->CentreCount(),
                       m.rbf_summary.final_cost);
    if (!m.rbf_summary.message.empty()) Tip(m.rbf_summary.message.c_str());
  } else {
    ImGui::TextDisabled("not fitted");
  }
}

void DrawSetupSection(Studio& studio) {
  MapStepState& v = studio.map;
  Heading("Setup file");
  ImGui::SetNextItemWidth(-1);
  ImGui::InputText("##setup", &v.setup_path_field);
  if (ImGui::Button("Save setup")) studio.session.SaveSetup(v.setup_path_field);
  Tip("Markers, neutral, mesh, muscle rig, correspondences, RBF and IK options (JSON, written atomically)");
  ImGui::SameLine();
  Disabled off(v.setup_job.running());
  if (ImGui::Button("Load setup")) v.setup_job = studio.session.LoadSetup(v.setup_path_field);
}

}  // namespace

void TickMapStep(Studio& studio) {
  MapStepState& v = studio.map;
  const MappingPart& m = studio.session.mapping();
  if (v.names != m.names) {  // another set of markers: start with the first
    v.names = m.names;
    v.selected = m.names.empty() ? -1 : 0;
  }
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
