// Gated assignment, epipolar distances and curves, candidate matching, triangulation.
#include <gtest/gtest.h>

#include <random>

#include "facecap/core/error.h"
#include "facecap/tracking/assignment.h"
#include "facecap/tracking/stereo_matching.h"
#include "facecap/tracking/triangulation.h"
#include "synthetic_images.h"

namespace facecap {
namespace {

const double kInf = std::numeric_limits<double>::infinity();

TEST(GatedAssignment, FindsTheGlobalOptimumNotTheGreedyOne) {
  // Greedy would give row 0 column 0 (cost 1) and row 1 column 1 (cost 10): total 11.
  Eigen::MatrixXd c(2, 2);
  c << 1, 2, 3, 10;
  const auto a = SolveGatedAssignment(c, {100, 100});
  EXPECT_EQ(a, (std::vector<int>{1, 0}));  // total 5
  // Random problems against brute force.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 10);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::MatrixXd m(4, 4);
    for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = u(rng);
    const auto got = SolveGatedAssignment(m, std::vector<double>(4, 1e9));
    std::vector<int> perm = {0, 1, 2, 3};
    double best = kInf;
    do {
      double s = 0;
      for (int i = 0; i < 4; ++i) s += m(i, perm[i]);
      best = std::min(best, s);
    } while (std::next_permutation(perm.begin(), perm.end()));
    double s = 0;
    for (int i = 0; i < 4; ++i) s += m(i, got[i]);
    EXPECT_NEAR(s, best, 1e-9);
  }
}

TEST(GatedAssignment, GatesLeaveRowsUnassignedAndNeverShareAColumn) {
  Eigen::MatrixXd c(3, 2);
  c << 1, 50, 2, 60, 70, 80;
  const auto a = SolveGatedAssignment(c, {5, 5, 5});
  // Rows 0 and 1 both want column 0; one gets it, the other has nothing within its gate.
  EXPECT_EQ(a[0], 0);
  EXPECT_EQ(a[1], -1);
  EXPECT_EQ(a[2], -1);
  // Degenerate shapes.
  EXPECT_TRUE(SolveGatedAssignment(Eigen::MatrixXd(0, 3), {}).empty());
  EXPECT_EQ(SolveGatedAssignment(Eigen::MatrixXd(2, 0), {1, 1}), (std::vector<int>{-1, -1}));
  Eigen::MatrixXd forbidden(1, 1);
  forbidden << kInf;
  EXPECT_EQ(SolveGatedAssignment(forbidden, {3})[0], -1);
  // Bad input.
  EXPECT_THROW(SolveGatedAssignment(c, {1, 1}), Error);
  EXPECT_THROW(SolveGatedAssignment(c, {1, 0, 1}), Error);
  c(0, 0) = std::nan("");
  EXPECT_THROW(SolveGatedAssignment(c, {1, 1, 1}), Error);
}

TEST(Triangulation, RecoversPointsWithinMicronsAndRefinesNoisyOnes) {
  const StereoRig rig = testing::TestRig(true);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(-80, 80), uz(450, 900);
  std::normal_distribution<double> noise(0, 0.3);
  double dlt_err = 0, gn_err = 0, dlt_reproj = 0, gn_reproj = 0;
  const int n = 200;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d X(ux(rng), ux(rng), uz(rng));
    const Eigen::Vector2d l = *rig.left.Project(X), r = *rig.right.Project(rig.right_from_left * X);
    const auto exact = TriangulateStereo(rig, l, r);
    ASSERT_TRUE(exact);
    EXPECT_LT((exact->point_in_left_mm - X).norm(), 1e-3);
    EXPECT_LT(exact->reprojection_error_px, 1e-5);
    EXPECT_TRUE(exact->summary.converged);
    const Eigen::Vector2d ln = l + Eigen::Vector2d(noise(rng), noise(rng));
    const Eigen::Vector2d rn = r + Eigen::Vector2d(noise(rng), noise(rng));
    TriangulationOptions dlt_only;
    dlt_only.refine = false;
    const auto a = TriangulateStereo(rig, ln, rn, dlt_only), b = TriangulateStereo(rig, ln, rn);
    ASSERT_TRUE(a && b);
    dlt_err += (a->point_in_left_mm - X).norm();
    gn_err += (b->point_in_left_mm - X).norm();
    dlt_reproj += a->reprojection_error_px;
    gn_reproj += b->reprojection_error_px;
    EXPECT_LE(b->reprojection_error_px, a->reprojection_error_px + 1e-9);
  }
  EXPECT_LT(gn_reproj, dlt_reproj);  // the refinement lowers the reprojection error it minimises
  EXPECT_LT(gn_err / n, 2.2);        // 0.3 px noise at 0.45-0.9 m, 120 mm baseline: depth sigma ~ z^2 / (f b) * 0.42 px
  EXPECT_LT(gn_err, 1.05 * dlt_err);
}

