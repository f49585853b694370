// The studio: views over the project's Session. The Session owns the project's state and changes it
// through named operations; each step keeps only its own view state (what is selected, which page,
// what is typed) and reads the Session. No step reads or writes another step's state.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/studio/calibrate_step.h"
#include "app/studio/capture_step.h"
#include "app/studio/export_step.h"
#include "app/studio/face_display.h"
#include "app/studio/face_step.h"
#include "app/studio/gl_renderer.h"
#include "app/studio/map_step.h"
#include "app/studio/orbit_camera.h"
#include "app/studio/perform_step.h"
#include "app/studio/recent_files.h"
#include "app/studio/stereo_view.h"
#include "app/studio/track_step.h"
#include "facecap/capture/capture_session.h"
#include "facecap/core/camera.h"
#include "facecap/core/mesh.h"
#include "facecap/core/mesh_io.h"
#include "facecap/core/pick.h"
#include "facecap/perform/frame_latency.h"
#include "facecap/session/session.h"

struct ImDrawList;

namespace facecap::app {

using session::JobContext;
using session::JobHandle;
using session::JobQueue;
using session::Log;
using session::LogLevel;

enum class Step { kCapture, kCalibrate, kTrack, kFace, kMap, kPerform, kExport };
inline constexpr const char* kStepNames[] = {"Capture", "Calibrate", "Track", "Face", "Map", "Perform", "Export"};
inline constexpr int kStepCount = 7;

// The latest camera frame shown by the Capture, Calibrate and Track steps.
struct StereoPreview {
  StereoFrame frame;  // the pixels, for steps that process them
  int64_t last_index = -1;
  int source_revision = -1;     // the session's source the frame came from
  bool frame_is_new = false;    // set when a frame arrives; steps that consume frames clear it
  perform::CaptureClock clock;  // the source's timestamps on the host's steady clock (latency)
  ImageTexture left, right;
};

// Set by the active step each frame: what it draws over the 3D viewport, and vertex clicks.
struct ViewportHooks {
  std::function<void(OverlayRenderer&)> overlay;
  std::function<void(const PickHit&)> picked;                  // a click on the surface
  std::function<void(const std::optional<PickHit>&)> hovered;  // the mouse over the surface (or not)
  // 2D drawing over the viewport image (labels); to_screen maps a mesh point (mm) to screen
  // pixels, nullopt when behind the camera.
  using ToScreen = std::function<std::optional<Eigen::Vector2f>(const Eigen::Vector3f&)>;
  std::function<void(ImDrawList*, const ToScreen&)> labels;
};

// What the central area shows for a step.
enum class CentralView { kViewport, kCameras, kCamerasAndViewport };

struct ViewSettings {
  bool wireframe = false;
  std::optional<int> picked_vertex;
  OrbitCamera camera;
};

struct Studio {
  session::Session session;
  Log& log = session.log();
  JobQueue& jobs = session.jobs();  // the views' own background work (detection, colour training)
  RecentFiles recent;
  Step step = Step::kFace;
  FaceDisplay face;  // the session's face as drawn this frame
  ViewSettings view;
  StereoPreview preview;         // the session's source's latest frame
  StereoViewHooks stereo_hooks;  // reset every frame; the active step sets them
  ViewportHooks viewport_hooks;  // likewise
  // Each step's view state.
  CaptureStepState capture;
  CalibrateStepState calibrate;
  TrackStepState track;
  FaceStepState face_step;
  MapStepState map;
  PerformStepState perform;
  ExportStepState export_step;
  // Mesh-open form state.
  std::string mesh_path_field;
  MeshUnits units = MeshUnits::kAuto;
  float extra_scale = 1.f;
  // Renderers (created after the GL context).
  std::unique_ptr<MeshRenderer> mesh_renderer;
  std::unique_ptr<OverlayRenderer> overlay;
  std::unique_ptr<Framebuffer> viewport_target;
  bool renderer_ok = false;
};

// Loads a mesh with the form's units and scale (Session::LoadMesh).
void SubmitLoadMesh(Studio& studio, const std::string& path);

// What the central area shows while `step` is active.
CentralView CentralViewFor(Step step);
// Copies a newer frame from the live source into the preview textures (once per UI frame).
void PumpPreviewFrames(Studio& studio);
// Draws the active step's panel; ticks every step.
void DrawActiveStep(Studio& studio);
void TickSteps(Studio& studio);
// The mesh form: path, units, scale, and what is loaded.
void DrawMeshSection(Studio& studio);

// Panels (src/app/studio/panels.cc, viewport.cc).
void DrawMenuBar(Studio& studio, bool* quit);
void DrawWorkflowColumn(Studio& studio, float x, float y, float width, float height);
void DrawLogStrip(Studio& studio, float x, float y, float width, float height);
void DrawViewport(Studio& studio, float x, float y, float width, float height);
void DrawErrorModal(Studio& studio);

}  // namespace facecap::app
