// StereoPairMemo: the same results as TriangulateStereo / EpipolarDistancePx bit for bit, each
// distinct input computed once, bad input rejected as by the functions it memoises.
#include <gtest/gtest.h>

#include <random>

#include "facecap/core/error.h"
#include "facecap/tracking/stereo_matching.h"
#include "facecap/tracking/stereo_pair_memo.h"
#include "facecap/tracking/triangulation.h"
#include "synthetic_images.h"

namespace facecap {
namespace {

TEST(StereoPairMemo, ReturnsTheFunctionsResultsBitForBitComputingEachPairOnce) {
  const StereoRig rig = testing::TestRig(true);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-60, 60), z(550, 800), noise(-0.7, 0.7);
  StereoPairMemo memo;
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> pairs;
  for (int k = 0; k < 20; ++k) {
    const Eigen::Vector3d X(u(rng), u(rng), z(rng));
    pairs.emplace_back(*rig.left.Project(X) + Eigen::Vector2d(noise(rng), noise(rng)),
                       *rig.right.Project(rig.right_from_left * X));
  }
  TriangulationOptions dlt_only;
  dlt_only.refine = false;
  for (int round = 0; round < 3; ++round)
    for (const auto& [l, r] : pairs) {
      for (const TriangulationOptions& o : {TriangulationOptions{}, dlt_only}) {
        const auto expected = TriangulateStereo(rig, l, r, o);
        const auto& got = memo.Triangulate(rig, l, r, o);
        ASSERT_EQ(got.has_value(), expected.has_value());
        for (int i = 0; i < 3; ++i) EXPECT_EQ(got->point_in_left_mm[i], expected->point_in_left_mm[i]);
        EXPECT_EQ(got->reprojection_error_px, expected->reprojection_error_px);
      }
      EXPECT_EQ(memo.EpipolarDistance(rig, l, r), EpipolarDistancePx(rig, l, r));
    }
  // 20 pairs x (2 option sets + 1 distance), whatever the rounds.
  EXPECT_EQ(memo.computed(), 60);
  // After Clear, and for another rig, everything is computed again.
  memo.Clear();
  memo.EpipolarDistance(rig, pairs[0].first, pairs[0].second);
  const StereoRig other = testing::TestRig(false);
  EXPECT_EQ(memo.EpipolarDistance(other, pairs[0].first, pairs[0].second),
            EpipolarDistancePx(other, pairs[0].first, pairs[0].second));
  EXPECT_EQ(memo.computed(), 62);
}

TEST(StereoPairMemo, DegenerateAndBadInput) {
  const StereoRig rig = testing::TestRig(false);
  StereoPairMemo memo;
  // A pair that does not triangulate (behind the cameras) is remembered as none.
  const Eigen::Vector3d X(0, 0, 600);
  const Eigen::Vector2d l = *rig.left.Project(X), r = *rig.right.Project(rig.right_from_left * X);
  const Eigen::Vector2d behind = r + Eigen::Vector2d(400, 0);
  EXPECT_FALSE(memo.Triangulate(rig, l, behind, {}).has_value());
  EXPECT_FALSE(memo.Triangulate(rig, l, behind, {}).has_value());
  EXPECT_EQ(memo.computed(), 1);
  // Bad input throws as TriangulateStereo does, and nothing is memoised for it.
  EXPECT_THROW(memo.Triangulate(rig, Eigen::Vector2d(std::nan(""), 0), r, {}), Error);
  TriangulationOptions bad;
  bad.max_iterations = -1;
  EXPECT_THROW(memo.Triangulate(rig, l, r, bad), Error);
  StereoRig broken = rig;
  broken.left.fx_px = 0;
  EXPECT_THROW(memo.EpipolarDistance(broken, l, r), Error);
  EXPECT_EQ(memo.computed(), 1);
  EXPECT_TRUE(memo.Triangulate(rig, l, r, {}).has_value());
}

}  // namespace
}  // namespace facecap
