// The facecap studio: a Dear ImGui + GLFW + OpenGL 3.3 window over the core library.
#pragma once

#include <string>
#include <vector>

namespace facecap::app {

struct StudioOptions {
  std::string mesh_path;        // empty: the default face
  std::string screenshot_path;  // non-empty: render `frames` frames, write a PNG, exit
  int frames = 3;
  double min_seconds = 0;       // screenshot: also wait this long (live sources need time to deliver)
  int width_px = 1600, height_px = 1000;
  std::string step;             // the workflow step shown first (Capture, ..., Export)
  std::string source;           // --source SPEC: a capture source opened at start (synth, uvc:0,1, take:DIR)
  std::string track_mask;       // --track-mask off|overlay|only: the Track step's colour-mask view at start
  std::string expression;       // an expression to show on the face at start (joy, anger, ...)
};

// Parses the studio's own options (--mesh, --screenshot, --frames, --size WxH, --step,
// --source SPEC, --min-seconds S, --track-mask MODE).
// Throws facecap::Error for an unknown option or a malformed value.
StudioOptions ParseStudioOptions(const std::vector<std::string>& args);

// Runs the window until closed (or until the screenshot is written). Returns the exit code.
int RunStudio(const StudioOptions& options);

}  // namespace facecap::app
