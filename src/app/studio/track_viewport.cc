// The Track step in the 3D viewport: the tracked markers and the head-frame axes drawn on the face
// mesh. The mesh is in its own frame (+X subject's left, +Y up, +Z out of the face); the head
// frame has the same axes but its origin at the anchors' centre, so the markers are placed by a
// rigid fit (Kabsch/Horn) of the neutral anchors to the layout's canonical anchor positions.
// Before a neutral exists, each frame's tracked markers are fitted to the layout instead.
#include <cmath>

#include "app/studio/studio_state.h"
#include "app/studio/track_ui.h"
#include "facecap/tracking/head_frame.h"

namespace facecap::app {
namespace {

Eigen::Vector3f F(const Eigen::Vector3d& v) { return v.cast<float>(); }

const Eigen::Vector4f kTracked(0.27f, 0.90f, 0.47f, 1.f);
const Eigen::Vector4f kCarried(1.f, 0.59f, 0.12f, 1.f);
const Eigen::Vector4f kSelected(1.f, 0.88f, 0.16f, 1.f);
const Eigen::Vector4f kNeutral(0.75f, 0.78f, 0.85f, 0.9f);

// mesh_from_head from the neutral anchors (head frame) and the layout's anchors (mesh frame).
std::optional<Rigid3d> MeshFromHead(const MarkerLayout& layout, const TrackSnapshot& s) {
  if (!s.neutral_ready) return std::nullopt;
  std::vector<Eigen::Vector3d> in_head, in_mesh;
  for (int a : layout.AnchorIndices())
    if (a < static_cast<int>(s.neutral_in_head.size()) && s.neutral_in_head[a].allFinite())
      in_head.push_back(s.neutral_in_head[a]), in_mesh.push_back(layout.markers[a].position_mm);
  const auto fit = FitRigid(in_head, in_mesh);
  if (!fit) return std::nullopt;
  return fit->b_from_a;
}

// mesh_from_camera from this frame's tracked markers (no neutral yet).
std::optional<Rigid3d> MeshFromCameraNow(const MarkerLayout& layout, const TrackSnapshot& s) {
  std::vector<Eigen::Vector3d> in_camera, in_mesh;
  for (int i = 0; i < static_cast<int>(s.result.markers.size()) && i < layout.size(); ++i) {
    const TrackedMarker& m = s.result.markers[i];
    if (m.status == MarkerStatus::kTracked && m.point_in_left_mm)
      in_camera.push_back(*m.point_in_left_mm), in_mesh.push_back(layout.markers[i].position_mm);
  }
  const auto fit = FitRigid(in_camera, in_mesh);
  if (!fit) return std::nullopt;
  return fit->b_from_a;
}

void Axes(OverlayRenderer& o, const Rigid3d& mesh_from_frame, float length_mm) {
  const Eigen::Vector3f origin = F(mesh_from_frame.t_mm);
  const Eigen::Vector4f colours[] = {{0.95f, 0.3f, 0.3f, 1.f}, {0.3f, 0.9f, 0.35f, 1.f}, {0.35f, 0.55f, 1.f, 1.f}};
  for (int a = 0; a < 3; ++a) o.Line(origin, origin + length_mm * F(mesh_from_frame.R.col(a)), colours[a]);
  o.Point(origin, Eigen::Vector4f(1, 1, 1, 1), 6.f);
}

void DrawMarkers3d(Studio& studio, OverlayRenderer& o) {
  TrackStepState& t = studio.track;
  if (!t.snapshot || !t.snapshot->has_frame) return;
  const TrackSnapshot& s = *t.snapshot;
  const auto mesh_from_head = MeshFromHead(studio.session.tracking().layout, s);
  const bool camera_view = t.viewport_frame == TrackViewportFrame::kCamera;
  std::optional<Rigid3d> mesh_from_camera;
  if (mesh_from_head && camera_view && t.camera_from_head_ref)
    mesh_from_camera = *mesh_from_head * t.camera_from_head_ref->Inverse();
  if (!mesh_from_head) mesh_from_camera = MeshFromCameraNow(studio.session.tracking().layout, s);
  const bool use_head = mesh_from_head && !camera_view;
  if (!use_head && !mesh_from_camera) return;

  // Neutral positions and divergence vectors (head frame only).
  if (use_head)
    for (size_t i = 0; i < s.neutral_in_head.size(); ++i)
      if (s.neutral_in_head[i].allFinite()) o.Point(F(*mesh_from_head * s.neutral_in_head[i]), kNeutral, 4.f);
  for (int i = 0; i < static_cast<int>(s.result.markers.size()); ++i) {
    const TrackedMarker& m = s.result.markers[i];
    std::optional<Eigen::Vector3d> p;
    if (use_head && m.point_in_head_mm)
      p = *mesh_from_head * *m.point_in_head_mm;
    else if (!use_head && m.point_in_left_mm)
      p = *mesh_from_camera * *m.point_in_left_mm;
    if (!p || m.status == MarkerStatus::kLost) continue;
    const bool selected = i == t.selected;
    const Eigen::Vector4f colour = selected ? kSelected : m.status == MarkerStatus::kTracked ? kTracked : kCarried;
    o.Point(F(*p), colour, selected ? 13.f : 9.f);
    if (use_head && t.show_divergence && i < static_cast<int>(s.neutral_in_head.size()) &&
        s.neutral_in_head[i].allFinite()) {
      const Eigen::Vector3d n = *mesh_from_head * s.neutral_in_head[i];
      // Drawn 3x longer than the true divergence so millimetres read on a whole face.
      o.Line(F(n), F(n + 3.0 * (*p - n)), Eigen::Vector4f(1.f, 0.85f, 0.3f, 0.9f));
    }
  }
  // Head-frame axes: fixed in the head view, moving with the head in the camera view.
  if (use_head)
    Axes(o, *mesh_from_head, 40.f);
  else if (mesh_from_camera && s.result.camera_from_head)
    Axes(o, *mesh_from_camera * *s.result.camera_from_head, 40.f);
}

}  // namespace

void SetTrackViewportHooks(Studio& studio) {
  studio.viewport_hooks.overlay = [&studio](OverlayRenderer& o) { DrawMarkers3d(studio, o); };
}

}  // namespace facecap::app
