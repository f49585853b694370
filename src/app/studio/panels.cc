// The studio's panels: the menu bar, the workflow column (steps), the log strip, the error modal.
#include <imgui.h>
#include <imgui_stdlib.h>

#include <filesystem>

#include "app/studio/studio_state.h"
#include "facecap/core/assets.h"
#include "facecap/core/error.h"

namespace facecap::app {

std::string DefaultFacePath() { return AssetPath("faces/default_face.obj"); }

void SubmitLoadMesh(Studio& studio, const std::string& path) {
  MeshLoadOptions options;
  options.units = static_cast<MeshUnits>(studio.units_choice);
  options.extra_scale = studio.extra_scale;
  auto loaded = std::make_shared<FaceDocument>();
  studio.jobs.Submit(
      "Open mesh " + std::filesystem::path(path).filename().string(),
      [loaded, path, options](JobContext& context) {
        loaded->rest = LoadMesh(path, options, &loaded->report);
        context.progress = 0.7f;
        loaded->path = path;
        loaded->positions_mm = loaded->rest.positions_mm;
        loaded->normals = ComputeVertexNormals(loaded->rest);
      },
      [&studio, loaded] {
        studio.face = std::move(*loaded);
        studio.face.mesh_dirty = true;
        studio.view.picked_vertex.reset();
        studio.view.camera.Frame(studio.face.report.bounds_mm);
        studio.mesh_path_field = studio.face.path;
        studio.recent.Add(studio.face.path);
        const Eigen::Vector3f s = studio.face.report.bounds_mm.Size();
        studio.log.Info("opened " + studio.face.path + ": " + std::to_string(studio.face.rest.VertexCount()) +
                        " vertices, " + std::to_string(studio.face.rest.TriangleCount()) + " triangles, " +
                        "units " + MeshUnitsName(studio.face.report.units_detected) + ", size " +
                        std::to_string(static_cast<int>(s.x())) + " x " + std::to_string(static_cast<int>(s.y())) +
                        " x " + std::to_string(static_cast<int>(s.z())) + " mm");
      });
}

void DrawMeshSection(Studio& studio) {
  ImGui::TextWrapped("Mesh (OBJ, PLY, OFF, STL), or drop a file on the window");
  ImGui::SetNextItemWidth(-60);
  const bool enter = ImGui::InputText("##mesh_path", &studio.mesh_path_field, ImGuiInputTextFlags_EnterReturnsTrue);
  ImGui::SameLine();
  if (ImGui::Button("Open") || enter) SubmitLoadMesh(studio, studio.mesh_path_field);
  const char* units[] = {"auto", "mm", "cm", "m"};
  ImGui::SetNextItemWidth(90);
  ImGui::Combo("Units", &studio.units_choice, units, 4);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(90);
  ImGui::InputFloat("Scale", &studio.extra_scale, 0, 0, "%.3f");
  if (studio.extra_scale <= 0.f) studio.extra_scale = 1.f;
  if (!studio.face.path.empty()) {
    const FaceDocument& f = studio.face;
    const Eigen::Vector3f s = f.report.bounds_mm.Size();
    ImGui::TextDisabled("%s", std::filesystem::path(f.path).filename().string().c_str());
    ImGui::Text("%d vertices, %d triangles", f.rest.VertexCount(), f.rest.TriangleCount());
    ImGui::Text("units %s (x%.0f), %.0f x %.0f x %.0f mm", MeshUnitsName(f.report.units_detected),
                f.report.scale_to_mm, s.x(), s.y(), s.z());
    if (ImGui::Button("Reload with these units")) SubmitLoadMesh(studio, f.path);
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
  TickCaptureStep(studio);
  TickCalibrateStep(studio);
  TickTrackStep(studio);
  TickFaceStep(studio);
  TickMapStep(studio);
  TickPerformStep(studio);
  TickExportStep(studio);
}

void DrawMenuBar(Studio& studio, bool* quit) {
  if (!ImGui::BeginMainMenuBar()) return;
  if (ImGui::BeginMenu("File")) {
    if (ImGui::MenuItem("Open default face")) SubmitLoadMesh(studio, DefaultFacePath());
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
  for (int s = 0; s < 7; ++s) {
    char label[32];
    std::snprintf(label, sizeof(label), "%d  %s", s + 1, kStepNames[s]);
    if (ImGui::Selectable(label, studio.step == static_cast<Step>(s))) studio.step = static_cast<Step>(s);
  }
  ImGui::Separator();
  ImGui::TextColored(ImVec4(0.6f, 0.8f, 1.f, 1.f), "%s", kStepNames[static_cast<int>(studio.step)]);
  ImGui::Spacing();
  DrawActiveStep(studio);
  ImGui::End();
}

void DrawLogStrip(Studio& studio, float x, float y, float width, float height) {
  ImGui::SetNextWindowPos(ImVec2(x, y));
  ImGui::SetNextWindowSize(ImVec2(width, height));
  ImGui::Begin("Messages", nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse);
  for (const auto& [name, progress] : studio.jobs.Running()) {
    ImGui::ProgressBar(progress, ImVec2(200, 0));
    ImGui::SameLine();
    ImGui::TextUnformatted(name.c_str());
  }
  ImGui::BeginChild("log");
  for (const auto& e : studio.log.Snapshot()) {
    const ImVec4 colour = e.level == LogLevel::kError     ? ImVec4(1.f, 0.45f, 0.4f, 1.f)
                          : e.level == LogLevel::kWarning ? ImVec4(1.f, 0.8f, 0.3f, 1.f)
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
