// The Track step over the camera images: the tracked frame itself (so the overlays belong to the
// pixels under them), the predicate mask, brushed samples, candidates, labelled markers (carried
// ones dashed), the selected marker's epipolar line in the other view, and labelling clicks.
#include <cmath>
#include <cstdint>

#include "app/studio/studio_state.h"
#include "app/studio/track_ui.h"
#include "facecap/tracking/stereo_matching.h"

namespace facecap::app {
namespace {

constexpr size_t kMaxSamples = 400000;  // per class; the LUT needs far fewer
constexpr float kPi = 3.14159265f;

ImTextureID TextureId(const ImageTexture& t) { return reinterpret_cast<ImTextureID>(static_cast<intptr_t>(t.Id())); }

ImVec2 Max(const ImagePlacement& p) { return ImVec2(p.min.x + p.scale * p.width_px, p.min.y + p.scale * p.height_px); }

// The marker's pixel in one view (detected, else predicted).
const std::optional<Eigen::Vector2d>& PixelIn(const TrackedMarker& m, View view) {
  return view == View::kLeft ? m.left_px : m.right_px;
}

void DashedCircle(ImDrawList* draw, ImVec2 c, float r, ImU32 colour, float thickness) {
  const int dashes = 10;
  for (int k = 0; k < dashes; ++k) {
    const float a0 = 2.f * kPi * k / dashes, a1 = a0 + kPi / dashes;
    draw->PathArcTo(c, r, a0, a1, 5);
    draw->PathStroke(colour, 0, thickness);
  }
}

void Label(ImDrawList* draw, ImVec2 at, const char* text, ImU32 colour) {
  const ImVec2 size = ImGui::CalcTextSize(text);
  draw->AddRectFilled(ImVec2(at.x - 2, at.y - 1), ImVec2(at.x + size.x + 2, at.y + size.y + 1),
                      IM_COL32(10, 12, 16, 170), 3.f);
  draw->AddText(at, colour, text);
}

// The right camera as "left" and vice versa, for epipolar lines drawn in the left image.
StereoRig Swapped(const StereoRig& rig) {
  StereoRig s;
  s.left = rig.right;
  s.right = rig.left;
  s.right_from_left = rig.right_from_left.Inverse();
  return s;
}

void Paint(Studio& studio, View view, const Eigen::Vector2d& px, bool positive) {
  TrackStepState& t = studio.track;
  if (!t.snapshot || !t.snapshot->has_frame) return;
  for (auto it = t.dabs.rbegin(); it != t.dabs.rend() && it - t.dabs.rbegin() < 4; ++it)
    if (it->view == view && it->positive == positive && (it->px - px).norm() < 0.5 * t.brush_radius_px) return;
  const cv::Mat& image = view == View::kLeft ? t.snapshot->frame.left : t.snapshot->frame.right;
  std::vector<cv::Vec3b>& samples = positive ? t.positive_samples : t.negative_samples;
  const int r = static_cast<int>(std::ceil(t.brush_radius_px));
  const int cx = static_cast<int>(std::lround(px.x())), cy = static_cast<int>(std::lround(px.y()));
  for (int y = cy - r; y <= cy + r; ++y)
    for (int x = cx - r; x <= cx + r; ++x)
      if (x >= 0 && y >= 0 && x < image.cols && y < image.rows && samples.size() < kMaxSamples &&
          (x - px.x()) * (x - px.x()) + (y - px.y()) * (y - px.y()) <= t.brush_radius_px * t.brush_radius_px)
        samples.push_back(image.at<cv::Vec3b>(y, x));
  t.dabs.push_back({view, px, t.brush_radius_px, positive});
}

// The nearest candidate to `px` in one view within `radius_px`, else px itself.
Eigen::Vector2d Snap(const TrackSnapshot& s, View view, const Eigen::Vector2d& px, double radius_px, bool* snapped) {
  const auto& candidates = view == View::kLeft ? s.result.left_candidates : s.result.right_candidates;
  double best = radius_px;
  Eigen::Vector2d out = px;
  *snapped = false;
  for (const MarkerCandidate& c : candidates) {
    const double d = (c.centre_px - px).norm();
    if (d < best) best = d, out = c.centre_px, *snapped = true;
  }
  return out;
}

void OnClick(Studio& studio, View view, const Eigen::Vector2d& px, int button) {
  TrackStepState& t = studio.track;
  const session::TrackingPart& tracking = studio.session.tracking();
  if (!t.snapshot || !t.snapshot->has_frame) return;
  const int n = tracking.layout.size();
  if (t.labelling) {
    std::vector<Eigen::Vector2d>& clicks = view == View::kLeft ? t.label_left : t.label_right;
    if (button == 1) {
      if (!clicks.empty()) clicks.pop_back();
      return;
    }
    if (view == View::kRight && !t.label_right_too) return;
    if (static_cast<int>(clicks.size()) < n) clicks.push_back(px);
    return;
  }
  if (t.tool == TrackTool::kBrush) {
    Paint(studio, view, px, button == 0 ? !t.brush_negative : false);
    return;
  }
  if (button != 0) return;
  double best = 25.0;  // image px
  for (int i = 0; i < static_cast<int>(t.snapshot->result.markers.size()); ++i) {
    const auto& p = PixelIn(t.snapshot->result.markers[i], view);
    if (p && (*p - px).norm() < best) best = (*p - px).norm(), t.selected = i;
  }
}

void DrawOverlay(Studio& studio, ImDrawList* draw, View view, const ImagePlacement& place) {
  TrackStepState& t = studio.track;
  const session::TrackingPart& tracking = studio.session.tracking();
  const TrackSnapshot* s = t.snapshot.get();
  const bool left = view == View::kLeft;
  const ImVec2 max = Max(place);
  if (s && s->has_frame && t.uploaded_serial >= 0) {
    draw->AddImage(TextureId(left ? t.frame_left : t.frame_right), place.min, max);
    if (t.mask != TrackMaskMode::kOff && !s->mask_left.empty()) {
      if (t.mask == TrackMaskMode::kMaskOnly) draw->AddRectFilled(place.min, max, IM_COL32(0, 0, 0, 190));
      draw->AddImage(TextureId(left ? t.mask_left : t.mask_right), place.min, max);
    }
  }
  // Brushed samples.
  for (const TrackBrushDab& d : t.dabs)
    if (d.view == view)
      draw->AddCircleFilled(place.ToScreen(d.px), std::max(1.5f, d.radius_px * place.scale),
                            d.positive ? IM_COL32(60, 255, 120, 110) : IM_COL32(255, 60, 60, 110), 16);
  if (!s || !s->has_frame) return;
  const TrackedFrame& r = s->result;
  if (t.show_candidates)
    for (const MarkerCandidate& c : left ? r.left_candidates : r.right_candidates) {
      const float radius = static_cast<float>(std::sqrt(c.area_px / kPi)) * place.scale + 3.f;
      draw->AddCircle(place.ToScreen(c.centre_px), radius, kOverlayCandidate, 16, 1.f);
    }
  // The selected marker's epipolar line, from its pixel in the other view.
  if (t.show_epipolar && tracking.rig && t.selected < static_cast<int>(r.markers.size())) {
    const TrackedMarker& m = r.markers[t.selected];
    const auto& other = left ? m.right_px : m.left_px;
    if (other) {
      const auto curve =
          left ? EpipolarCurveInRight(Swapped(*tracking.rig), *other) : EpipolarCurveInRight(*tracking.rig, *other);
      std::vector<ImVec2> points;
      for (const Eigen::Vector2d& p : curve) points.push_back(place.ToScreen(p));
      if (points.size() >= 2)
        draw->AddPolyline(points.data(), static_cast<int>(points.size()), IM_COL32(255, 225, 40, 170), 0, 1.5f);
    }
  }
  // Markers. Labels go outwards from the markers' centre so the two halves of the face do not collide.
  const float ring = std::max(5.f, 6.f * place.scale);
  Eigen::Vector2d centre(0, 0);
  int shown = 0;
  for (const TrackedMarker& m : r.markers)
    if (const auto& px = PixelIn(m, view); px && m.status != MarkerStatus::kLost) centre += *px, ++shown;
  if (shown) centre /= shown;
  std::vector<ImVec4> placed;  // label rectangles (x0, y0, x1, y1)
  for (int i = 0; i < static_cast<int>(r.markers.size()); ++i) {
    const TrackedMarker& m = r.markers[i];
    const auto& px = PixelIn(m, view);
    if (!px || m.status == MarkerStatus::kLost) continue;
    const ImVec2 c = place.ToScreen(*px);
    const bool seen = left ? m.seen_left : m.seen_right;
    const bool anchor = i < tracking.layout.size() && tracking.layout.markers[i].anchor;
    const ImU32 colour = m.status == MarkerStatus::kTracked && seen ? kOverlayTracked : kOverlayCarried;
    if (m.status == MarkerStatus::kTracked && seen) {
      if (anchor)
        draw->AddRect(ImVec2(c.x - ring, c.y - ring), ImVec2(c.x + ring, c.y + ring), colour, 0, 0, 2.f);
      else
        draw->AddCircle(c, ring, colour, 20, 2.f);
    } else {
      DashedCircle(draw, c, ring + 1, colour, 2.f);
    }
    if (i == t.selected) draw->AddCircle(c, ring + 5, kOverlaySelected, 24, 2.f);
    if (t.show_labels && i < tracking.layout.size()) {
      const char* name = tracking.layout.markers[i].name.c_str();
      const ImVec2 size = ImGui::CalcTextSize(name);
      const bool to_left = px->x() < centre.x() - 2;
      const float x = to_left ? c.x - ring - 4 - size.x : c.x + ring + 4;
      // Slide down, then up, past labels already placed.
      ImVec2 at(x, c.y - size.y * 0.5f);
      for (int k = 0; k < 7; ++k) {
        const float dy = static_cast<float>((k + 1) / 2) * (size.y + 2) * (k % 2 ? 1.f : -1.f);  // 0, 1, 1, 2, 2, ...
        const ImVec4 rect(x - 2, c.y - size.y * 0.5f + dy - 1, x + size.x + 2, c.y + size.y * 0.5f + dy + 1);
        bool overlaps = false;
        for (const ImVec4& o : placed) overlaps |= rect.x < o.z && o.x < rect.z && rect.y < o.w && o.y < rect.w;
        if (!overlaps) {
          at = ImVec2(x, rect.y + 1);
          placed.push_back(rect);
          break;
        }
      }
      if (std::abs(at.y + size.y * 0.5f - c.y) > 1)
        draw->AddLine(ImVec2(to_left ? at.x + size.x : at.x, at.y + size.y * 0.5f), c, IM_COL32(200, 200, 200, 120));
      Label(draw, at, name, i == t.selected ? kOverlaySelected : colour);
    }
  }
  // Labelling clicks and the next marker to click.
  if (t.labelling) {
    const auto& clicks = left ? t.label_left : t.label_right;
    for (size_t k = 0; k < clicks.size(); ++k) {
      bool snapped = false;
      const ImVec2 c = place.ToScreen(Snap(*s, view, clicks[k], 10.0, &snapped));
      draw->AddCircleFilled(c, 4.f, snapped ? kOverlayClick : IM_COL32(255, 80, 80, 255));
      if (k < static_cast<size_t>(tracking.layout.size()))
        Label(draw, ImVec2(c.x + 7, c.y - 7), tracking.layout.markers[k].name.c_str(), kOverlayClick);
    }
    const ImVec2 mouse = ImGui::GetIO().MousePos;
    const bool active = left || t.label_right_too;
    if (active && place.Contains(mouse) && clicks.size() < static_cast<size_t>(tracking.layout.size())) {
      bool snapped = false;
      const Eigen::Vector2d target = Snap(*s, view, place.ToImage(mouse), 10.0, &snapped);
      if (snapped) draw->AddCircle(place.ToScreen(target), ring + 3, kOverlayClick, 20, 1.5f);
      Label(draw, ImVec2(mouse.x + 14, mouse.y + 10), tracking.layout.markers[clicks.size()].name.c_str(),
            kOverlayClick);
    }
    const char* banner = left ? "FROZEN  -  labelling by clicks"
                              : (t.label_right_too ? "FROZEN" : "FROZEN  -  matched by epipolar lines");
    Label(draw, ImVec2(place.min.x + 8, max.y - 24), banner, IM_COL32(120, 210, 255, 255));
  }
  if (t.freeze && !t.labelling)
    Label(draw, ImVec2(place.min.x + 8, max.y - 24), "FROZEN", IM_COL32(120, 210, 255, 255));
  // Brush cursor, and right-drag painting of background samples.
  if (t.tool == TrackTool::kBrush && !t.labelling) {
    const ImVec2 mouse = ImGui::GetIO().MousePos;
    if (place.Contains(mouse) && ImGui::IsWindowHovered()) {
      draw->AddCircle(mouse, std::max(2.f, t.brush_radius_px * place.scale), IM_COL32(255, 255, 255, 200), 20, 1.f);
      if (ImGui::IsMouseDragging(ImGuiMouseButton_Right, 1.f)) Paint(studio, view, place.ToImage(mouse), false);
    }
  }
  // Heads-up figures.
  char hud[128];
  if (left) {
    int tracked = 0, carried = 0;
    for (const TrackedMarker& m : r.markers)
      tracked += m.status == MarkerStatus::kTracked, carried += m.status == MarkerStatus::kCarried;
    std::snprintf(hud, sizeof(hud), "LEFT  %d/%d tracked  %d carried  %zu candidates", tracked,
                  static_cast<int>(r.markers.size()), carried, r.left_candidates.size());
  } else {
    std::snprintf(hud, sizeof(hud), "RIGHT  %zu candidates  frame %lld", r.right_candidates.size(),
                  static_cast<long long>(r.index));
  }
  Label(draw, ImVec2(place.min.x + 8, place.min.y + 6), hud, IM_COL32(230, 232, 236, 255));
  if (!r.template_initialised && !t.labelling)
    Label(draw, ImVec2(place.min.x + 8, place.min.y + 26), "template not initialised", IM_COL32(255, 200, 80, 255));
}

}  // namespace

void SetTrackStereoHooks(Studio& studio) {
  TrackStepState& t = studio.track;
  if (t.snapshot && t.snapshot->has_frame && t.snapshot->serial != t.uploaded_serial) {
    t.frame_left.Upload(t.snapshot->frame.left);
    t.frame_right.Upload(t.snapshot->frame.right);
    if (!t.snapshot->mask_left.empty()) {
      t.mask_left.Upload(t.snapshot->mask_left);
      t.mask_right.Upload(t.snapshot->mask_right);
    }
    t.uploaded_serial = t.snapshot->serial;
  }
  studio.stereo_hooks.overlay = [&studio](ImDrawList* draw, View view, const ImagePlacement& place) {
    DrawOverlay(studio, draw, view, place);
  };
  studio.stereo_hooks.clicked = [&studio](View view, const Eigen::Vector2d& px, int button) {
    OnClick(studio, view, px, button);
  };
  studio.stereo_hooks.dragged = [&studio](View view, const Eigen::Vector2d& px) {
    TrackStepState& t = studio.track;
    if (t.tool == TrackTool::kBrush && !t.labelling) Paint(studio, view, px, !t.brush_negative);
  };
}

}  // namespace facecap::app
