// MarkerTracker::set_filter: the studio changes the temporal filter of a running tracker without
// losing the template, the stats or the neutral reference.
#include <gtest/gtest.h>

#include "facecap/core/error.h"
#include "facecap/tracking/marker_tracker.h"
#include "synthetic_take.h"

namespace facecap {
namespace {

TEST(TrackerSetFilter, KeepsTemplateAndStatsAndTakesEffect) {
  const StereoRig rig = testing::TestRig(true);
  const MarkerLayout layout = testing::PaperLayout();
  TrackerOptions opt;
  opt.neutral_frames = 3;
  opt.filter.kind = FilterKind::kMean3;
  MarkerTracker tracker(rig, layout, TrainPresetPredicate(StickerColour::kBlue), opt);
  testing::TakeOptions take;
  take.noise_sigma = 0;
  int frame = 0;
  for (; frame < 8; ++frame) {
    const testing::TakeFrame f = testing::RenderTakeFrame(rig, layout, frame, take);
    tracker.Process(f.left, f.right, frame, frame / 30.0);
  }
  ASSERT_TRUE(tracker.initialised());
  ASSERT_TRUE(tracker.neutral().ready());
  const int64_t tracked_before = tracker.stats()[0].tracked;

  FilterSettings none;
  none.kind = FilterKind::kNone;
  tracker.set_filter(none);
  EXPECT_EQ(tracker.options().filter.kind, FilterKind::kNone);
  EXPECT_TRUE(tracker.initialised());
  EXPECT_TRUE(tracker.neutral().ready());
  const testing::TakeFrame f = testing::RenderTakeFrame(rig, layout, frame, take);
  const TrackedFrame out = tracker.Process(f.left, f.right, frame, frame / 30.0);
  EXPECT_EQ(tracker.stats()[0].tracked, tracked_before + 1);
  // No filter: the output is the raw triangulation.
  for (const TrackedMarker& m : out.markers) {
    ASSERT_EQ(m.status, MarkerStatus::kTracked);
    EXPECT_LT((*m.point_in_left_mm - *m.raw_point_in_left_mm).norm(), 1e-9);
  }
}

TEST(TrackerSetFilter, RejectsInvalidSettings) {
  const StereoRig rig = testing::TestRig(true);
  MarkerTracker tracker(rig, testing::PaperLayout(), TrainPresetPredicate(StickerColour::kBlue));
  FilterSettings bad;
  bad.kind = FilterKind::kOneEuro;
  bad.min_cutoff_hz = -1;
  EXPECT_THROW(tracker.set_filter(bad), Error);
  EXPECT_EQ(tracker.options().filter.kind, TrackerOptions{}.filter.kind);
}

}  // namespace
}  // namespace facecap
