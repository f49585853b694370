// The calibration wizard's views as a part of the Session, with no display: each offered frame is
// detected and judged by the collector the session owns, kept views solve the rig (known truth:
// the reference rig that rendered them), and bad input is refused or rejected with the reason.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "facecap/calib/synthetic_views.h"
#include "facecap/capture/target_renderer.h"
#include "facecap/session/session.h"

namespace facecap::session {
namespace {

// One stereo frame of the target at `left_from_target`, rendered through the rig (BGR, as a source gives).
StereoFrame RenderView(const StereoRig& rig, const PlanarTarget& target, const Rigid3d& left_from_target, int index) {
  capture::TargetRenderOptions o;
  o.supersample = 2;
  o.noise_sigma = 1.0;
  o.noise_seed = 2 * index;
  StereoFrame f;
  cv::cvtColor(capture::RenderTarget(target, rig.left, left_from_target, o), f.left, cv::COLOR_GRAY2BGR);
  o.noise_seed = 2 * index + 1;
  cv::cvtColor(capture::RenderTarget(target, rig.right, rig.right_from_left * left_from_target, o), f.right,
               cv::COLOR_GRAY2BGR);
  f.index = index;
  return f;
}

TEST(SessionCalibrationViews, OfferedViewsAreJudgedKeptAndSolveTheRig) {
  const StereoRig truth = calib::ReferenceStereoRig();
  const PlanarTarget target = ParseTargetSpec("circles30");
  for (uint64_t seed : {21u, 5u}) {
    Session s;
    s.UseCalibrationTarget(target);
    EXPECT_EQ(s.calibration_views(), nullptr);
    const auto poses = calib::RandomTargetPoses(truth, target, 6, seed);
    int kept = 0;
    for (size_t i = 0; i < poses.size(); ++i) {
      const JobHandle h = s.OfferCalibrationView(RenderView(truth, target, poses[i], static_cast<int>(i)), false);
      ASSERT_TRUE(s.Wait(h)) << h.message();
      ASSERT_TRUE(s.calibration().last_offer.has_value());
      EXPECT_EQ(s.calibration().last_offer->number, static_cast<int>(i) + 1);
      kept += s.calibration().last_offer->verdict.accepted;
    }
    ASSERT_NE(s.calibration_views(), nullptr);
    EXPECT_EQ(static_cast<int>(s.calibration_views()->views().size()), kept);
    ASSERT_GE(kept, 4) << "seed " << seed;
    EXPECT_GT(s.calibration_views()->CoverageFraction(), 0.0);
    // The same pose again is not a new view.
    ASSERT_TRUE(s.Wait(s.OfferCalibrationView(RenderView(truth, target, poses[0], 99), true)));
    EXPECT_FALSE(s.calibration().last_offer->verdict.accepted);
    EXPECT_TRUE(s.calibration().last_offer->automatic);
    EXPECT_EQ(static_cast<int>(s.calibration_views()->views().size()), kept);
    // The kept views solve the rig that rendered them; a solve is a new calibration revision.
    const int revision = s.calibration().revision;
    const JobHandle solve = s.CalibrateViews({});
    ASSERT_TRUE(s.Wait(solve)) << solve.message();
    EXPECT_EQ(s.calibration().revision, revision + 1);
    EXPECT_NEAR(s.calibration().result->rig.rig.BaselineMm(), truth.BaselineMm(), 0.5) << "seed " << seed;
    EXPECT_NEAR(s.calibration().result->rig.rig.left.fx_px, truth.left.fx_px, 3.0);
    EXPECT_EQ(s.calibration().result->rig.errors.views_used, kept);
    // Removing a view; another target drops them all.
    s.RemoveCalibrationView(0);
    EXPECT_EQ(static_cast<int>(s.calibration_views()->views().size()), kept - 1);
    s.RemoveCalibrationView(100);  // out of range: nothing
    EXPECT_EQ(static_cast<int>(s.calibration_views()->views().size()), kept - 1);
    s.UseCalibrationTarget(ParseTargetSpec("chessboard:9x6:25"));
    EXPECT_EQ(s.calibration_views(), nullptr);
    EXPECT_FALSE(s.calibration().last_offer.has_value());
  }
}

TEST(SessionCalibrationViews, BadInputIsRefusedOrRejectedWithTheReason) {
  const PlanarTarget target = ParseTargetSpec("circles30");
  Session s;
  StereoFrame blank;
  blank.left = cv::Mat(480, 640, CV_8UC3, cv::Scalar(128, 128, 128));
  blank.right = blank.left.clone();
  // No target chosen: refused at once.
  const JobHandle no_target = s.OfferCalibrationView(blank, false);
  EXPECT_TRUE(no_target.failed());
  EXPECT_NE(no_target.message().find("target"), std::string::npos);
  s.UseCalibrationTarget(target);
  // No frame: refused.
  EXPECT_TRUE(s.OfferCalibrationView(StereoFrame{}, false).failed());
  // A frame without the target: judged and rejected, saying which camera did not see it.
  ASSERT_TRUE(s.Wait(s.OfferCalibrationView(blank, false)));
  ASSERT_TRUE(s.calibration().last_offer.has_value());
  EXPECT_FALSE(s.calibration().last_offer->verdict.accepted);
  EXPECT_NE(s.calibration().last_offer->verdict.reason.find("left"), std::string::npos)
      << s.calibration().last_offer->verdict.reason;
  EXPECT_TRUE(s.calibration_views()->views().empty());
  // Nothing kept: the solve is refused and the last calibration stays (none).
  EXPECT_FALSE(s.Wait(s.CalibrateViews({})));
  EXPECT_FALSE(s.calibration().result.has_value());
}

}  // namespace
}  // namespace facecap::session
