// What the Calibrate wizard draws: detections over the camera images (points, their order, the
// origin), the reason when the target is not found, the coverage of the kept views, and the
// coverage maps in the panel.
#include <imgui.h>

#include <algorithm>
#include <cmath>

#include "app/studio/calibrate_step.h"
#include "app/studio/stereo_view.h"
#include "app/studio/studio_state.h"

namespace facecap::app {
namespace {

// The detection colour: a saturated green, unlike anything in a camera image of a grey target.
constexpr ImU32 kPointColour = IM_COL32(40, 255, 120, 255);

// Ordering colours along the point sequence, red -> yellow -> green -> blue (OpenCV's habit).
ImU32 OrderColour(float t, int alpha) {
  const float h = (1.f - t) * 0.0f + t * 0.66f;
  float r, g, b;
  ImGui::ColorConvertHSVtoRGB(h, 0.85f, 1.f, r, g, b);
  return IM_COL32(static_cast<int>(r * 255), static_cast<int>(g * 255), static_cast<int>(b * 255), alpha);
}

void DrawLabel(ImDrawList* draw, ImVec2 at, ImU32 colour, const char* text) {
  const ImVec2 size = ImGui::CalcTextSize(text);
  draw->AddRectFilled(ImVec2(at.x - 4, at.y - 2), ImVec2(at.x + size.x + 4, at.y + size.y + 2), IM_COL32(0, 0, 0, 170),
                      3.f);
  draw->AddText(at, colour, text);
}

}  // namespace

void DrawCalibrationOverlay(Studio& studio, ImDrawList* draw, int camera, const ImagePlacement& place) {
  CalibrateStepState& s = studio.calibrate;
  const bool undistorted = s.undistort_preview && s.result;
  const CameraIntrinsics* intrinsics =
      undistorted ? (camera == 0 ? &s.result->rig.rig.left : &s.result->rig.rig.right) : nullptr;
  auto to_screen = [&](const Eigen::Vector2d& px) {
    return place.ToScreen(intrinsics ? intrinsics->UndistortPixel(px) : px);
  };
  const float w = place.scale * place.width_px, h = place.scale * place.height_px;
  if (undistorted && s.undistorted_index >= 0 && !s.undistorted[camera].Empty())
    draw->AddImage(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(s.undistorted[camera].Id())), place.min,
                   ImVec2(place.min.x + w, place.min.y + h));

  // Coverage of the kept views (cells tinted by how many points fell in them).
  const calib::ViewCollector* views = studio.session.calibration_views();
  if (s.show_coverage && views && s.page == WizardPage::kViews && !views->views().empty()) {
    const cv::Mat& cov = camera == 0 ? views->left_coverage() : views->right_coverage();
    int max_count = 1;
    for (int r = 0; r < cov.rows; ++r)
      for (int c = 0; c < cov.cols; ++c) max_count = std::max(max_count, cov.at<int>(r, c));
    const float cw = w / cov.cols, ch = h / cov.rows;
    for (int r = 0; r < cov.rows; ++r)
      for (int c = 0; c < cov.cols; ++c) {
        const int n = cov.at<int>(r, c);
        if (n == 0) continue;
        const int alpha = 25 + static_cast<int>(45.f * n / max_count);
        draw->AddRectFilled(ImVec2(place.min.x + c * cw + 1, place.min.y + r * ch + 1),
                            ImVec2(place.min.x + (c + 1) * cw - 1, place.min.y + (r + 1) * ch - 1),
                            IM_COL32(60, 140, 255, alpha));
      }
  }

  const calib::TargetDetection& d = camera == 0 ? s.live.left : s.live.right;
  const ImVec2 corner(place.min.x + 8, place.min.y + 8);
  if (s.live.frame_index < 0) {
    DrawLabel(draw, corner, IM_COL32(200, 200, 200, 255), "detecting...");
    return;
  }
  if (!d.found) {
    std::string text = "target not found";
    if (!d.reason.empty()) text += ": " + d.reason;
    DrawLabel(draw, corner, IM_COL32(255, 150, 90, 255), text.c_str());
    return;
  }
  const auto& pts = d.image_points_px;
  const int n = static_cast<int>(pts.size());
  const float radius = std::clamp(place.scale * 4.f, 2.5f, 6.f);
  if (s.show_ordering)
    for (int i = 0; i + 1 < n; ++i)
      draw->AddLine(to_screen(pts[i]), to_screen(pts[i + 1]),
                    OrderColour(static_cast<float>(i) / std::max(1, n - 2), 200), 1.5f);
  for (int i = 0; i < n; ++i) {
    const ImVec2 p = to_screen(pts[i]);
    draw->AddCircle(p, radius, kPointColour, 12, 2.f);
  }
  if (n > 1) {  // the target's origin and x axis, so the user sees the ordering is right
    const ImVec2 p0 = to_screen(pts[0]);
    draw->AddCircleFilled(p0, radius + 2.f, IM_COL32(255, 60, 60, 255));
    DrawLabel(draw, ImVec2(p0.x + 8, p0.y - 20), IM_COL32(255, 255, 255, 255), "0");
  }
  char text[96];
  std::snprintf(text, sizeof(text), "%d points  %.0f ms", n, s.live.seconds * 1000.0);
  DrawLabel(draw, corner, kPointColour, text);
}

void DrawCoverageMaps(const calib::ViewCollector* collector, float width) {
  const float gap = 10.f;
  const float map_w = (width - gap) / 2.f, map_h = map_w * 0.75f;
  ImDrawList* draw = ImGui::GetWindowDrawList();
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  for (int camera = 0; camera < 2; ++camera) {
    const ImVec2 min(origin.x + camera * (map_w + gap), origin.y);
    draw->AddRectFilled(min, ImVec2(min.x + map_w, min.y + map_h), IM_COL32(20, 22, 26, 255));
    if (collector) {
      const cv::Mat& cov = camera == 0 ? collector->left_coverage() : collector->right_coverage();
      const float cw = map_w / cov.cols, ch = map_h / cov.rows;
      int max_count = 1;
      for (int r = 0; r < cov.rows; ++r)
        for (int c = 0; c < cov.cols; ++c) max_count = std::max(max_count, cov.at<int>(r, c));
      for (int r = 0; r < cov.rows; ++r)
        for (int c = 0; c < cov.cols; ++c) {
          const int n = cov.at<int>(r, c);
          const float t = n == 0 ? 0.f : 0.35f + 0.65f * n / max_count;
          const ImU32 colour = n == 0 ? IM_COL32(45, 48, 54, 255)
                                      : IM_COL32(static_cast<int>(40 + 30 * t), static_cast<int>(90 + 90 * t),
                                                 static_cast<int>(150 + 105 * t), 255);
          draw->AddRectFilled(ImVec2(min.x + c * cw + 1, min.y + r * ch + 1),
                              ImVec2(min.x + (c + 1) * cw - 1, min.y + (r + 1) * ch - 1), colour, 2.f);
        }
    }
    draw->AddText(ImVec2(min.x + 4, min.y + 2), IM_COL32(220, 220, 220, 200), camera == 0 ? "left" : "right");
  }
  ImGui::Dummy(ImVec2(width, map_h));
}

}  // namespace facecap::app
