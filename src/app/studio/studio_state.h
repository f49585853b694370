// Everything the studio's panels read and edit. Panels edit this state and submit jobs; the
// computing is done by the core library.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/studio/calibrate_step.h"
#include "app/studio/capture_step.h"
#include "app/studio/export_step.h"
#include "app/studio/face_step.h"
#include "app/studio/gl_renderer.h"
#include "app/studio/jobs.h"
#include "app/studio/log.h"
#include "app/studio/map_step.h"
#include "app/studio/orbit_camera.h"
#include "app/studio/perform_step.h"
#include "app/studio/recent_files.h"
#include "app/studio/stereo_view.h"
#include "app/studio/track_step.h"
#include "app/studio/tracked_markers.h"
#include "facecap/capture/capture_session.h"
#include "facecap/core/camera.h"
#include "facecap/core/mesh.h"
#include "facecap/core/mesh_io.h"
#include "facecap/core/pick.h"
#include "facecap/perform/frame_latency.h"

struct ImDrawList;

namespace facecap::app {

enum class Step { kCapture, kCalibrate, kTrack, kFace, kMap, kPerform, kExport };
inline constexpr const char* kStepNames[] = {"Capture", "Calibrate", "Track", "Face",
                                             "Map",     "Perform",   "Export"};

// The mesh on screen: the rest shape as loaded, and what is drawn (deformed) this frame.
struct FaceDocument {
  std::string path;
  Mesh rest;
  MeshLoadReport report;
  std::vector<Eigen::Vector3f> positions_mm;  // drawn this frame
  std::vector<Eigen::Vector3f> normals;
  bool geometry_dirty = false;                // positions changed: re-upload
  bool mesh_dirty = false;                    // a new mesh: re-upload everything
};

// The latest camera frame shown by the Capture, Calibrate and Track steps.
struct StereoPreview {
  StereoFrame frame;           // the pixels, for steps that process them
  int64_t last_index = -1;
  bool frame_is_new = false;   // set when a frame arrives; steps that consume frames clear it
  perform::CaptureClock clock; // the source's timestamps on the host's steady clock (latency)
  ImageTexture left, right;
};

// Set by the active step each frame: what it draws over the 3D viewport, and vertex clicks.
struct ViewportHooks {
  std::function<void(OverlayRenderer&)> overlay;
  std::function<void(const PickHit&)> picked;          // a click on the surface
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
  Log log;
  JobQueue jobs{&log};
  RecentFiles recent;
  Step step = Step::kFace;
  FaceDocument face;
  ViewSettings view;
  // The live source shared by Capture (opens it), Calibrate and Track (read its frames).
  std::unique_ptr<CaptureSession> source;
  StereoPreview preview;
  TrackedMarkers markers;         // written by the Track step, read by Map and Perform
  // The studio's current calibrated rig (Calibrate saves or loads it; Track triangulates with it).
  std::optional<StereoRig> rig;
  std::string rig_path;
  StereoViewHooks stereo_hooks;   // reset every frame; the active step sets them
  ViewportHooks viewport_hooks;   // likewise
  // Each step's own state.
  CaptureStepState capture;
  CalibrateStepState calibrate;
  TrackStepState track;
  FaceStepState face_step;
  MapStepState map;             // also holds the marker take the Perform step plays
  PerformStepState perform;     // also holds the recorded performance the Export step writes
  ExportStepState export_step;
  // Mesh-open form state.
  std::string mesh_path_field;
  int units_choice = 0;  // index into MeshUnits (auto, mm, cm, m)
  float extra_scale = 1.f;
  // Renderers (created after the GL context).
  std::unique_ptr<MeshRenderer> mesh_renderer;
  std::unique_ptr<OverlayRenderer> overlay;
  std::unique_ptr<Framebuffer> viewport_target;
  bool renderer_ok = false;
};

// Loads a mesh on a worker thread and swaps it in when done (errors go to the log and modal).
void SubmitLoadMesh(Studio& studio, const std::string& path);
std::string DefaultFacePath();

// What the central area shows while `step` is active.
CentralView CentralViewFor(Step step);
// Copies a newer frame from the live source into the preview textures (once per UI frame).
void PumpPreviewFrames(Studio& studio);
// Draws the active step's panel; ticks every step.
void DrawActiveStep(Studio& studio);
void TickSteps(Studio& studio);
// The mesh's rest shape changed (a new mesh): steps that cache per-mesh data reset it.
void DrawMeshSection(Studio& studio);

// Panels (src/app/studio/panels.cc, viewport.cc).
void DrawMenuBar(Studio& studio, bool* quit);
void DrawWorkflowColumn(Studio& studio, float x, float y, float width, float height);
void DrawLogStrip(Studio& studio, float x, float y, float width, float height);
void DrawViewport(Studio& studio, float x, float y, float width, float height);
void DrawErrorModal(Studio& studio);

}  // namespace facecap::app
