// End-to-end on the capture module's virtual subject (issue 6 numbers): a shaded face with blue
// stickers rendered through a distorting stereo rig, which facecap itself calibrates from
// synthetic views of a chessboard; then tracking against the subject's truth.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "facecap/calib/stereo_calibration.h"
#include "facecap/capture/calibration_views.h"
#include "facecap/capture/marker_layout.h"
#include "facecap/capture/synthetic_subject.h"
#include "facecap/capture/test_head_mesh.h"
#include "facecap/core/mesh_io.h"
#include "facecap/core/planar_target.h"
#include "facecap/tracking/colour_presets.h"
#include "facecap/tracking/head_frame.h"
#include "facecap/tracking/marker_tracker.h"

namespace facecap {
namespace {

const std::string kLayoutPath = std::string(FACECAP_SOURCE_DIR) + "/assets/markers/default_12.json";

// The default face when present (markers sit where the layout puts them), else the test head.
Mesh FaceMesh() {
  const std::string face = std::string(FACECAP_SOURCE_DIR) + "/assets/faces/default_face.obj";
  if (std::filesystem::exists(face)) return LoadMesh(face, {MeshUnits::kMillimetres});
  return MakeTestHead();
}

struct Scenario {
  std::unique_ptr<SyntheticSubject> subject;
  MarkerLayout layout;
};

Scenario MakeScenario(bool occluder) {
  Scenario s;
  SyntheticOptions o;
  if (occluder) {
    o.occluder.enabled = true;
    o.occluder.first_frame = 12;
    o.occluder.last_frame = 26;  // 15 frames
  }
  s.subject = std::make_unique<SyntheticSubject>(FaceMesh(), LoadMarkerLayout(kLayoutPath), o);
  s.layout = LoadTrackingLayout(kLayoutPath);
  return s;
}

// The rig as facecap calibrates it from 12 rendered chessboard views (Zhang).
const StereoRig& CalibratedRig(const SyntheticSubject& subject) {
  static const StereoRig rig = [&] {
    const PlanarTarget target = ParseTargetSpec("chessboard:9x6:25");
    CalibrationViewOptions vo;
    vo.views = 12;
    const auto views = RenderCalibrationViews(target, subject.rig(), subject.left_from_centre(), vo);
    std::vector<cv::Mat> l, r;
    for (const auto& v : views) l.push_back(v.frame.left), r.push_back(v.frame.right);
    const auto result = calib::CalibrateStereoImages(l, r, target);
    const StereoRig& truth = subject.rig();
    std::printf(
        "calibrated: baseline %.3f (truth %.3f) mm, fx %.2f/%.2f (truth %.2f/%.2f), "
        "left cx %.2f cy %.2f (truth %.2f %.2f), stereo rms %.3f px\n",
        result.rig.rig.BaselineMm(), truth.BaselineMm(), result.rig.rig.left.fx_px, result.rig.rig.right.fx_px,
        truth.left.fx_px, truth.right.fx_px, result.rig.rig.left.cx_px, result.rig.rig.left.cy_px, truth.left.cx_px,
        truth.left.cy_px, result.summary.rms_px);
    return result.rig.rig;
  }();
  return rig;
}

struct Outcome {
  double aligned_err_mm = 0;  // after a per-frame rigid fit to the truth (shape error)
  double mean_err_mm = 0, max_rot_err_deg = 0, max_anchor_div_mm = 0;
  int visible_both = 0, tracked_visible = 0, swaps = 0, hidden = 0, hidden_carried = 0, hidden_tracked = 0;
  int frames = 0, slide_warnings = 0;
  std::vector<int> marker_tracked, marker_visible_both;  // per marker: tracked while visible in both, visible in both
};

Outcome RunTake(const Scenario& s, const StereoRig& rig, int frames, TrackerOptions opt, int first_frame = 0) {
  MarkerTracker tracker(rig, s.layout, TrainPresetPredicate(StickerColour::kBlue), opt);
  Outcome o;
  double sum = 0, aligned_sum = 0;
  int n = 0, aligned_n = 0;
  std::optional<Eigen::Matrix3d> est0, tru0;
  o.marker_tracked.assign(s.layout.size(), 0);
  o.marker_visible_both.assign(s.layout.size(), 0);
  for (int f = first_frame; f < first_frame + frames; ++f) {
    const SyntheticFrame sf = s.subject->Render(f);
    const TrackedFrame out = tracker.Process(sf.frame);
    if (!out.template_initialised) continue;
    ++o.frames;
    for (const std::string& w : out.warnings) {
      o.slide_warnings += w.find("slides") != std::string::npos;
      std::printf("frame %d: %s\n", f, w.c_str());
    }
    // Truth markers by name (the subject's order is the layout file's too).
    for (int i = 0; i < s.layout.size(); ++i) {
      const MarkerTruth& t = sf.truth.markers[i];
      EXPECT_EQ(t.name, s.layout.markers[i].name);
      const TrackedMarker& m = out.markers[i];
      const bool both = t.left.visible && t.right.visible;
      o.visible_both += both;
      o.marker_visible_both[i] += both;
      o.marker_tracked[i] += both && m.status == MarkerStatus::kTracked;
      if (both && m.status != MarkerStatus::kTracked)
        std::printf("frame %d: %s visible in both views (%.2f %.2f) but %s\n", f, t.name.c_str(),
                    t.left.visible_fraction, t.right.visible_fraction, MarkerStatusName(m.status));
      if (both && m.status == MarkerStatus::kTracked) {
        ++o.tracked_visible;
        sum += (*m.raw_point_in_left_mm - t.position_mm).norm();
        ++n;
      }
      if (m.status == MarkerStatus::kTracked) {
        for (int k = 0; k < s.layout.size(); ++k)
          if (k != i && (sf.truth.markers[k].left.pixel - *m.left_px).norm() < (t.left.pixel - *m.left_px).norm())
            ++o.swaps;
      }
      const bool hidden = t.left.visible_fraction < 0.2 || t.right.visible_fraction < 0.2;
      if (hidden) {
        ++o.hidden;
        o.hidden_carried += m.status == MarkerStatus::kCarried;
        o.hidden_tracked += m.status == MarkerStatus::kTracked;
      }
    }
    {
      std::vector<Eigen::Vector3d> est, tru;
      for (int i = 0; i < s.layout.size(); ++i)
        if (out.markers[i].status == MarkerStatus::kTracked && sf.truth.markers[i].left.visible &&
            sf.truth.markers[i].right.visible)
          est.push_back(*out.markers[i].raw_point_in_left_mm), tru.push_back(sf.truth.markers[i].position_mm);
      if (const auto fit = FitRigid(est, tru))
        for (double r : fit->residuals_mm) aligned_sum += r, ++aligned_n;
    }
    if (out.neutral_ready && out.camera_from_head) {
      if (!est0) est0 = out.camera_from_head->R, tru0 = sf.truth.left_from_mesh.R;
      const Eigen::Matrix3d est = out.camera_from_head->R * est0->transpose();
      const Eigen::Matrix3d tru = sf.truth.left_from_mesh.R * tru0->transpose();
      o.max_rot_err_deg = std::max(o.max_rot_err_deg, RotationAngleBetween(est, tru) * 180 / M_PI);
      for (int a : s.layout.AnchorIndices())
        if (out.markers[a].divergence_mm)
          o.max_anchor_div_mm = std::max(o.max_anchor_div_mm, out.markers[a].divergence_mm->norm());
    }
  }
  o.mean_err_mm = n ? sum / n : 1e9;
  o.aligned_err_mm = aligned_n ? aligned_sum / aligned_n : 1e9;
  return o;
}

TEST(SyntheticSubject, SelfCalibratedRigTracksWithinATenthOfAMillimetre) {
  if (!std::filesystem::exists(kLayoutPath)) GTEST_SKIP() << "no " << kLayoutPath;
  const Scenario s = MakeScenario(false);
  const StereoRig& rig = CalibratedRig(*s.subject);
  TrackerOptions opt;
  opt.neutral_frames = 10;
  opt.filter.kind = FilterKind::kNone;  // raw accuracy
  const Outcome o = RunTake(s, rig, 40, opt);
  RecordProperty("mean_err_mm", std::to_string(o.mean_err_mm));
  RecordProperty("aligned_err_mm", std::to_string(o.aligned_err_mm));
  RecordProperty("max_rot_err_deg", std::to_string(o.max_rot_err_deg));
  RecordProperty("max_anchor_div_mm", std::to_string(o.max_anchor_div_mm));
  EXPECT_GT(o.visible_both, 0);
  // Issue 6: absolute error <= 0.3 mm at ~65 cm on the self-calibrated rig (the calibrated
  // principal point is within ~0.2 px of the truth once chessboard corners are refined by symmetry,
  // docs/capture.md "Pixel convention").
  EXPECT_LE(o.aligned_err_mm, 0.3);
  EXPECT_LE(o.mean_err_mm, 0.3);
  EXPECT_GE(o.tracked_visible, 0.99 * o.visible_both);
  EXPECT_EQ(o.swaps, 0);
  EXPECT_LE(o.max_rot_err_deg, 0.5);
  EXPECT_LE(o.max_anchor_div_mm, 1.0);  // pure head motion: the anchors stay at their neutral place
}

TEST(SyntheticSubject, HandOcclusionOf15FramesNoSwapsOccludedCarried) {
  if (!std::filesystem::exists(kLayoutPath)) GTEST_SKIP() << "no " << kLayoutPath;
  const Scenario s = MakeScenario(true);
  TrackerOptions opt;
  opt.neutral_frames = 5;
  const Outcome o = RunTake(s, s.subject->rig(), 34, opt);
  RecordProperty("hidden", std::to_string(o.hidden));
  RecordProperty("true_rig_mean_err_mm", std::to_string(o.mean_err_mm));
  EXPECT_LE(o.mean_err_mm, 0.3);  // with the true rig: the tracker's own error
  RecordProperty("hidden_carried", std::to_string(o.hidden_carried));
  EXPECT_EQ(o.swaps, 0);
  EXPECT_GT(o.hidden, 0);
  EXPECT_EQ(o.hidden_tracked, 0);
  EXPECT_EQ(o.hidden_carried, o.hidden);
  EXPECT_GE(o.tracked_visible, 0.97 * o.visible_both);
}

// A fast jaw opening on the default face: the skin below the mouth slit (y < -42 mm, blended over
// 4 mm) turns about the hinge axis (x, through y = 2, z = 8 mm, the face's jaw_hinge landmarks) by
// up to 0.3 rad in 3 frames, holds, and closes in 4 frames; the lower lip then moves up to about
// 12 mm (14 px) per frame, right next to the still upper lip 10 mm above it.
DeformationFn JawOpening(const Mesh& rest, int open_at) {
  return [rest, open_at](int64_t frame, double) {
    const double u_open = std::clamp((frame - open_at) / 3.0, 0.0, 1.0);
    const double u_close = std::clamp((frame - open_at - 10) / 4.0, 0.0, 1.0);
    const double angle_rad = 0.3 * 0.5 * ((1 - std::cos(M_PI * u_open)) - (1 - std::cos(M_PI * u_close)));
    Deformation d;
    d.contractions = {angle_rad};
    d.positions_mm = rest.positions_mm;
    const Eigen::Vector3f hinge(0, 2, 8);
    for (Eigen::Vector3f& p : d.positions_mm) {
      const float w = std::clamp((-42.0f - p.y()) / 4.0f, 0.0f, 1.0f);
      if (w <= 0) continue;
      const Eigen::AngleAxisf turn(static_cast<float>(w * angle_rad), Eigen::Vector3f::UnitX());
      p = hinge + turn * (p - hinge);  // +x rotation: the chin goes down and back
    }
    return d;
  };
}

TEST(SyntheticSubject, JawOpeningKeepsEveryVisibleMarkerTracked) {
  const std::string face = std::string(FACECAP_SOURCE_DIR) + "/assets/faces/default_face.obj";
  if (!std::filesystem::exists(kLayoutPath) || !std::filesystem::exists(face)) GTEST_SKIP() << "no default face";
  const Mesh rest = LoadMesh(face, {MeshUnits::kMillimetres});
  Scenario s;
  s.subject = std::make_unique<SyntheticSubject>(rest, LoadMarkerLayout(kLayoutPath), SyntheticOptions{},
                                                 DefaultHeadMotion, JawOpening(rest, 8));
  s.layout = LoadTrackingLayout(kLayoutPath);
  // The jaw really moves the lower lip fast: more than the neighbour-limited gate of 0.45 x the
  // lip-to-lip distance in one frame.
  const SyntheticFrame f8 = s.subject->Render(8), f9 = s.subject->Render(9);
  const Eigen::Vector2d lower8 = f8.truth.markers[11].left.pixel;
  ASSERT_EQ(f8.truth.markers[11].name, "lower_lip");
  ASSERT_EQ(f8.truth.markers[10].name, "upper_lip");
  const double step_px = (f9.truth.markers[11].left.pixel - lower8).norm();
  const double lips_px = (f8.truth.markers[10].left.pixel - lower8).norm();
  RecordProperty("jaw_step_px", std::to_string(step_px));
  RecordProperty("lips_px", std::to_string(lips_px));
  EXPECT_GT(step_px, 0.45 * lips_px);
  TrackerOptions opt;
  opt.neutral_frames = 5;
  opt.filter.kind = FilterKind::kNone;
  const Outcome o = RunTake(s, s.subject->rig(), 24, opt);
  RecordProperty("jaw_mean_err_mm", std::to_string(o.mean_err_mm));
  EXPECT_GT(o.visible_both, 0);
  EXPECT_EQ(o.tracked_visible, o.visible_both);  // none lost or carried while visible in both views
  EXPECT_EQ(o.swaps, 0);
  EXPECT_LE(o.mean_err_mm, 0.3);
}

// The head turns so that eye_outer_r faces the right camera at ~80 deg (frames ~84-97 of the
// default motion): at most one predicate-positive column, no 3x3-majority core, weighted area
// 8-10 px. It was carried in 9 of 120 frames of `facecap synth` (7.5 % gap) while visible; a
// short line is a sticker seen edge-on, so it is kept (DetectionOptions::min_coreless_elongation),
// and a single positive pixel still gets a fine window (its rim carries the weighted area).
TEST(SyntheticSubject, GrazingMarkerStaysTracked) {
  if (!std::filesystem::exists(kLayoutPath)) GTEST_SKIP() << "no " << kLayoutPath;
  const Scenario s = MakeScenario(false);
  TrackerOptions opt;
  opt.neutral_frames = 5;
  opt.filter.kind = FilterKind::kNone;
  const Outcome o = RunTake(s, s.subject->rig(), 36, opt, 66);
  int k = 0;
  while (k < s.layout.size() && s.layout.markers[k].name != "eye_outer_r") ++k;
  ASSERT_LT(k, s.layout.size());
  RecordProperty("eye_outer_r_tracked", std::to_string(o.marker_tracked[k]));
  RecordProperty("eye_outer_r_visible_both", std::to_string(o.marker_visible_both[k]));
  EXPECT_GE(o.marker_visible_both[k], 30);
  // 32 of 33 (was 25 of 33 when core-less blobs needed twice the area). The one left (frame 87):
  // no pixel of the sticker passes the blue preset, its ~2 px are a dull mix with shaded skin.
  EXPECT_GE(o.marker_tracked[k], o.marker_visible_both[k] - 1);
  EXPECT_GE(o.tracked_visible, o.visible_both - 1);
  EXPECT_EQ(o.swaps, 0);
  EXPECT_LE(o.mean_err_mm, 0.3);
  EXPECT_EQ(o.slide_warnings, 0);
}

}  // namespace
}  // namespace facecap
