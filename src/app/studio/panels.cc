// The studio's panels: the menu bar, the workflow column (steps), the log strip, the error modal.
#include <imgui.h>
#include <imgui_stdlib.h>

#include <filesystem>

#include "app/studio/studio_state.h"
#include "app/studio/widgets.h"
#include "facecap/core/error.h"

namespace facecap::app {
namespace {

using namespace widgets;
constexpr EnumChoice<MeshUnits> kMeshUnitsChoices[] = {{MeshUnits::kAuto, "auto"},
                                                       {MeshUnits::kMillimetres, "mm"},
                                                       {MeshUnits::kCentimetres, "cm"},
                                                       {MeshUnits::kMetres, "m"}};

}  // namespace

void SubmitLoadMesh(Studio& studio, const std::string& path) {
  MeshLoadOptions options;
  options.units = studio.units;
  options.extra_scale = studio.extra_scale;
  if (session::IsCharacterPath(path))  // a character with its own blendshapes (a .glb, or an OBJ + shapes)
    studio.session.LoadCharacter(path);
  else
    studio.session.LoadMesh(path, options);
}

void DrawMeshSection(Studio& studio) {
  ImGui::TextWrapped("Mesh (OBJ, PLY, OFF, STL) or a character (.glb with blendshapes), or drop a file on the window");
  Tip("A character's own named blendshapes are solved from the markers every frame, streamed by name and "
      "exported; an OBJ with a '<name>_shapes' folder beside it opens as a character too");
  ImGui::SetNextItemWidth(-60);
  const bool enter = ImGui::InputText("##mesh_path", &studio.mesh_path_field, ImGuiInputTextFlags_EnterReturnsTrue);
  ImGui::SameLine();
  if (ImGui::Button("Open") || enter) SubmitLoadMesh(studio, studio.mesh_path_field);
  ImGui::SetNextItemWidth(90);
  EnumCombo("Units", &studio.units, kMeshUnitsChoices);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(90);
  ImGui::InputFloat("Scale", &studio.extra_scale, 0, 0, "%.3f");
  if (studio.extra_scale <= 0.f) studio.extra_scale = 1.f;
  const session::FacePart& f = studio.session.face();
  if (!f.mesh_path.empty()) {
    const Eigen::Vector3f s = f.report.bounds_mm.Size();
    ImGui::TextDisabled("%s", std::filesystem::path(f.mesh_path).filename().string().c_str());
    ImGui::Text("%d vertices, %d triangles", f.rest.VertexCount(), f.rest.TriangleCount());
    ImGui::Text("units %s (x%.0f), %.0f x %.0f x %.0f mm", MeshUnitsName(f.report.units_detected), f.report.scale_to_mm,
                s.x(), s.y(), s.z());
    if (const session::CharacterPart& c = studio.session.character(); c.loaded()) {
      int arkit = 0;
      for (const std::string& n : c.character->target_names) arkit += perform::ArkitChannelIndex(n).has_value();
      ImGui::TextColored(kGood, "character: %zu blendshapes (%d ARKit-named)", c.character->target_names.size(), arkit);
      std::string names;
      for (const std::string& n : c.character->target_names) names += (names.empty() ? "" : ", ") + n;
      Tip(names.c_str());
    } else if (ImGui::Button("Reload with these units")) {
      SubmitLoadMesh(studio, f.mesh_path);
    }
  }
}

CentralView CentralViewFor(Step step) {
  switch (step) {
    case Step::kCapture:
    case Step::kCalibrate: return CentralView::kCameras;
    case Step::kTrack: return CentralView::kCamerasAndViewport;
    default: return CentralView::kViewport;
  }
}

void DrawActiveStep(Studio& studio) {
  switch (studio.step) {
    case Step::kCapture: DrawCaptureStep(studio); break;
    case Step::kCalibrate: DrawCalibrateStep(studio); break;
    case Step::kTrack: DrawTrackStep(studio); break;
    case Step::kFace: DrawFaceStep(studio); break;
    case Step::kMap: DrawMapStep(studio); break;
    case Step::kPerform: DrawPerformStep(studio); break;
    case Step::kExport: DrawExportStep(studio); break;
  }
}

void TickSteps(Studio& studio) {
  if (UpdateFaceDisplay(studio.face, studio.session)) {  // a new mesh: frame it
    const session::FacePart& f = studio.session.face();
    studio.view.picked_vertex.reset();
    studio.view.camera.Frame(f.report.bounds_mm);
    studio.mesh_path_field = f.mesh_path;
    if (const std::string error = studio.recent.Add(f.mesh_path); !error.empty()) studio.log.Warning(error);
  }
  TickCaptureStep(studio);
  TickCalibrateStep(studio);
  TickTrackStep(studio);
  TickMapStep(studio);
  TickPerformStep(studio);
}

void DrawMenuBar(Studio& studio, bool* quit) {
  if (!ImGui::BeginMainMenuBar()) return;
  if (ImGui::BeginMenu("File")) {
    if (ImGui::MenuItem("Open default face")) SubmitLoadMesh(studio, session::DefaultFacePath());
    if (ImGui::BeginMenu("Open recent", !studio.recent.Paths().empty())) {
      for (const auto& p : studio.recent.Paths())
        if (ImGui::MenuItem(p.c_str())) SubmitLoadMesh(studio, p);
      ImGui::EndMenu();
    }
    ImGui::Separator();
    if (ImGui::MenuItem("Quit", "Ctrl+Q")) *quit = true;
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("View")) {
    ImGui::MenuItem("Wireframe", nullptr, &studio.view.wireframe);
    if (ImGui::MenuItem("Reset view")) studio.view.camera.Reset();
    ImGui::EndMenu();
  }
  ImGui::EndMainMenuBar();
  // ImGui 1.86 with the GLFW backend indexes keys by GLFW key code, which is ASCII for letters.
  if (ImGui::GetIO().KeyCtrl && ImGui::IsKeyPressed('Q')) *quit = true;
}

void DrawWorkflowColumn(Studio& studio, float x, float y, float width, float height) {
  ImGui::SetNextWindowPos(ImVec2(x, y));
  ImGui::SetNextWindowSize(ImVec2(width, height));
  ImGui::Begin("Workflow", nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse);
  for (int s = 0; s < kStepCount; ++s) {
    char label[32];
    std::snprintf(label, sizeof(label), "%d  %s", s + 1, kStepNames[s]);
    if (ImGui::Selectable(label, studio.step == static_cast<Step>(s))) studio.step = static_cast<Step>(s);
  }
  ImGui::Separator();
  Title(kStepNames[static_cast<int>(studio.step)]);
  ImGui::Spacing();
  DrawActiveStep(studio);
  ImGui::End();
}

void DrawLogStrip(Studio& studio, float x, float y, float width, float height) {
  ImGui::SetNextWindowPos(ImVec2(x, y));
  ImGui::SetNextWindowSize(ImVec2(width, height));
  ImGui::Begin("Messages", nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse);
  for (const JobHandle& job : studio.jobs.Running()) {
    ImGui::ProgressBar(job.progress(), ImVec2(200, 0));
    ImGui::SameLine();
    ImGui::TextUnformatted(job.name().c_str());
  }
  ImGui::BeginChild("log");
  for (const auto& e : studio.log.Snapshot()) {
    const ImVec4 colour = e.level == LogLevel::kError     ? kBad
                          : e.level == LogLevel::kWarning ? kWarn
                                                          : ImVec4(0.8f, 0.82f, 0.85f, 1.f);
    ImGui::TextDisabled("%s", e.time.c_str());
    ImGui::SameLine();
    ImGui::TextColored(colour, "%s", e.text.c_str());
  }
  if (ImGui::GetScrollY() >= ImGui::GetScrollMaxY()) ImGui::SetScrollHereY(1.f);
  ImGui::EndChild();
  ImGui::End();
}

void DrawErrorModal(Studio& studio) {
  static std::string shown;
  if (shown.empty()) {
    shown = studio.log.TakePendingError();
    if (!shown.empty()) ImGui::OpenPopup("Error");
  }
  if (ImGui::BeginPopupModal("Error", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::PushTextWrapPos(520);
    ImGui::TextUnformatted(shown.c_str());
    ImGui::PopTextWrapPos();
    if (ImGui::Button("OK", ImVec2(120, 0))) {
      shown.clear();
      ImGui::CloseCurrentPopup();
    }
    ImGui::EndPopup();
  }
}

}  // namespace facecap::app
