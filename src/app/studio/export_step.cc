#include "app/studio/export_step.h"

#include <imgui.h>
#include <imgui_stdlib.h>

#include <filesystem>

#include "app/studio/studio_state.h"
#include "app/studio/widgets.h"

namespace facecap::app {
namespace {

namespace fs = std::filesystem;
using namespace widgets;
using session::ExportKind;
constexpr EnumChoice<session::MarkerFormat> kMarkerFormats[] = {{session::MarkerFormat::kC3d, "C3D"},
                                                                {session::MarkerFormat::kTrc, "TRC (OpenSim)"},
                                                                {session::MarkerFormat::kCsv, "CSV (facecap track)"}};

std::string SizeText(const std::string& path) {
  std::error_code ec;
  const auto bytes = fs::file_size(path, ec);
  return ec ? std::string() : Bytes(static_cast<int64_t>(bytes));
}

const session::ExportsPart::Outcome& Last(const Studio& studio, ExportKind kind) {
  return studio.session.exports().last[static_cast<int>(kind)];
}

void DrawExportRow(Studio& studio, ExportKind kind, const char* button, const char* tooltip, bool can) {
  ExportStepState& e = studio.export_step;
  const session::ExportsPart::Outcome& last = Last(studio, kind);
  ImGui::PushID(static_cast<int>(kind));
  {
    Disabled off(!can || last.job.running());
    if (ImGui::Button(button, ImVec2(150, 0))) studio.session.Export(kind, e.options);
  }
  Tip(tooltip);
  ImGui::SameLine();
  ImGui::TextDisabled("%s", fs::path(session::ExportPath(e.options, kind)).filename().string().c_str());
  ImGui::PushTextWrapPos(0.f);
  if (last.job.running()) {
    ImGui::ProgressBar(last.job.progress(), ImVec2(-1, 0));
  } else if (last.job.ok()) {
    ImGui::TextColored(kGood, "wrote %s (%s): %s", fs::path(last.path).filename().string().c_str(),
                       SizeText(last.path).c_str(), last.summary.c_str());
  } else if (last.job.finished()) {  // its message is in the log and the modal too
    ImGui::TextColored(kBad, "%s. The recording is kept: fix this and export again.", last.job.message().c_str());
  }
  ImGui::PopTextWrapPos();
  ImGui::PopID();
}

}  // namespace

void DrawExportStep(Studio& studio) {
  ExportStepState& e = studio.export_step;
  const auto& recording = studio.session.recording().recording;
  Title("Performance");
  const bool have = recording && !recording->frames.empty();
  if (have) {
    const session::PerformanceRecording& r = *recording;
    ImGui::Text("%d frames, %.1f s, %zu DOFs, %zu markers", r.frame_count(), r.duration_s(), r.dof_names.size(),
                r.marker_names.size());
    ImGui::TextDisabled("from %s", r.source == "synthetic" || r.source == "live"
                                       ? r.source.c_str()
                                       : fs::path(r.source).filename().string().c_str());
  } else {
    ImGui::TextColored(kWarn, "Nothing recorded yet");
    ImGui::TextWrapped("Record a performance in the Perform step (Run with Record on, or Process take).");
  }

  Heading("Output");
  ImGui::SetNextItemWidth(-70);
  ImGui::InputText("Folder", &e.options.folder);
  ImGui::SetNextItemWidth(-70);
  ImGui::InputText("Name", &e.options.base_name);
  std::error_code ec;
  const bool folder_ok = e.options.folder.empty() || fs::is_directory(e.options.folder, ec);
  if (!folder_ok) {
    ImGui::TextColored(kWarn, "This folder does not exist.");
    ImGui::SameLine();
    if (ImGui::SmallButton("Create it")) {
      fs::create_directories(e.options.folder, ec);
      if (ec) studio.log.Error(e.options.folder + ": cannot create the folder (" + ec.message() + ")");
    }
  }

  Heading("Contraction curves");
  DrawExportRow(studio, ExportKind::kCurves, "Export CSV", "time_s, then one column per muscle and the jaw (rad)",
                have);

  Heading("Animated face (glTF 2.0)");
  ImGui::SetNextItemWidth(120);
  ImGui::InputInt("Max keyframes", &e.options.max_keyframes);
  e.options.max_keyframes = std::max(0, e.options.max_keyframes);
  Tip("0 = compact (default): a deformation basis of the take, every vertex within 0.05 mm of every frame;\n"
      "N = one baked morph target per key, at most N keys");
  DrawExportRow(studio, ExportKind::kGlb, "Export .glb",
                e.options.max_keyframes == 0
                    ? "Mesh + a compact deformation basis with animated weights, the head motion on the node when "
                      "measured (Blender: File > Import > glTF 2.0)"
                    : "Mesh + one baked morph target per key, weights animated (Blender: File > Import > glTF 2.0)",
                have && studio.session.face().model != nullptr);

  Heading("Markers");
  ImGui::SetNextItemWidth(170);
  EnumCombo("Format", &e.options.marker_format, kMarkerFormats);
  DrawExportRow(studio, ExportKind::kMarkers, "Export markers",
                "The markers that drove the performance, head frame, mm", have);

  ImGui::Separator();
  bool any_running = false;
  for (ExportKind kind : session::kExportKinds) any_running |= Last(studio, kind).job.running();
  Disabled off(!have || any_running);
  if (ImGui::Button("Export all", ImVec2(150, 0)))
    for (ExportKind kind : session::kExportKinds) studio.session.Export(kind, e.options);
}

}  // namespace facecap::app
