// Test helper: a "face" of 12 sticker markers (the paper's layout, 4 anchors) moving rigidly and
// deforming, rendered as anti-aliased discs through a known StereoRig, with known truth.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <set>

#include "facecap/tracking/colour_presets.h"
#include "facecap/tracking/marker_layout.h"
#include "synthetic_images.h"

namespace facecap::testing {

inline MarkerLayout PaperLayout() {
  MarkerLayout l;
  l.name = "test-12";
  auto add = [&](const char* name, bool anchor, double x, double y, double z) {
    l.markers.push_back({name, anchor, "blue", Eigen::Vector3d(x, y, z)});
  };
  add("forehead", true, 0, 62, 88);
  add("brow_l", false, 28, 45, 86);
  add("brow_r", false, -28, 45, 86);
  add("eye_outer_l", true, 47, 30, 62);
  add("eye_outer_r", true, -47, 30, 62);
  add("cheek_l", false, 40, -2, 78);
  add("cheek_r", false, -40, -2, 78);
  add("nose_base", true, 0, -8, 98);
  add("mouth_l", false, 26, -36, 80);
  add("mouth_r", false, -26, -36, 80);
  add("lip_lower", false, 0, -46, 90);
  add("chin", false, 0, -72, 84);
  return l;
}

struct TakeFrame {
  cv::Mat left, right;
  Rigid3d camera_from_head;                // truth (head = layout frame)
  std::vector<Eigen::Vector3d> in_camera;  // truth marker centres
  std::vector<Eigen::Vector3d> in_head;    // truth, deformed, head frame
  std::vector<bool> visible_left, visible_right;
};

struct TakeOptions {
  double distance_mm = 650;
  double yaw_deg = 12, pitch_deg = 6, roll_deg = 4;  // amplitudes of the head motion
  double sway_mm = 10;
  double expression_mm = 0;                // amplitude of non-anchor motion
  std::set<int> occluded;                  // markers hidden ...
  int occlude_from = -1, occlude_to = -1;  // ... in frames [from, to]
  double noise_sigma = 2.0;
  double marker_radius_mm = 3.5;
};

inline TakeFrame RenderTakeFrame(const StereoRig& rig, const MarkerLayout& layout, int frame, const TakeOptions& o,
                                 uint32_t seed = 1) {
  TakeFrame f;
  const double t = frame / 30.0, k = M_PI / 180;
  const Eigen::Matrix3d facing = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const Eigen::Matrix3d motion =
      (Eigen::AngleAxisd(o.yaw_deg * k * std::sin(2 * M_PI * 0.25 * t), Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(o.pitch_deg * k * std::sin(2 * M_PI * 0.4 * t + 1), Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(o.roll_deg * k * std::sin(2 * M_PI * 0.3 * t + 2), Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  f.camera_from_head.R = facing * motion;
  // The layout origin sits ~90 mm behind the face front; keep the face at distance_mm.
  f.camera_from_head.t_mm =
      Eigen::Vector3d(o.sway_mm * std::sin(2 * M_PI * 0.2 * t), o.sway_mm * 0.6 * std::sin(2 * M_PI * 0.33 * t),
                      o.distance_mm + 90 + o.sway_mm * std::sin(2 * M_PI * 0.15 * t));
  f.left = SkinBackground(rig.left.width_px, rig.left.height_px, o.noise_sigma, seed * 7919 + frame * 2);
  f.right = SkinBackground(rig.right.width_px, rig.right.height_px, o.noise_sigma, seed * 7919 + frame * 2 + 1);
  const cv::Vec3b blue = StickerNominalBgr(StickerColour::kBlue);
  for (int i = 0; i < layout.size(); ++i) {
    Eigen::Vector3d p = layout.markers[i].position_mm;
    if (!layout.markers[i].anchor && o.expression_mm > 0) {
      const double phase = 0.7 * i;
      p += o.expression_mm * Eigen::Vector3d(0.3 * std::sin(2 * M_PI * 0.5 * t + phase),
                                             std::sin(2 * M_PI * 0.7 * t + phase), 0.2 * std::sin(t + phase));
    }
    f.in_head.push_back(p);
    const Eigen::Vector3d c = f.camera_from_head * p;
    f.in_camera.push_back(c);
    const bool hidden = o.occluded.count(i) && frame >= o.occlude_from && frame <= o.occlude_to;
    const Eigen::Vector3d cr = rig.right_from_left * c;
    const auto pl = rig.left.Project(c), pr = rig.right.Project(cr);
    f.visible_left.push_back(!hidden && pl.has_value());
    f.visible_right.push_back(!hidden && pr.has_value());
    if (hidden) continue;
    // Disc radius from depth; the disc is centred on the projected centre (truth pixel).
    if (pl) DrawDisc(&f.left, {*pl, rig.left.fx_px * o.marker_radius_mm / c.z(), blue});
    if (pr) DrawDisc(&f.right, {*pr, rig.right.fx_px * o.marker_radius_mm / cr.z(), blue});
  }
  return f;
}

}  // namespace facecap::testing
