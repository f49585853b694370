// The whole tracking stage on rendered synthetic takes with known truth.
#include "facecap/tracking/marker_tracker.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "facecap/core/error.h"
#include "synthetic_take.h"

namespace facecap {
namespace {

using testing::TakeOptions;

const ColourPredicate& Blue() {
  static const ColourPredicate pred = TrainPresetPredicate(StickerColour::kBlue);
  return pred;
}

struct RunResult {
  double mean_err_mm = 0, max_head_rot_err_deg = 0, max_anchor_divergence_mm = 0;
  int swaps = 0, tracked_visible = 0, visible = 0, carried_in_occlusion = 0, occluded_frames = 0;
};

RunResult RunTake(MarkerTracker* tracker, const StereoRig& rig, const MarkerLayout& layout, int frames,
                  const TakeOptions& o) {
  RunResult r;
  double sum = 0;
  int n = 0;
  std::optional<Rigid3d> head0, truth0;
  for (int f = 0; f < frames; ++f) {
    const auto take = testing::RenderTakeFrame(rig, layout, f, o);
    const TrackedFrame out = tracker->Process(take.left, take.right, f, f / 30.0);
    if (!out.template_initialised) continue;
    for (int i = 0; i < layout.size(); ++i) {
      const TrackedMarker& m = out.markers[i];
      const bool vis = take.visible_left[i] && take.visible_right[i];
      r.visible += vis;
      if (vis && m.status == MarkerStatus::kTracked) {
        ++r.tracked_visible;
        sum += (*m.raw_point_in_left_mm - take.in_camera[i]).norm();
        ++n;
        // A swap: the marker's left detection lies nearer another marker's truth.
        const Eigen::Vector2d truth_px = *rig.left.Project(take.in_camera[i]);
        for (int k = 0; k < layout.size(); ++k)
          if (k != i && (*rig.left.Project(take.in_camera[k]) - *m.left_px).norm() < (truth_px - *m.left_px).norm())
            ++r.swaps;
      }
      if (!vis && f >= o.occlude_from && f <= o.occlude_to) {
        ++r.occluded_frames;
        r.carried_in_occlusion += m.status == MarkerStatus::kCarried;
      }
    }
    if (out.camera_from_head && out.neutral_ready) {
      if (!head0) head0 = out.camera_from_head, truth0 = take.camera_from_head;
      // Head rotation since the first neutral-ready frame, in the camera frame (independent of
      // how each defines the head's axes), vs. the truth's.
      const Eigen::Matrix3d est = out.camera_from_head->R * head0->R.transpose();
      const Eigen::Matrix3d tru = take.camera_from_head.R * truth0->R.transpose();
      r.max_head_rot_err_deg = std::max(r.max_head_rot_err_deg, RotationAngleBetween(est, tru) * 180 / M_PI);
      for (int a : layout.AnchorIndices())
        if (out.markers[a].divergence_mm)
          r.max_anchor_divergence_mm = std::max(r.max_anchor_divergence_mm, out.markers[a].divergence_mm->norm());
    }
  }
  r.mean_err_mm = n ? sum / n : 1e9;
  return r;
}

TEST(MarkerTracker, AutoInitialisesAndTracksPureHeadMotionAccurately) {
  const StereoRig rig = testing::TestRig(true);
  const MarkerLayout layout = testing::PaperLayout();
  TrackerOptions opt;
  opt.neutral_frames = 5;
  opt.filter.kind = FilterKind::kNone;
  MarkerTracker tracker(rig, layout, Blue(), opt);
  TakeOptions take;
  const RunResult r = RunTake(&tracker, rig, layout, 40, take);
  EXPECT_TRUE(tracker.initialised());
  EXPECT_EQ(r.swaps, 0);
  EXPECT_GE(r.tracked_visible, 0.99 * r.visible);
  EXPECT_LT(r.mean_err_mm, 0.3);
  EXPECT_LT(r.max_head_rot_err_deg, 0.5);
  EXPECT_LT(r.max_anchor_divergence_mm, 0.5);  // pure head motion: the anchors do not diverge
  for (const MarkerStats& s : tracker.stats()) EXPECT_EQ(s.GapPercent(), 0.0);
  RecordProperty("mean_err_mm", std::to_string(r.mean_err_mm));
  RecordProperty("head_rot_err_deg", std::to_string(r.max_head_rot_err_deg));
}

TEST(MarkerTracker, HandOcclusionOf15FramesCarriesWithoutSwapsAndReacquires) {
  const StereoRig rig = testing::TestRig(true);
  const MarkerLayout layout = testing::PaperLayout();
  TrackerOptions opt;
  opt.neutral_frames = 5;
  MarkerTracker tracker(rig, layout, Blue(), opt);
  TakeOptions take;
  take.expression_mm = 2.0;
  take.occluded = {5, 8, 10};  // cheek_l, mouth_l, lip_lower under the hand
  take.occlude_from = 12;
  take.occlude_to = 26;  // 15 frames
  const RunResult r = RunTake(&tracker, rig, layout, 36, take);
  EXPECT_EQ(r.swaps, 0);
  EXPECT_EQ(r.occluded_frames, 3 * 15);
  EXPECT_EQ(r.carried_in_occlusion, r.occluded_frames);
  EXPECT_GE(r.tracked_visible, 0.99 * r.visible);  // re-acquired after the hand has gone
  for (int i : take.occluded) {
    EXPECT_EQ(tracker.stats()[i].carried, 15);
    EXPECT_NEAR(tracker.stats()[i].GapPercent(), 100.0 * 15 / 36, 1e-9);
  }
  EXPECT_EQ(tracker.stats()[0].GapPercent(), 0.0);
}

TEST(MarkerTracker, InitialisesFromClicksWhenAutoIsOff) {
  const StereoRig rig = testing::TestRig(true);
  const MarkerLayout layout = testing::PaperLayout();
  TrackerOptions opt;
  opt.auto_initialise = false;
  MarkerTracker tracker(rig, layout, Blue(), opt);
  const auto f0 = testing::RenderTakeFrame(rig, layout, 0, {});
  const TrackedFrame out0 = tracker.Process(f0.left, f0.right, 0, 0.0);
  EXPECT_FALSE(out0.template_initialised);
  EXPECT_EQ(out0.left_candidates.size(), 12u);
  for (const auto& m : out0.markers) EXPECT_EQ(m.status, MarkerStatus::kLost);
  std::vector<Eigen::Vector2d> clicks;
  for (const auto& p : f0.in_camera) clicks.push_back(*rig.left.Project(p) + Eigen::Vector2d(2, -1));
  // Wrong count, then a click far from any candidate.
  EXPECT_TRUE(tracker.InitialiseFromClicks({clicks[0]}, {}).has_value());
  auto far = clicks;
  far[3] = Eigen::Vector2d(5, 5);
  EXPECT_TRUE(tracker.InitialiseFromClicks(far, {}).has_value());
  EXPECT_FALSE(tracker.initialised());
  ASSERT_FALSE(tracker.InitialiseFromClicks(clicks, {}).has_value());
  EXPECT_TRUE(tracker.initialised());
  const auto f1 = testing::RenderTakeFrame(rig, layout, 1, {});
  const TrackedFrame out1 = tracker.Process(f1.left, f1.right, 1, 1 / 30.0);
  for (int i = 0; i < layout.size(); ++i) {
    ASSERT_EQ(out1.markers[i].status, MarkerStatus::kTracked) << layout.markers[i].name;
    EXPECT_LT((*out1.markers[i].raw_point_in_left_mm - f1.in_camera[i]).norm(), 0.5);
  }
}

TEST(MarkerTracker, BadInputAndOptions) {
  const StereoRig rig = testing::TestRig(true);
  const MarkerLayout layout = testing::PaperLayout();
  EXPECT_THROW(MarkerTracker(rig, layout, ColourPredicate()), Error);
  StereoRig broken = rig;
  broken.right.fy_px = -1;
  EXPECT_THROW(MarkerTracker(broken, layout, Blue()), Error);
  MarkerLayout few = layout;
  few.markers.resize(2);
  EXPECT_THROW(MarkerTracker(rig, few, Blue()), Error);
  MarkerTracker tracker(rig, layout, Blue());
  EXPECT_THROW(tracker.Process(cv::Mat(240, 320, CV_8UC3), cv::Mat(480, 640, CV_8UC3), 0, 0), Error);
  EXPECT_THROW(tracker.Process(cv::Mat(), cv::Mat(480, 640, CV_8UC3), 0, 0), Error);
  TrackerOptions bad;
  bad.neighbour_gate_fraction = 0.8;
  EXPECT_THROW(bad.Check(), Error);
  bad = TrackerOptions{};
  bad.body_refit_min_markers = 3;  // three points fit any rigid pose
  EXPECT_THROW(bad.Check(), Error);
  bad = TrackerOptions{};
  bad.body_refit_max_rms_mm = 0;
  EXPECT_THROW(bad.Check(), Error);
  // Options round trip.
  TrackerOptions o;
  o.filter.kind = FilterKind::kOneEuro;
  o.head.method = HeadFrameMethod::kPaperAnchors;
  o.max_jump_px = 33;
  o.detection.region_step = 3;
  o.detection.region_dense_half_px = 9;
  o.detection.min_coreless_elongation = 2.5;
  o.detection.shaded_background = false;
  o.body_refit_min_markers = 6;
  o.body_refit_max_rms_mm = 4.5;
  const TrackerOptions back = TrackerOptions::FromJson(o.ToJson(), "setup.json");
  EXPECT_EQ(back.detection.region_step, 3);
  EXPECT_EQ(back.detection.region_dense_half_px, 9);
  EXPECT_DOUBLE_EQ(back.detection.min_coreless_elongation, 2.5);
  EXPECT_FALSE(back.detection.shaded_background);
  EXPECT_FALSE(TrackerOptions::Paper().detection.shaded_background);
  EXPECT_EQ(back.filter.kind, FilterKind::kOneEuro);
  EXPECT_EQ(back.head.method, HeadFrameMethod::kPaperAnchors);
  EXPECT_DOUBLE_EQ(back.max_jump_px, 33);
  EXPECT_EQ(back.body_refit_min_markers, 6);
  EXPECT_DOUBLE_EQ(back.body_refit_max_rms_mm, 4.5);
  EXPECT_THROW(TrackerOptions::FromJson({{"head_frame", "magic"}}, "setup.json"), Error);
  // A frame with nothing in it: no template, all lost, no crash.
  const cv::Mat empty = testing::SkinBackground(640, 480, 2, 1);
  const TrackedFrame out = tracker.Process(empty, empty, 0, 0);
  EXPECT_FALSE(out.template_initialised);
  EXPECT_TRUE(out.left_candidates.empty());
}

TEST(MarkerTracker, PaperHeadFrameMethodAlsoFollowsTheHead) {
  const StereoRig rig = testing::TestRig(true);
  const MarkerLayout layout = testing::PaperLayout();
  TrackerOptions opt;
  opt.neutral_frames = 5;
  opt.head.method = HeadFrameMethod::kPaperAnchors;
  opt.filter.kind = FilterKind::kNone;
  MarkerTracker tracker(rig, layout, Blue(), opt);
  const RunResult r = RunTake(&tracker, rig, layout, 25, {});
  EXPECT_LT(r.max_head_rot_err_deg, 1.0);  // four anchors only: noisier than the rigid fit
  EXPECT_LT(r.max_anchor_divergence_mm, 1.0);
}

}  // namespace
}  // namespace facecap
