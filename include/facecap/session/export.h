// Writing a recorded performance (Session::Export): the contraction curves (CSV), the animated face
// (glTF 2.0 binary) and the markers (C3D, TRC or the tracker's CSV). A missing folder or a full
// disk throws facecap::Error with the path; nothing is written then, and the recording stays.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "facecap/face/face_model.h"
#include "facecap/session/jobs.h"
#include "facecap/session/performance_recording.h"

namespace facecap::session {

enum class ExportKind { kCurves, kGlb, kMarkers };
inline constexpr ExportKind kExportKinds[] = {ExportKind::kCurves, ExportKind::kGlb, ExportKind::kMarkers};
const char* ExportKindName(ExportKind kind);  // "contraction curves", "animated face", "markers"

enum class MarkerFormat { kC3d, kTrc, kCsv };

struct ExportOptions {
  std::string folder = "facecap_export";
  std::string base_name = "performance";
  MarkerFormat marker_format = MarkerFormat::kC3d;
  // .glb: 0 = the compact deformation basis (io::CompactGlbWriter, as `facecap perform` writes);
  // N = one morph target per key, at most N keys.
  int max_keyframes = 0;
};

// The file an export writes: <folder>/<base>_curves.csv, <base>.glb, <base>_markers.{c3d,trc,csv}.
std::string ExportPath(const ExportOptions& options, ExportKind kind);

// Writes one export of `recording` and returns a one-line summary ("128 rows x 18 DOFs"). The .glb
// needs `model` (the face the recording's DOFs drive); the markers' CSV uses `neutral_in_head_mm`
// (per marker, may be empty) for the divergences. Reports progress and stops when cancelled.
std::string WriteExport(ExportKind kind, const PerformanceRecording& recording, const face::FaceModel* model,
                        const std::vector<Eigen::Vector3d>& neutral_in_head_mm, const ExportOptions& options,
                        JobContext& context);

}  // namespace facecap::session
