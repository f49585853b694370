// The facecap studio: a Dear ImGui + GLFW + OpenGL 3.3 window over the core library.
#pragma once

#include <string>
#include <vector>

namespace facecap::app {

struct StudioOptions {
  std::string mesh_path;        // empty: the default face
  std::string screenshot_path;  // non-empty: render `frames` frames, write a PNG, exit
  int frames = 3;
  int width_px = 1600, height_px = 1000;
  std::string step;             // the workflow step shown first (Capture, ..., Export)
  std::string track_mask;       // --track-mask off|overlay|only: the Track step's colour-mask view at start
  std::string expression;       // an expression to show on the face at start (joy, anger, ...)
  std::string source_spec;      // --source: opened at start (synth[:SEED], synth-target[:SPEC], take:DIR, ...)
  double min_seconds = 0;       // --seconds / --min-seconds: the screenshot waits at least this long
  bool calibrate_demo = false;  // --calibrate-demo: the wizard captures views by itself and solves
  std::string markers;          // a marker take (CSV, "synth", or "live" = the Track step's neutral) for Map and
                                // Perform; auto-suggest + RBF fit once the markers are there
  std::string setup_path;       // a setup file to load at start (Map step)
  std::string export_folder;    // non-empty: export all (curves, .glb, markers) there once performed
  bool fit_actor = false;       // fit the rig to the marker take (range of motion) once it is mapped
  int perform_frame = -1;       // >= 0: perform the take at start and show this recorded frame
  bool perform_run = false;     // press Run in the Perform step at start (stream the take live)
  std::string stream_url;       // --stream osc://HOST:PORT: the Perform step's Stream on at start
  std::string stream_format = "vmc";
};

// Parses the studio's own options (--mesh, --screenshot, --frames, --size WxH, --step, --expression,
// --source SPEC, --seconds S (or --min-seconds S), --calibrate-demo, --track-mask MODE,
// --markers FILE|synth, --setup FILE, --fit-actor, --perform-frame N, --perform-run, --export DIR).
// Throws facecap::Error for an unknown option or a malformed value.
StudioOptions ParseStudioOptions(const std::vector<std::string>& args);

// Runs the window until closed (or until the screenshot is written). Returns the exit code.
int RunStudio(const StudioOptions& options);

}  // namespace facecap::app
