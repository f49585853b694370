// One-view measurements (issue 11, session 6; TrackerOptions::single_view, off by default): a
// tracked marker one view loses while the other sees its blob is placed on that blob's ray at the
// 3D prediction's depth and flagged. docs/tracking.md, "One-view measurements", says why it is off.
#include <gtest/gtest.h>

#include "facecap/core/error.h"
#include "hard_take_runner.h"

namespace facecap {
namespace {

TEST(SingleView, OptionsCheckedSerialisedAndOffByDefault) {
  EXPECT_FALSE(TrackerOptions{}.single_view);
  EXPECT_FALSE(TrackerOptions::Paper().single_view);
  TrackerOptions o;
  o.single_view = true;
  o.single_view_gate_mm = 1.5;
  o.single_view_max_frames = 4;
  const TrackerOptions back = TrackerOptions::FromJson(o.ToJson(), "test");
  EXPECT_TRUE(back.single_view);
  EXPECT_DOUBLE_EQ(back.single_view_gate_mm, 1.5);
  EXPECT_EQ(back.single_view_max_frames, 4);
  TrackerOptions bad;
  bad.single_view_gate_mm = 0;
  EXPECT_THROW(bad.Check(), Error);
  bad = {};
  bad.single_view_max_frames = 0;
  EXPECT_THROW(bad.Check(), Error);
}

// Fast seed 2's first frames: the left cheek and eye corner turn edge-on to the left camera.
TEST(SingleView, PointsLieOnTheSeenRayWithoutSwaps) {
  if (!testing::HaveLayout()) GTEST_SKIP() << "no default layout";
  const HardTake take = MakeHardTake(HardTakeKind::kFastLightNoiseHand, 2, 16);
  const ColourPredicate blue = ColourPredicate::LoadPresetOrFile("blue");
  TrackerOptions on;
  on.single_view = true;
  MarkerTracker with(take.subject->rig(), take.layout, blue, on), without(take.subject->rig(), take.layout, blue);
  const StereoRig& rig = take.subject->rig();
  TakeEvaluator eval;
  int one_view = 0;
  double worst_across_mm = 0, worst_along_mm = 0;
  for (int f = 0; f < take.frames; ++f) {
    const SyntheticFrame sf = take.subject->Render(f);
    const TrackedFrame a = with.Process(sf.frame), b = without.Process(sf.frame);
    eval.Add(a, sf.truth);
    for (const TrackedMarker& m : b.markers) EXPECT_FALSE(m.single_view);
    for (size_t i = 0; i < a.markers.size(); ++i) {
      const TrackedMarker& m = a.markers[i];
      if (!m.single_view) continue;
      ++one_view;
      ASSERT_EQ(m.status, MarkerStatus::kTracked);
      ASSERT_NE(m.seen_left, m.seen_right);
      ASSERT_TRUE(m.raw_point_in_left_mm && m.left_px && m.right_px);
      // On the seen view's ray: it projects onto the detection there.
      const Eigen::Vector3d& p = *m.raw_point_in_left_mm;
      const auto q = m.seen_left ? rig.left.Project(p) : rig.right.Project(rig.right_from_left * p);
      ASSERT_TRUE(q);
      EXPECT_LT((*q - (m.seen_left ? *m.left_px : *m.right_px)).norm(), 0.05);
      // Across the ray it is measured; along it, predicted.
      const Eigen::Vector3d origin =
          m.seen_left ? Eigen::Vector3d::Zero()
                      : Eigen::Vector3d(-(rig.right_from_left.R.transpose() * rig.right_from_left.t_mm));
      const Eigen::Vector3d ray = (p - origin).normalized();
      const Eigen::Vector3d e = p - sf.truth.markers[i].position_mm;
      worst_along_mm = std::max(worst_along_mm, std::abs(e.dot(ray)));
      worst_across_mm = std::max(worst_across_mm, (e - e.dot(ray) * ray).norm());
    }
  }
  std::printf("one-view marker-frames %d, worst error across the ray %.2f mm, along it %.2f mm\n", one_view,
              worst_across_mm, worst_along_mm);
  EXPECT_GT(one_view, 0);
  EXPECT_LT(worst_across_mm, 0.6);
  EXPECT_LT(worst_along_mm, 4.0);  // the prediction's depth (docs/tracking.md: median 1.4 mm on the fast takes)
  const TakeScore s = eval.Score();
  EXPECT_EQ(s.swapped_marker_frames, 0);
}

}  // namespace
}  // namespace facecap
