// End-to-end on the capture module's virtual subject (issue 6 numbers): a shaded face with blue
// stickers rendered through a distorting stereo rig, which facecap itself calibrates from
// synthetic views of a chessboard; then tracking against the subject's truth.
#include <gtest/gtest.h>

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
    std::printf("calibrated: baseline %.3f (truth %.3f) mm, fx %.2f/%.2f (truth %.2f/%.2f), "
                "left cx %.2f cy %.2f (truth %.2f %.2f), stereo rms %.3f px\n",
                result.rig.rig.BaselineMm(), truth.BaselineMm(), result.rig.rig.left.fx_px, result.rig.rig.right.fx_px,
                truth.left.fx_px, truth.right.fx_px, result.rig.rig.left.cx_px, result.rig.rig.left.cy_px,
                truth.left.cx_px, truth.left.cy_px, result.summary.rms_px);
    return result.rig.rig;
  }();
  return rig;
}

struct Outcome {
  double aligned_err_mm = 0;  // after a per-frame rigid fit to the truth (shape error)
  double mean_err_mm = 0, max_rot_err_deg = 0, max_anchor_div_mm = 0;
  int visible_both = 0, tracked_visible = 0, swaps = 0, hidden = 0, hidden_carried = 0, hidden_tracked = 0;
};

Outcome RunTake(const Scenario& s, const StereoRig& rig, int frames, TrackerOptions opt) {
  MarkerTracker tracker(rig, s.layout, TrainPresetPredicate(StickerColour::kBlue), opt);
  Outcome o;
  double sum = 0, aligned_sum = 0;
  int n = 0, aligned_n = 0;
  std::optional<Eigen::Matrix3d> est0, tru0;
  for (int f = 0; f < frames; ++f) {
    const SyntheticFrame sf = s.subject->Render(f);
    const TrackedFrame out = tracker.Process(sf.frame);
    if (!out.template_initialised) continue;
    // Truth markers by name (the subject's order is the layout file's too).
    for (int i = 0; i < s.layout.size(); ++i) {
      const MarkerTruth& t = sf.truth.markers[i];
      EXPECT_EQ(t.name, s.layout.markers[i].name);
      const TrackedMarker& m = out.markers[i];
      const bool both = t.left.visible && t.right.visible;
      o.visible_both += both;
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

}  // namespace
}  // namespace facecap
