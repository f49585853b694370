#include "app/studio/stereo_view.h"

#include <cstdint>

#include "app/studio/studio_state.h"

namespace facecap::app {

void DrawStereoView(Studio& studio, float x, float y, float width, float height) {
  ImGui::SetNextWindowPos(ImVec2(x, y));
  ImGui::SetNextWindowSize(ImVec2(width, height));
  ImGui::Begin(
      "Cameras", nullptr,
      ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoScrollbar);
  StereoPreview& preview = studio.preview;
  if (preview.left.Empty()) {
    ImGui::TextDisabled("No camera images yet: open a source in the Capture step.");
    ImGui::End();
    return;
  }
  ImGui::Text("Frame %lld   left | right", static_cast<long long>(preview.frame.index));
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const float gap = 8.f;
  const float image_w = (avail.x - gap) / 2.f;
  const float scale = std::min(image_w / preview.left.Width(), avail.y / preview.left.Height());
  ImDrawList* draw = ImGui::GetWindowDrawList();
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  ImageTexture* textures[2] = {&preview.left, &preview.right};
  for (int v = 0; v < 2; ++v) {
    ImageTexture& tex = *textures[v];
    if (tex.Empty()) continue;
    ImagePlacement place;
    place.min = ImVec2(origin.x + v * (image_w + gap), origin.y);
    place.scale = scale;
    place.width_px = tex.Width();
    place.height_px = tex.Height();
    ImGui::SetCursorScreenPos(place.min);
    ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(tex.Id())),
                 ImVec2(scale * tex.Width(), scale * tex.Height()));
    const bool hovered = ImGui::IsItemHovered();
    draw->PushClipRect(place.min, ImVec2(place.min.x + scale * tex.Width(), place.min.y + scale * tex.Height()), true);
    if (studio.stereo_hooks.overlay) studio.stereo_hooks.overlay(draw, static_cast<View>(v), place);
    draw->PopClipRect();
    if (hovered) {
      const Eigen::Vector2d px = place.ToImage(ImGui::GetIO().MousePos);
      for (int button = 0; button < 2; ++button)
        if (ImGui::IsMouseClicked(button) && studio.stereo_hooks.clicked)
          studio.stereo_hooks.clicked(static_cast<View>(v), px, button);
      if (ImGui::IsMouseDragging(ImGuiMouseButton_Left, 1.f) && studio.stereo_hooks.dragged)
        studio.stereo_hooks.dragged(static_cast<View>(v), px);
    }
  }
  ImGui::End();
}

void PumpPreviewFrames(Studio& studio) {
  StereoPreview& preview = studio.preview;
  if (preview.source_revision != studio.session.source().revision) {  // another source (or none)
    preview.source_revision = studio.session.source().revision;
    preview.last_index = -1;
  }
  if (!studio.session.capture()) return;
  if (studio.session.capture()->LatestFrame(&studio.preview.frame, &studio.preview.last_index)) {
    studio.preview.clock.Observe(studio.preview.frame.left_time_s, perform::SteadyClockNowS());
    studio.preview.left.Upload(studio.preview.frame.left);
    studio.preview.right.Upload(studio.preview.frame.right);
    studio.preview.frame_is_new = true;
  }
}

}  // namespace facecap::app
