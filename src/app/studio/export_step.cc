#include "app/studio/export_step.h"

#include <imgui.h>
#include <imgui_stdlib.h>

#include <filesystem>

#include "app/studio/studio_state.h"
#include "facecap/core/error.h"
#include "facecap/io/c3d_writer.h"
#include "facecap/io/contraction_csv.h"
#include "facecap/io/gltf_export.h"
#include "facecap/io/marker_csv.h"
#include "facecap/io/marker_trajectories.h"
#include "facecap/io/trc_writer.h"

namespace facecap::app {
namespace {

namespace fs = std::filesystem;
const ImVec4 kHeading(0.6f, 0.8f, 1.f, 1.f);
const char* kMarkerFormats[] = {"C3D", "TRC (OpenSim)", "CSV (facecap track)"};
const char* kKindNames[] = {"contraction curves", "animated face", "markers"};

std::string SizeText(const std::string& path) {
  std::error_code ec;
  const auto bytes = fs::file_size(path, ec);
  if (ec) return "";
  char s[32];
  if (bytes > 1e6) std::snprintf(s, sizeof(s), "%.1f MB", bytes / 1e6);
  else std::snprintf(s, sizeof(s), "%.1f kB", bytes / 1e3);
  return s;
}

MarkerTrajectories Trajectories(const PerformanceRecording& rec) {
  MarkerTrajectories t;
  t.labels = rec.marker_names;
  t.rate_hz = rec.rate_hz > 0 ? rec.rate_hz : 30.0;
  t.first_frame = 1;
  for (const auto& f : rec.frames) {
    std::vector<MarkerTrajectories::Sample> row(t.labels.size());
    for (size_t i = 0; i < row.size() && i < f.markers_in_head_mm.size(); ++i)
      if (f.markers_in_head_mm[i] && f.markers_in_head_mm[i]->allFinite()) {
        row[i].position_mm = *f.markers_in_head_mm[i];
        row[i].residual = 0.01;  // measured; the recording keeps no reprojection error
      }
    t.frames.push_back(std::move(row));
  }
  return t;
}

void WriteMarkersCsv(const PerformanceRecording& rec, const std::vector<Eigen::Vector3d>& neutral, const std::string& path) {
  MarkerCsvWriter writer(path, rec.marker_names);
  for (const auto& f : rec.frames) {
    TrackedFrame tf;
    tf.index = f.index;
    tf.time_s = f.time_s;
    tf.neutral_ready = true;
    tf.markers.resize(rec.marker_names.size());
    for (size_t i = 0; i < tf.markers.size() && i < f.markers_in_head_mm.size(); ++i) {
      TrackedMarker& m = tf.markers[i];
      if (!f.markers_in_head_mm[i]) continue;
      m.status = MarkerStatus::kTracked;
      m.point_in_head_mm = f.markers_in_head_mm[i];
      if (i < neutral.size() && neutral[i].allFinite()) m.divergence_mm = *m.point_in_head_mm - neutral[i];
    }
    writer.Write(tf);
  }
  writer.Close();
}

void SubmitExport(Studio& studio, ExportKind kind) {
  ExportStepState& e = studio.export_step;
  const PerformStepState& p = studio.perform;
  if (!p.recording || p.recording->frames.empty()) return;
  // A copy: a live recording keeps growing on the UI thread while the job writes.
  auto rec = std::make_shared<const PerformanceRecording>(*p.recording);
  std::shared_ptr<const face::FaceModel> model = studio.face_step.model;
  const std::string path = ExportPath(e, kind);
  const int format = e.marker_format, max_keys = e.max_keyframes;
  const auto neutral = studio.map.names == rec->marker_names ? studio.map.neutral_in_head_mm : std::vector<Eigen::Vector3d>{};
  auto summary = std::make_shared<std::string>();
  auto failure = std::make_shared<std::string>();
  e.failure[kind] = failure;
  e.running[kind] = true;
  e.result[kind].clear();
  studio.jobs.Submit(
      std::string("Export ") + kKindNames[kind] + " to " + fs::path(path).filename().string(),
      [=](JobContext& context) {
        try {
          const fs::path folder = fs::path(path).parent_path();
          if (!folder.empty() && !fs::is_directory(folder))
            throw Error(folder.string() + ": the folder does not exist (create it, or choose another); nothing was written");
          if (kind == kExportCurves) {
            io::ContractionCurves curves;
            curves.dof_names = rec->dof_names;
            for (const auto& f : rec->frames) {
              curves.times_s.push_back(f.time_s);
              curves.values.push_back(f.dofs);
            }
            io::WriteContractionCsv(curves, path);
            *summary = std::to_string(rec->frame_count()) + " rows x " + std::to_string(rec->dof_names.size()) + " DOFs";
          } else if (kind == kExportGlb) {
            if (!model) throw Error("the face has no muscle rig: nothing to animate");
            io::MeshAnimation anim;
            anim.name = "facecap_performance";
            anim.rest_positions_mm = model->rest().positions_mm;
            anim.triangles = model->rest().triangles;
            for (int f = 0; f < rec->frame_count() && !context.cancelled; ++f) {
              anim.times_s.push_back(rec->frames[f].time_s);
              anim.frames_mm.emplace_back();
              model->DeformGeometric(rec->frames[f].dofs, &anim.frames_mm.back());
              context.progress = 0.8f * (f + 1) / rec->frame_count();
            }
            io::GltfExportOptions options;
            options.max_keyframes = max_keys;
            const io::GltfExportReport report = io::ExportAnimatedGlb(anim, path, options);
            *summary = std::to_string(report.keyframes) + " keyframes, " + std::to_string(report.vertices) + " vertices";
          } else {
            if (format == 0) WriteC3d(path, Trajectories(*rec));
            else if (format == 1) WriteTrc(path, Trajectories(*rec));
            else WriteMarkersCsv(*rec, neutral, path);
            *summary = std::to_string(rec->marker_names.size()) + " markers x " + std::to_string(rec->frame_count()) + " frames (head frame)";
          }
          context.progress = 1.f;
        } catch (const std::exception& error) {
          *failure = error.what();
          throw;  // the queue logs it and shows the modal
        }
      },
      [&studio, kind, path, summary] {
        ExportStepState& s = studio.export_step;
        s.running[kind] = false;
        s.ok[kind] = true;
        s.result[kind] = "wrote " + fs::path(path).filename().string() + " (" + SizeText(path) + "): " + *summary;
        studio.log.Info("exported " + path + ": " + *summary);
      });
}

void DrawExportRow(Studio& studio, ExportKind kind, const char* button, const char* tooltip, bool can) {
  ExportStepState& e = studio.export_step;
  ImGui::PushID(kind);
  const bool disabled = !can || e.running[kind];
  if (disabled) ImGui::BeginDisabled();
  if (ImGui::Button(button, ImVec2(150, 0))) SubmitExport(studio, kind);
  if (disabled) ImGui::EndDisabled();
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled)) ImGui::SetTooltip("%s", tooltip);
  ImGui::SameLine();
  ImGui::TextDisabled("%s", fs::path(ExportPath(e, kind)).filename().string().c_str());
  if (e.running[kind]) {
    float progress = 0.f;
    for (const auto& [name, value] : studio.jobs.Running())
      if (name.find(kKindNames[kind]) != std::string::npos) progress = value;
    ImGui::ProgressBar(progress, ImVec2(-1, 0));
  } else if (!e.result[kind].empty()) {
    ImGui::PushTextWrapPos(0.f);
    ImGui::TextColored(e.ok[kind] ? ImVec4(0.45f, 0.9f, 0.55f, 1) : ImVec4(1, 0.5f, 0.4f, 1), "%s", e.result[kind].c_str());
    ImGui::PopTextWrapPos();
  }
  ImGui::PopID();
}

}  // namespace

