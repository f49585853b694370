// Everything the studio's panels read and edit. Panels edit this state and submit jobs; the
// computing is done by the core library.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/studio/gl_renderer.h"
#include "app/studio/jobs.h"
#include "app/studio/log.h"
#include "app/studio/orbit_camera.h"
#include "app/studio/recent_files.h"
#include "facecap/core/mesh.h"
#include "facecap/core/mesh_io.h"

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

// Panels (src/app/studio/panels.cc, viewport.cc).
void DrawMenuBar(Studio& studio, bool* quit);
void DrawWorkflowColumn(Studio& studio, float x, float y, float width, float height);
void DrawLogStrip(Studio& studio, float x, float y, float width, float height);
void DrawViewport(Studio& studio, float x, float y, float width, float height);
void DrawErrorModal(Studio& studio);

}  // namespace facecap::app
