// The Export step (issue 7 "Exports"): the session's recorded performance as contraction curves
// (CSV), the animated face (glTF 2.0 binary) and the markers (C3D, TRC or the tracker's CSV), each
// written by Session::Export on a job with progress. A missing folder or a full disk gives a
// message beside the button; the recording stays.
#pragma once

#include "facecap/session/export.h"

namespace facecap::app {

struct Studio;

// The Export view's own state.
struct ExportStepState {
  session::ExportOptions options;
};

void DrawExportStep(Studio& studio);

}  // namespace facecap::app