std::string ExportPath(const ExportStepState& e, ExportKind kind) {
  static const char* kMarkerExt[] = {"_markers.c3d", "_markers.trc", "_markers.csv"};
  const std::string name = e.base_name.empty() ? "performance" : e.base_name;
  const std::string file = kind == kExportCurves ? name + "_curves.csv"
                           : kind == kExportGlb  ? name + ".glb"
                                                 : name + kMarkerExt[std::clamp(e.marker_format, 0, 2)];
  return (fs::path(e.folder) / file).string();
}

bool ExportBusy(const Studio& studio) {
  const ExportStepState& e = studio.export_step;
  return e.auto_export || e.running[0] || e.running[1] || e.running[2];
}

void TickExportStep(Studio& studio) {
  ExportStepState& e = studio.export_step;
  if (e.auto_export && !PerformBusy(studio) && !MapBusy(studio) && !studio.jobs.Busy()) {
    e.auto_export = false;
    if (studio.perform.recording && !studio.perform.recording->frames.empty())
      for (int k = 0; k < kExportKinds; ++k) SubmitExport(studio, static_cast<ExportKind>(k));
    else
      studio.log.Warning("export: nothing recorded to export");
  }
  if (studio.jobs.Busy()) return;
  for (int k = 0; k < kExportKinds; ++k)
    if (e.running[k]) {  // the job threw: its message is in the log and the modal
      e.running[k] = false;
      e.ok[k] = false;
      e.result[k] = (e.failure[k] && !e.failure[k]->empty() ? *e.failure[k] : std::string("failed (see the messages)")) +
                    ". The recording is kept: fix this and export again.";
    }
}

