// The project's camera sources as a request (what the Capture panel or a --source spec asks for),
// and how one is built.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "facecap/capture/capture_session.h"
#include "facecap/core/camera.h"

namespace facecap {
class PlaybackSource;
}

namespace facecap::session {

// Which kind of source the panel opens.
enum class SourceChoice { kSyntheticSubject = 0, kSyntheticTarget, kDevices, kTake, kFiles };

// What the user asks for: turned into a source by MakeSource.
struct SourceRequest {
  SourceChoice choice = SourceChoice::kSyntheticSubject;
  int seed = 1;
  bool occluder = false;                  // synthetic subject: a hand passes in front of the face
  bool muscles = true;                    // synthetic subject: the default face performs (else rigid motion)
  int frames = 300;                       // synthetic subject: frames before it loops
  float noise_sigma = 2.f;                // synthetic: sensor noise, grey levels
  std::string target_spec = "circles30";  // synthetic target
  int target_hold_frames = 10, target_move_frames = 6;  // synthetic target: frames still / gliding per pose
  std::string device_spec;                              // "uvc:0,1", "dc1394:..."
  int width_px = 640, height_px = 480;                  // live cameras
  double rate_hz = 30;                                  // live cameras; image sequences use it as their rate
  std::string take_dir;
  std::string left_path, right_path;  // two videos or two image patterns
  bool loop = true;
  bool recorded_rate = true;  // finite sources: play at the recorded rate (else as fast as possible)
  // Record a take from the very first frame (`facecap record`): the writer's options. The take's
  // metadata carries a synthetic source's true rig. A folder that cannot be used puts the capture
  // in its error state with the message.
  std::optional<TakeWriterOptions> record_from_start;
};

// A source ready to start, with what the panel shows about it.
struct BuiltSource {
  std::unique_ptr<CaptureSession> session;
  PlaybackSource* playback = nullptr;  // inside session, when the source is finite
  std::string label;
  std::optional<StereoRig> truth_rig;  // synthetic sources: the rig that rendered them
};

// Builds (does not start) the source; may take a second (the synthetic subject loads the face).
// Throws facecap::Error with a message the user can act on.
BuiltSource MakeSource(const SourceRequest& request);

// Parses a --source spec into a request: "synth[:SEED]", "synth-occluded[:SEED]",
// "synth-target[:TARGET_SPEC]", "take:DIR", "files:L,R", "uvc:..", "dc1394..". Throws facecap::Error.
SourceRequest ParseSourceRequest(const std::string& spec);

}  // namespace facecap::session