TEST(Triangulation, DegenerateAndBadInput) {
  const StereoRig rig = testing::TestRig(false);
  // Behind both cameras: mirrored rays triangulate behind; rejected.
  const Eigen::Vector3d X(0, 0, 600);
  const Eigen::Vector2d l = *rig.left.Project(X), r = *rig.right.Project(rig.right_from_left * X);
  EXPECT_FALSE(TriangulateStereo(rig, l, r + Eigen::Vector2d(400, 0)).has_value());
  // Parallel rays: a rig with no rotation and both pixels at the principal point.
  StereoRig parallel = rig;
  parallel.right_from_left.R.setIdentity();
  parallel.right_from_left.t_mm = Eigen::Vector3d(-120, 0, 0);
  parallel.right.cx_px = parallel.left.cx_px;
  EXPECT_FALSE(TriangulateStereo(parallel, Eigen::Vector2d(320, 240), Eigen::Vector2d(320, 240)).has_value());
  EXPECT_THROW(TriangulateStereo(rig, Eigen::Vector2d(std::nan(""), 0), r), Error);
  StereoRig broken = rig;
  broken.left.fx_px = 0;
  EXPECT_THROW(TriangulateStereo(broken, l, r), Error);
  TriangulationOptions bad;
  bad.max_iterations = -1;
  EXPECT_THROW(TriangulateStereo(rig, l, r, bad), Error);
}

TEST(StereoMatching, EpipolarDistanceAndCurve) {
  const StereoRig rig = testing::TestRig(true);
  const Eigen::Vector3d X(30, -20, 700);
  const Eigen::Vector2d l = *rig.left.Project(X), r = *rig.right.Project(rig.right_from_left * X);
  EXPECT_LT(EpipolarDistancePx(rig, l, r), 1e-6);
  // A point at another depth on the same left ray stays on the line; one shifted in y does not.
  const Eigen::Vector2d r2 = *rig.right.Project(rig.right_from_left * (X * 1.3));
  EXPECT_LT(EpipolarDistancePx(rig, l, r2), 1e-6);
  EXPECT_NEAR(EpipolarDistancePx(rig, l, r + Eigen::Vector2d(0, 5)), 5.0, 0.6);
  const auto curve = EpipolarCurveInRight(rig, l, 300, 1500, 16);
  ASSERT_EQ(curve.size(), 16u);
  double nearest = 1e9;
  for (const auto& c : curve) {
    EXPECT_LT(EpipolarDistancePx(rig, l, c), 1e-6);
    nearest = std::min(nearest, (c - r).norm());
  }
  EXPECT_LT(nearest, 15.0);  // the true match lies on the sampled curve
  EXPECT_THROW(EpipolarCurveInRight(rig, l, 500, 400), Error);
}

TEST(StereoMatching, MatchesUnlabelledCandidatesByEpipolarGeometryAndScanOrder) {
  const StereoRig rig = testing::TestRig(true);
  std::vector<Eigen::Vector3d> pts;
  // Two points on one horizontal line at the same depth share an epipolar band: scan order decides.
  pts.push_back({-30, 10, 650});
  pts.push_back({30, 10, 652});
  pts.push_back({0, -40, 640});
  pts.push_back({10, 50, 660});
  std::vector<Eigen::Vector2d> l, r;
  for (const auto& p : pts) l.push_back(*rig.left.Project(p));
  for (int k = static_cast<int>(pts.size()) - 1; k >= 0; --k)  // right list shuffled (reversed)
    r.push_back(*rig.right.Project(rig.right_from_left * pts[k]));
  r.push_back({5, 5});  // a stray right candidate
  const auto pairs = MatchStereoCandidates(rig, l, r);
  ASSERT_EQ(pairs.size(), 4u);
  for (const auto& [i, j] : pairs) EXPECT_EQ(j, 3 - i);
  EXPECT_TRUE(MatchStereoCandidates(rig, {}, r).empty());
  StereoMatchOptions bad;
  bad.max_epipolar_px = 0;
  EXPECT_THROW(MatchStereoCandidates(rig, l, r, bad), Error);
}

}  // namespace
}  // namespace facecap
