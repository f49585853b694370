// The Capture step of the studio's workflow: its panel (left column) and its per-frame work.
// Opens the shared source (studio.source): the synthetic subject, a synthetic calibration target,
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

namespace facecap {
class PlaybackSource;
}

namespace facecap::app {

struct Studio;

// Which kind of source the panel opens.
enum class SourceChoice { kSyntheticSubject = 0, kSyntheticTarget, kDevices, kTake, kFiles };

// What the user asks for: turned into a source by MakeStudioSource (capture_sources.cc).
struct SourceRequest {
  SourceChoice choice = SourceChoice::kSyntheticSubject;
  int seed = 1;
  bool occluder = false;      // synthetic subject: a hand passes in front of the face
  bool muscles = true;        // synthetic subject: the default face performs (else rigid motion)
  int frames = 300;           // synthetic subject: frames before it loops
  float noise_sigma = 2.f;    // synthetic: sensor noise, grey levels
  std::string target_spec = "circles30";  // synthetic target
  int target_hold_frames = 10, target_move_frames = 6;  // synthetic target: frames still / gliding per pose
  std::string device_spec;    // "uvc:0,1", "dc1394:..."
  int width_px = 640, height_px = 480, rate_hz = 30;  // live cameras
  std::string take_dir;
  std::string left_path, right_path;  // two videos or two image patterns
  bool loop = true;
  bool recorded_rate = true;  // finite sources: play at the recorded rate (else as fast as possible)
};

// What the Capture step keeps between frames.
struct CaptureStepState {
  SourceRequest request;
  std::vector<CaptureDeviceEntry> devices;  // from ListCaptureDevices
  bool devices_listed = false;
  int device_index = 0;
  bool opening = false;                     // a source is being built on a worker
  std::string source_label;                 // what is open, for the panel
  PlaybackSource* playback = nullptr;       // the open source when it is finite (owned by studio.source)
  std::optional<StereoRig> truth_rig;       // synthetic sources: the rig that rendered them
  bool paused = false;
  int seek_frame = 0;
  int64_t stop_at_frame = -1;               // paused seek: stop once this frame has arrived
  SessionStats stats;                       // refreshed every frame
  std::deque<float> fps_history;            // for the sparkline
  std::string record_dir;                   // where the next take goes
  std::string last_take_dir;
  TakeWriterStats last_take;
};

// Opens `spec` at start-up (--source): "synth[:SEED]", "synth-occluded[:SEED]",
// "synth-target[:TARGET_SPEC]", or anything MakeSourceFromSpec takes. Errors go to the log.
void OpenSourceFromSpec(Studio& studio, const std::string& spec);
// Builds the source of `request` on a worker and makes it studio.source (started) when done.
void SubmitOpenSource(Studio& studio, const SourceRequest& request);
// Stops and closes studio.source.
void CloseSource(Studio& studio);

// Draws the step's panel in the workflow column; called only while the step is shown.
void DrawCaptureStep(Studio& studio);
// Called every UI frame whatever step is shown (finishes background work, feeds live data).
void TickCaptureStep(Studio& studio);

}  // namespace facecap::app
