#include "facecap/session/export.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "facecap/core/error.h"
#include "facecap/io/arkit_csv.h"
#include "facecap/io/c3d_writer.h"
#include "facecap/io/character_glb.h"
#include "facecap/io/contraction_csv.h"
#include "facecap/io/gltf_export.h"
#include "facecap/io/marker_csv.h"
#include "facecap/io/marker_trajectories.h"
#include "facecap/io/trc_writer.h"
#include "facecap/perform/keyframe_plan.h"
#include "facecap/perform/performance_pipeline.h"

namespace facecap::session {
namespace {

namespace fs = std::filesystem;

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

void WriteMarkersCsv(const PerformanceRecording& rec, const std::vector<Eigen::Vector3d>& neutral,
                     const std::string& path) {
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

// The head's motion as the recording keeps it.
perform::HeadSample HeadOf(const RecordedFrame& f) {
  perform::HeadSample h;
  h.tracked = f.head_tracked;
  h.rotation = f.head_rotation;
  h.translation_mm = f.head_translation_mm;
  h.yaw_pitch_roll_rad = f.head_yaw_pitch_roll_rad;
  return h;
}

bool EveryFrameHasArkit(const PerformanceRecording& rec) {
  return std::all_of(rec.frames.begin(), rec.frames.end(), [](const RecordedFrame& f) { return f.arkit.has_value(); });
}

}  // namespace

void OutputMesh(const PerformanceRecording& rec, const face::FaceModel& model, int f,
                std::vector<Eigen::Vector3f>* positions_mm) {
  if (f < 0 || f >= rec.frame_count())
    throw Error("recorded frame " + std::to_string(f) + " of " + std::to_string(rec.frame_count()));
  const RecordedFrame& r = rec.frames[f];
  if (rec.skins && r.skin_frame >= 0) {
    positions_mm->resize(rec.skins->floats_per_frame() / 3);
    rec.skins->Read(r.skin_frame, positions_mm->data()->data());
    return;
  }
  model.DeformGeometric(r.dofs, positions_mm);
  perform::ComposeOutputMesh(model.rest().positions_mm, r.muscle_weight, rec.corrective.get(), r.corrective_motion_mm,
                             r.corrective_residual_mm, r.corrective_used, positions_mm);
}

double FramesPerSecond(const std::vector<double>& times_s) {
  std::vector<double> dt;
  for (size_t f = 1; f < times_s.size(); ++f) dt.push_back(times_s[f] - times_s[f - 1]);
  if (dt.empty()) return 30.0;
  std::sort(dt.begin(), dt.end());
  const double d = dt[dt.size() / 2];
  return d > 0 ? std::max(1.0, std::round(1.0 / d)) : 30.0;
}

const char* ExportKindName(ExportKind kind) {
  switch (kind) {
    case ExportKind::kCurves: return "contraction curves";
    case ExportKind::kGlb: return "animated face";
    case ExportKind::kMarkers: return "markers";
    case ExportKind::kArkitCsv: return "ARKit CSV";
  }
  return "?";
}

std::string ExportPath(const ExportOptions& options, ExportKind kind) {
  if (!options.path.empty()) return options.path;
  const std::string name = options.base_name.empty() ? "performance" : options.base_name;
  std::string file;
  switch (kind) {
    case ExportKind::kCurves: file = name + "_curves.csv"; break;
    case ExportKind::kGlb: file = name + ".glb"; break;
    case ExportKind::kMarkers:
      file = name + (options.marker_format == MarkerFormat::kC3d   ? "_markers.c3d"
                     : options.marker_format == MarkerFormat::kTrc ? "_markers.trc"
                                                                   : "_markers.csv");
      break;
    case ExportKind::kArkitCsv: file = name + "_arkit.csv"; break;
  }
  return (fs::path(options.folder) / file).string();
}

ExportReport WriteExport(ExportKind kind, const PerformanceRecording& rec, const face::FaceModel* model,
                         const std::vector<Eigen::Vector3d>& neutral, const ExportOptions& options,
                         JobContext& context) {
  if (rec.frames.empty()) throw Error("nothing recorded to export");
  const std::string path = ExportPath(options, kind);
  const fs::path folder = fs::path(path).parent_path();
  if (!folder.empty() && !fs::is_directory(folder))
    throw Error(folder.string() + ": the folder does not exist (create it, or choose another); nothing was written");
  ExportReport result;
  std::string& summary = result.summary;
  switch (kind) {
    case ExportKind::kCurves: {
      io::ContractionCurves curves;
      curves.dof_names = rec.dof_names;
      const bool extra = EveryFrameHasArkit(rec);  // the ARKit channels and the head pose as more columns
      if (extra) curves.extra_names = io::CurvesExtraColumns();
      for (const auto& f : rec.frames) {
        curves.times_s.push_back(f.time_s);
        curves.values.push_back(f.dofs);
        if (extra) curves.extra_values.push_back(io::CurvesExtraRow(*f.arkit, HeadOf(f)));
      }
      io::WriteContractionCsv(curves, path);
      summary = std::to_string(rec.frame_count()) + " rows x " + std::to_string(rec.dof_names.size()) + " DOFs" +
                (extra ? ", ARKit and head columns" : "");
      break;
    }
    case ExportKind::kArkitCsv: {
      if (!EveryFrameHasArkit(rec)) throw Error("the recording has no ARKit channels to write");
      io::ArkitTake take;
      for (const auto& f : rec.frames) {
        take.times_s.push_back(f.time_s - rec.frames.front().time_s);
        take.values.push_back(*f.arkit);
        take.head_yaw_pitch_roll_rad.push_back(f.head_yaw_pitch_roll_rad);
      }
      take.fps = FramesPerSecond(take.times_s);
      io::WriteArkitCsv(take, path);
      summary = std::to_string(rec.frame_count()) + " frames x 52 ARKit channels and the head";
      break;
    }
    case ExportKind::kGlb: {
      if (!model) throw Error("the face has no muscle rig: nothing to animate");
      // The head's rigid motion as the node's animation when the take measured it (live runs).
      const bool head =
          std::any_of(rec.frames.begin(), rec.frames.end(), [](const RecordedFrame& f) { return f.head_tracked; });
      if (rec.character) {
        // A character with its own blendshapes: its targets and one animated weights channel.
        io::CharacterAnimation anim;
        for (const RecordedFrame& f : rec.frames) {
          if (f.character_weights.size() != rec.character->target_names.size())
            throw Error("frame " + std::to_string(f.index) + " has no weights for the character's " +
                        std::to_string(rec.character->target_names.size()) + " blendshapes");
          anim.times_s.push_back(f.time_s);
          anim.weights.push_back(f.character_weights);
          if (head) {
            anim.head_rotations.push_back(f.head_rotation.cast<float>());
            anim.head_translations_mm.push_back(f.head_translation_mm.cast<float>());
          }
        }
        context.progress = 0.5f;
        const io::GltfExportReport report = io::ExportCharacterGlb(*rec.character, anim, path);
        result.glb = report;
        char line[200];
        std::snprintf(line, sizeof(line), "character %s: %zu own blendshapes x %d frames, %.1f kB%s",
                      rec.character->name.c_str(), rec.character->target_names.size(), rec.frame_count(),
                      report.bytes / 1e3, head ? ", head motion" : "");
        summary = line;
        break;
      }
      if (options.max_keyframes == 0) {
        // Default, as `facecap perform` writes it: a compact deformation basis of the take with
        // every vertex of every frame within 0.05 mm, and one animated weights channel.
        io::CompactGlbWriter writer(path, options.glb_name, model->rest().positions_mm, model->rest().triangles);
        // Finish reads the frames back as the recording keeps them: made again from their DOFs, or
        // the simulated skin read from the recording's spool (nothing spilled to disk again).
        writer.RegenerateFramesWith(
            [&](int f, std::vector<Eigen::Vector3f>* out_mm) { OutputMesh(rec, *model, f, out_mm); });
        std::vector<Eigen::Vector3f> positions_mm;
        for (int f = 0; f < rec.frame_count() && !context.cancelled; ++f) {
          OutputMesh(rec, *model, f, &positions_mm);
          const Eigen::Quaternionf rotation = rec.frames[f].head_rotation.cast<float>();
          const Eigen::Vector3f translation_mm = rec.frames[f].head_translation_mm.cast<float>();
          writer.AddFrame(rec.frames[f].time_s, positions_mm, head ? &rotation : nullptr,
                          head ? &translation_mm : nullptr);
          context.progress = 0.8f * (f + 1) / rec.frame_count();
        }
        if (context.cancelled) return {"cancelled", {}, {}};
        const io::CompactGlbReport report = writer.Finish();
        result.compact = report;
        result.glb.keyframes = report.frames;
        result.glb.vertices = report.vertices;
        result.glb.bytes = report.bytes;
        result.glb.duration_s = report.duration_s;
        char line[200];
        std::snprintf(line, sizeof(line), "compact: %d frames, %d components, %d vertices, within %.3f mm, %.1f kB%s",
                      report.frames, report.components, report.vertices, report.max_error_mm, report.bytes / 1e3,
                      head ? ", head motion" : "");
        summary = line;
        break;
      }
      io::MeshAnimation anim;
      anim.name = options.glb_name;
      anim.rest_positions_mm = model->rest().positions_mm;
      anim.triangles = model->rest().triangles;
      // Only the keys' meshes are made (evenly spaced, keyframe_plan.h), so memory stays bounded.
      const std::vector<int> keys = perform::EvenlySpacedKeyframes(rec.frame_count(), options.max_keyframes);
      for (size_t k = 0; k < keys.size() && !context.cancelled; ++k) {
        const int f = keys[k];
        anim.times_s.push_back(rec.frames[f].time_s);
        anim.frames_mm.emplace_back();
        OutputMesh(rec, *model, f, &anim.frames_mm.back());
        if (head) {
          anim.head_rotations.push_back(rec.frames[f].head_rotation.cast<float>());
          anim.head_translations_mm.push_back(rec.frames[f].head_translation_mm.cast<float>());
        }
        context.progress = 0.8f * (k + 1) / keys.size();
      }
      if (context.cancelled) return {"cancelled", {}, {}};
      io::GltfExportOptions gltf;
      gltf.max_keyframes = 0;  // the keys were chosen above
      const io::GltfExportReport report = io::ExportAnimatedGlb(anim, path, gltf);
      result.glb = report;
      summary = std::to_string(report.keyframes) + " keyframes, " + std::to_string(report.vertices) + " vertices";
      break;
    }
    case ExportKind::kMarkers:
      switch (options.marker_format) {
        case MarkerFormat::kC3d: WriteC3d(path, Trajectories(rec)); break;
        case MarkerFormat::kTrc: WriteTrc(path, Trajectories(rec)); break;
        case MarkerFormat::kCsv: WriteMarkersCsv(rec, neutral, path); break;
      }
      summary = std::to_string(rec.marker_names.size()) + " markers x " + std::to_string(rec.frame_count()) +
                " frames (head frame)";
      break;
  }
  context.progress = 1.f;
  return result;
}

}  // namespace facecap::session
