// The Capture step of the studio's workflow: its panel (left column) and its per-frame work.
// Opens the session's source: the synthetic subject, a synthetic calibration target,
// live cameras, a recorded take or a pair of files; shows its rate, drops and skew; records takes;
// plays finite sources back with pause, loop and seek.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "facecap/capture/capture_session.h"
#include "facecap/capture/source_spec.h"
#include "facecap/core/camera.h"
#include "facecap/session/jobs.h"
#include "facecap/session/source_request.h"

namespace facecap {
class PlaybackSource;
}

namespace facecap::app {

using session::SourceChoice;
using session::SourceRequest;

struct Studio;

// What the Capture step keeps between frames.
struct CaptureStepState {
  SourceRequest request;
  std::vector<CaptureDeviceEntry> devices;  // from ListCaptureDevices
  bool devices_listed = false;
  int device_index = 0;
  session::JobHandle open_job;  // building a source on a worker
  int source_revision = -1;     // the session's source the panel state belongs to
  bool paused = false;
  int seek_frame = 0;
  int64_t stop_at_frame = -1;     // paused seek: stop once this frame has arrived
  SessionStats stats;             // refreshed every frame
  std::deque<float> fps_history;  // for the sparkline
  std::string record_dir;         // where the next take goes (the take itself is the session's source())
};

// Opens the source of `request` (Session::OpenSource, which finishes a take being recorded first).
void SubmitOpenSource(Studio& studio, const SourceRequest& request);
// Closes the session's source (Session::CloseSource finishes a take being recorded first).
void CloseSource(Studio& studio);

// Draws the step's panel in the workflow column; called only while the step is shown.
void DrawCaptureStep(Studio& studio);
// Called every UI frame whatever step is shown (finishes background work, feeds live data).
void TickCaptureStep(Studio& studio);

}  // namespace facecap::app