void DrawExportStep(Studio& studio) {
  ExportStepState& e = studio.export_step;
  const PerformStepState& p = studio.perform;
  ImGui::TextColored(kHeading, "Performance");
  const bool have = p.recording && !p.recording->frames.empty();
  if (have) {
    const PerformanceRecording& r = *p.recording;
    ImGui::Text("%d frames, %.1f s, %zu DOFs, %zu markers", r.frame_count(), r.duration_s(), r.dof_names.size(),
                r.marker_names.size());
    ImGui::TextDisabled("from %s", r.source == "synthetic" || r.source == "live" ? r.source.c_str()
                                                                               : fs::path(r.source).filename().string().c_str());
  } else {
    ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "Nothing recorded yet");
    ImGui::TextWrapped("Record a performance in the Perform step (Run with Record on, or Process take).");
  }

  ImGui::Separator();
  ImGui::TextColored(kHeading, "Output");
  ImGui::SetNextItemWidth(-70);
  ImGui::InputText("Folder", &e.folder);
  ImGui::SetNextItemWidth(-70);
  ImGui::InputText("Name", &e.base_name);
  std::error_code ec;
  const bool folder_ok = e.folder.empty() || fs::is_directory(e.folder, ec);
  if (!folder_ok) {
    ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "This folder does not exist.");
    ImGui::SameLine();
    if (ImGui::SmallButton("Create it")) {
      fs::create_directories(e.folder, ec);
      if (ec) studio.log.Error(e.folder + ": cannot create the folder (" + ec.message() + ")");
    }
  }

  ImGui::Separator();
  ImGui::TextColored(kHeading, "Contraction curves");
  DrawExportRow(studio, kExportCurves, "Export CSV", "time_s, then one column per muscle and the jaw (rad)", have);

  ImGui::Separator();
  ImGui::TextColored(kHeading, "Animated face (glTF 2.0)");
  ImGui::SetNextItemWidth(120);
  ImGui::InputInt("Max keyframes", &e.max_keyframes);
  e.max_keyframes = std::max(0, e.max_keyframes);
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("0 = every frame a key; fewer keys bound the file size for long takes");
  DrawExportRow(studio, kExportGlb, "Export .glb",
                "Mesh + one baked morph target per key, weights animated (Blender: File > Import > glTF 2.0)",
                have && studio.face_step.model != nullptr);

  ImGui::Separator();
  ImGui::TextColored(kHeading, "Markers");
  ImGui::SetNextItemWidth(170);
  ImGui::Combo("Format", &e.marker_format, kMarkerFormats, 3);
  DrawExportRow(studio, kExportMarkers, "Export markers", "The markers that drove the performance, head frame, mm", have);

  ImGui::Separator();
  const bool any_running = e.running[0] || e.running[1] || e.running[2];
  if (!have || any_running) ImGui::BeginDisabled();
  if (ImGui::Button("Export all", ImVec2(150, 0)))
    for (int k = 0; k < kExportKinds; ++k) SubmitExport(studio, static_cast<ExportKind>(k));
  if (!have || any_running) ImGui::EndDisabled();
}

}  // namespace facecap::app
