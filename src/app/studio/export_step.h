// The Export step (issue 7 "Exports"): the recorded performance as contraction curves (CSV), the
// animated face (glTF 2.0 binary) and the markers (C3D, TRC or the tracker's CSV), each written by
// a job with progress. A missing folder or a full disk gives a message; the recording stays.
#pragma once

#include <memory>
#include <string>

namespace facecap::app {

struct Studio;

enum ExportKind { kExportCurves = 0, kExportGlb = 1, kExportMarkers = 2, kExportKinds = 3 };

struct ExportStepState {
  std::string folder = "facecap_export";
  std::string base_name = "performance";
  int marker_format = 0;     // 0 C3D, 1 TRC, 2 CSV
  int max_keyframes = 0;     // .glb: 0 = every frame a key
  bool running[kExportKinds] = {false, false, false};
  std::string result[kExportKinds];  // the last outcome, shown beside each button
  bool ok[kExportKinds] = {false, false, false};
  std::shared_ptr<std::string> failure[kExportKinds];  // written by a failing job, shown after it
  bool auto_export = false;  // studio --export DIR: export all once a recording exists
};

void DrawExportStep(Studio& studio);
void TickExportStep(Studio& studio);

bool ExportBusy(const Studio& studio);  // start-up exports still pending or running
// The file an export writes, from the folder, the base name and the kind.
std::string ExportPath(const ExportStepState& state, ExportKind kind);

}  // namespace facecap::app
