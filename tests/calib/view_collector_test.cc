#include "facecap/calib/view_collector.h"

#include <gtest/gtest.h>

#include "facecap/calib/synthetic_views.h"
#include "facecap/capture/target_renderer.h"
#include "facecap/core/error.h"

namespace facecap::calib {
namespace {

struct Pair {
  cv::Mat left, right;
  TargetDetection dl, dr;
};

Pair RenderPair(const StereoRig& rig, const PlanarTarget& t, const Rigid3d& pose, double blur = 0) {
  capture::TargetRenderOptions o;
  o.supersample = 2;
  o.blur_sigma_px = blur;
  Pair p;
  p.left = capture::RenderTarget(t, rig.left, pose, o);
  p.right = capture::RenderTarget(t, rig.right, rig.right_from_left * pose, o);
  p.dl = DetectTarget(p.left, t);
  p.dr = DetectTarget(p.right, t);
  return p;
}

TEST(ViewCollector, AcceptsNewSharpViewsAndRejectsWithReasons) {
  const StereoRig rig = ReferenceStereoRig();
  const PlanarTarget t = ParseTargetSpec("circles30");
  const auto poses = RandomTargetPoses(rig, t, 3, 5);
  ViewCollector c(t, cv::Size(640, 480));
  const Pair a = RenderPair(rig, t, poses[0]);
  EXPECT_GT(TargetSharpness(a.left, a.dl), 0.3);
  ViewVerdict v = c.Offer(a.left, a.right, a.dl, a.dr, "a");
  EXPECT_TRUE(v.accepted) << v.reason;
  EXPECT_EQ(c.views().size(), 1u);
  EXPECT_GT(c.CoverageFraction(), 0.0);
  const double coverage_one = c.CoverageFraction();
  // The same pose again.
  v = c.Offer(a.left, a.right, a.dl, a.dr);
  EXPECT_FALSE(v.accepted);
  EXPECT_NE(v.reason.find("same pose as view 0"), std::string::npos) << v.reason;
  // Blurred.
  const Pair b = RenderPair(rig, t, poses[1], 3.0);
  ASSERT_TRUE(b.dl.found && b.dr.found) << b.dl.reason << " / " << b.dr.reason;
  v = c.Offer(b.left, b.right, b.dl, b.dr);
  EXPECT_FALSE(v.accepted);
  EXPECT_NE(v.reason.find("blurry"), std::string::npos) << v.reason;
  // Not seen on the right.
  TargetDetection missing;
  missing.reason = "target not fully seen: only 12 of 30 circles found";
  v = c.Evaluate(a.left, a.right, a.dl, missing);
  EXPECT_FALSE(v.accepted);
  EXPECT_EQ(v.reason.rfind("right: target not fully seen", 0), 0u) << v.reason;
  // A new pose is accepted and grows the coverage.
  const Pair d = RenderPair(rig, t, poses[2]);
  v = c.Offer(d.left, d.right, d.dl, d.dr);
  EXPECT_TRUE(v.accepted) << v.reason << " change " << v.pose_change;
  EXPECT_EQ(cv::sum(c.left_coverage())[0], 60);
  EXPECT_GE(c.CoverageFraction(), coverage_one);
  c.Remove(0);
  EXPECT_EQ(c.views().size(), 1u);
  EXPECT_EQ(cv::sum(c.right_coverage())[0], 30);
  EXPECT_THROW(c.Remove(5), Error);
}

TEST(ViewCollector, SharpnessFallsWithBlur) {
  const StereoRig rig = ReferenceStereoRig();
  const PlanarTarget t = ParseTargetSpec("circles30");
  const auto pose = RandomTargetPoses(rig, t, 1, 9)[0];
  double previous = 1e9;
  for (double blur : {0.0, 1.0, 2.0}) {
    const Pair p = RenderPair(rig, t, pose, blur);
    ASSERT_TRUE(p.dl.found) << p.dl.reason;
    const double s = TargetSharpness(p.left, p.dl);
    EXPECT_LT(s, previous) << "blur " << blur;
    previous = s;
  }
  EXPECT_EQ(TargetSharpness(cv::Mat(), TargetDetection{}), 0.0);
}

TEST(ViewCollector, BadOptionsThrow) {
  const PlanarTarget t = ParseTargetSpec("circles30");
  EXPECT_THROW(ViewCollector(t, cv::Size(0, 480)), Error);
  ViewCollectorOptions o;
  o.coverage_cols = 0;
  EXPECT_THROW(ViewCollector(t, cv::Size(640, 480), o), Error);
}

}  // namespace
}  // namespace facecap::calib
