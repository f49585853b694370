// The central 3D viewport: the face drawn offscreen and shown as an image; orbit (left drag),
// pan (right or middle drag), zoom (wheel), pick a vertex (left click), reset view.
#include <imgui.h>

#include <cstdint>

#include "app/studio/studio_state.h"
#include "facecap/core/pick.h"

namespace facecap::app {
namespace {

void HandleMouse(Studio& studio, const ImVec2& image_min, const ImVec2& size) {
  ImGuiIO& io = ImGui::GetIO();
  OrbitCamera& camera = studio.view.camera;
  if (!ImGui::IsItemHovered()) return;
  if (io.MouseWheel != 0.f) camera.Zoom(io.MouseWheel);
  if (ImGui::IsMouseDragging(ImGuiMouseButton_Left, 3.f)) camera.Orbit(io.MouseDelta.x, io.MouseDelta.y);
  if (ImGui::IsMouseDragging(ImGuiMouseButton_Right, 3.f) || ImGui::IsMouseDragging(ImGuiMouseButton_Middle, 3.f))
    camera.Pan(io.MouseDelta.x, io.MouseDelta.y, size.y);
  // A click is a release without a drag.
  if (ImGui::IsMouseReleased(ImGuiMouseButton_Left) && ImGui::GetMouseDragDelta(ImGuiMouseButton_Left, 0.f).x == 0.f &&
      ImGui::GetMouseDragDelta(ImGuiMouseButton_Left, 0.f).y == 0.f) {
    Eigen::Vector3f origin, direction;
    camera.Ray(io.MousePos.x - image_min.x, io.MousePos.y - image_min.y, size.x, size.y, &origin, &direction);
    const auto hit = PickVertex(studio.face.positions_mm, studio.session.face().rest.triangles, origin, direction);
    studio.view.picked_vertex = hit ? std::optional<int>(hit->vertex) : std::nullopt;
    if (hit && studio.viewport_hooks.picked) studio.viewport_hooks.picked(*hit);
  } else if (studio.viewport_hooks.hovered && !ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
    Eigen::Vector3f origin, direction;
    camera.Ray(io.MousePos.x - image_min.x, io.MousePos.y - image_min.y, size.x, size.y, &origin, &direction);
    studio.viewport_hooks.hovered(
        PickVertex(studio.face.positions_mm, studio.session.face().rest.triangles, origin, direction));
  }
}

void BuildOverlay(Studio& studio) {
  OverlayRenderer& overlay = *studio.overlay;
  overlay.Clear();
  if (studio.view.picked_vertex && *studio.view.picked_vertex < studio.session.face().rest.VertexCount()) {
    const Eigen::Vector3f& p = studio.face.positions_mm[*studio.view.picked_vertex];
    overlay.Point(p, Eigen::Vector4f(1.f, 0.85f, 0.1f, 1.f), 11.f);
    const Eigen::Vector3f n = studio.face.normals[*studio.view.picked_vertex];
    overlay.Line(p, p + 12.f * n, Eigen::Vector4f(1.f, 0.85f, 0.1f, 1.f));
  }
  if (studio.viewport_hooks.overlay) studio.viewport_hooks.overlay(overlay);
}

}  // namespace

void DrawViewport(Studio& studio, float x, float y, float width, float height) {
  ImGui::SetNextWindowPos(ImVec2(x, y));
  ImGui::SetNextWindowSize(ImVec2(width, height));
  ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(6, 6));
  ImGui::Begin("Viewport", nullptr,
               ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                   ImGuiWindowFlags_NoScrollbar | ImGuiWindowFlags_NoScrollWithMouse);
  ImGui::Checkbox("Wireframe", &studio.view.wireframe);
  ImGui::SameLine();
  if (ImGui::Button("Reset view")) studio.view.camera.Reset();
  ImGui::SameLine();
  if (studio.view.picked_vertex) {
    const Eigen::Vector3f& p = studio.face.positions_mm[*studio.view.picked_vertex];
    ImGui::Text("Vertex %d  (%.1f, %.1f, %.1f) mm", *studio.view.picked_vertex, p.x(), p.y(), p.z());
  } else {
    ImGui::TextDisabled("Click the face to pick a vertex; drag to orbit, right-drag to pan, wheel to zoom");
  }

  const ImVec2 size = ImGui::GetContentRegionAvail();
  if (studio.renderer_ok && size.x > 8 && size.y > 8) {
    FaceDisplay& face = studio.face;
    if (face.mesh_dirty) {
      studio.mesh_renderer->SetMesh(face.positions_mm, face.normals, studio.session.face().rest.triangles);
      face.mesh_dirty = face.geometry_dirty = false;
    } else if (face.geometry_dirty) {
      studio.mesh_renderer->UpdateGeometry(face.positions_mm, face.normals);
      face.geometry_dirty = false;
    }
    Framebuffer& target = *studio.viewport_target;
    target.Resize(static_cast<int>(size.x), static_cast<int>(size.y));
    target.Bind();
    // A soft vertical gradient backdrop would need a pass; a calm studio grey reads well.
    glClearColor(0.19f, 0.20f, 0.23f, 1.f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    const Eigen::Matrix4f view = studio.view.camera.View();
    const Eigen::Matrix4f proj = studio.view.camera.Projection(size.x / size.y);
    studio.mesh_renderer->Draw(view, proj, studio.view.wireframe);
    BuildOverlay(studio);
    studio.overlay->Draw(view, proj, true);
    Framebuffer::BindDefault();
    const ImVec2 image_min = ImGui::GetCursorScreenPos();
    ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(target.ColourTexture())), size, ImVec2(0, 1),
                 ImVec2(1, 0));
    if (studio.viewport_hooks.labels) {
      const Eigen::Matrix4f clip_from_mesh = proj * view;
      const ViewportHooks::ToScreen to_screen = [&](const Eigen::Vector3f& p) -> std::optional<Eigen::Vector2f> {
        const Eigen::Vector4f c = clip_from_mesh * Eigen::Vector4f(p.x(), p.y(), p.z(), 1.f);
        if (c.w() <= 1e-6f) return std::nullopt;
        return Eigen::Vector2f(image_min.x + (0.5f + 0.5f * c.x() / c.w()) * size.x,
                               image_min.y + (0.5f - 0.5f * c.y() / c.w()) * size.y);
      };
      ImDrawList* draw = ImGui::GetWindowDrawList();
      draw->PushClipRect(image_min, ImVec2(image_min.x + size.x, image_min.y + size.y), true);
      studio.viewport_hooks.labels(draw, to_screen);
      draw->PopClipRect();
    }
    HandleMouse(studio, image_min, size);
  } else if (!studio.renderer_ok) {
    ImGui::TextColored(ImVec4(1, 0.5f, 0.4f, 1), "The 3D viewport is off (see the log).");
  }
  ImGui::End();
  ImGui::PopStyleVar();
}

}  // namespace facecap::app
