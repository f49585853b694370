// Writing a recorded performance (Session::Export): the contraction curves (CSV, with the ARKit
// channels and the head pose when the recording has them), the animated face (glTF 2.0 binary),
// the markers (C3D, TRC or the tracker's CSV) and the ARKit channels in Live Link Face's CSV. A
// missing folder or a full disk throws facecap::Error with the path; nothing is written then, and
// the recording stays.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "facecap/face/face_model.h"
#include "facecap/io/gltf_export.h"
#include "facecap/session/jobs.h"
#include "facecap/session/performance_recording.h"

namespace facecap::session {

enum class ExportKind { kCurves, kGlb, kMarkers, kArkitCsv };
inline constexpr int kExportKindCount = 4;
// The three the Export step writes with one click (the ARKit CSV is `facecap perform --arkit-csv`'s).
inline constexpr ExportKind kExportKinds[] = {ExportKind::kCurves, ExportKind::kGlb, ExportKind::kMarkers};
const char* ExportKindName(ExportKind kind);  // "contraction curves", "animated face", "markers", "ARKit CSV"

enum class MarkerFormat { kC3d, kTrc, kCsv };

struct ExportOptions {
  std::string folder = "facecap_export";
  std::string base_name = "performance";
  std::string path;  // the file itself (a command's --out); empty: <folder>/<base_name> + the kind's suffix
  MarkerFormat marker_format = MarkerFormat::kC3d;
  // .glb: 0 = the compact deformation basis (io::CompactGlbWriter, as `facecap perform` writes);
  // N = one morph target per key, at most N keys (evenly spaced; only the keys' meshes are made).
  int max_keyframes = 0;
  std::string glb_name = "facecap_performance";  // the .glb's mesh and animation name
};

// Frame f's output mesh: the skin the recording kept, else the face deformed from its DOFs and,
// when a corrective layer ran, its residuals spread again (exactly the pipeline's mesh). `model`
// is the face its DOFs drive; throws facecap::Error for a frame outside the recording.
void OutputMesh(const PerformanceRecording& recording, const face::FaceModel& model, int f,
                std::vector<Eigen::Vector3f>* positions_mm);

// What an export wrote: a one-line summary ("128 rows x 18 DOFs") and, for the .glb, its numbers.
struct ExportReport {
  std::string summary;
  io::GltfExportReport glb;                     // keys (frames of the compact basis), vertices, bytes
  std::optional<io::CompactGlbReport> compact;  // the compact basis' report, when written so
};

// The file an export writes: options.path when given, else <folder>/<base>_curves.csv, <base>.glb,
// <base>_markers.{c3d,trc,csv}, <base>_arkit.csv.
std::string ExportPath(const ExportOptions& options, ExportKind kind);

// Writes one export of `recording`. The .glb needs `model` (the face the recording's DOFs drive;
// each frame is made again from its DOFs and its corrective residuals, or is the skin the
// recording kept); the markers' CSV uses `neutral_in_head_mm` (per marker, may be empty) for the
// divergences; the ARKit CSV needs the channels in every frame. Reports progress and stops when
// cancelled.
ExportReport WriteExport(ExportKind kind, const PerformanceRecording& recording, const face::FaceModel* model,
                         const std::vector<Eigen::Vector3d>& neutral_in_head_mm, const ExportOptions& options,
                         JobContext& context);

// The take's frame rate from its median frame interval (30 when it has one frame), rounded.
double FramesPerSecond(const std::vector<double>& times_s);

}  // namespace facecap::session
