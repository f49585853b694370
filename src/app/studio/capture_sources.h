// Builds the studio's sources from a SourceRequest (Capture panel) or a --source spec.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "app/studio/capture_step.h"
#include "facecap/capture/capture_session.h"
#include "facecap/core/camera.h"

namespace facecap::app {

// A source ready to start, with what the panel shows about it.
struct BuiltSource {
  std::unique_ptr<CaptureSession> session;
  PlaybackSource* playback = nullptr;  // inside session, when the source is finite
  std::string label;
  std::optional<StereoRig> truth_rig;  // synthetic sources: the rig that rendered them
};

// Builds (does not start) the source; may take a second (the synthetic subject loads the face).
// Throws facecap::Error with a message the user can act on.
BuiltSource MakeStudioSource(const SourceRequest& request);

// Parses a --source spec into a request: "synth[:SEED]", "synth-occluded[:SEED]",
// "synth-target[:TARGET_SPEC]", "take:DIR", "files:L,R", "uvc:..", "dc1394..". Throws facecap::Error.
SourceRequest ParseSourceRequest(const std::string& spec);

}  // namespace facecap::app
